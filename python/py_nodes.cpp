// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The nodes (nodes/include/idmatte/nodes.h) as idmatte._idmatte._nodes: node handles and the
// graph. The public classes (idmatte.nodes.Keyer, ...) are in python/idmatte/nodes.py; this
// layer only converts: parameters travel as JSON text, images as read-only numpy views of the
// node's cached result (no copy).
#include "py_common.h"

#include <idmatte/nodes.h>

using namespace idmatte;
using namespace idmatte::python;
namespace N = idmatte::nodes;

namespace {

// A read-only numpy view (h, w, c) of a shared result; the capsule keeps the result alive.
py::array image_view(std::shared_ptr<const OIIO::ImageBuf> image, const OIIO::ROI& roi)
{
    const OIIO::ImageSpec& spec = image->spec();
    if (spec.format != OIIO::TypeDesc::FLOAT || !image->localpixels()) {
        OIIO::ImageBuf copy;
        copy.copy(*image, OIIO::TypeDesc::FLOAT);
        image = std::make_shared<const OIIO::ImageBuf>(std::move(copy));
    }
    const OIIO::ROI r = roi.defined() ? OIIO::roi_intersection(roi, image->roi()) : image->roi();
    const py::ssize_t f = sizeof(float), c = image->nchannels();
    const py::ssize_t w = image->spec().width;
    const float* base = static_cast<const float*>(image->pixeladdr(r.xbegin, r.ybegin));
    auto* holder = new std::shared_ptr<const OIIO::ImageBuf>(image);
    py::capsule owner(holder, [](void* p) {
        delete static_cast<std::shared_ptr<const OIIO::ImageBuf>*>(p);
    });
    py::array out(py::dtype::of<float>(), { py::ssize_t(r.height()), py::ssize_t(r.width()), c },
                  { w * c * f, c * f, f }, base, owner);
    make_read_only(out);
    return out;
}

N::Value parse_json(const std::string& text, const std::string& what)
{
    try {
        return N::Value::parse(text);
    } catch (const nlohmann::json::exception& e) {
        throw Error(ErrorKind::Usage, what, std::string("not JSON data: ") + e.what());
    }
}

// A context from the arguments idmatte.nodes.Context holds (variables as JSON text).
N::Context context_argument(int frame, py::handle roi, int nthreads, const std::string& variables)
{
    N::Context ctx(frame, window_argument(roi, "roi"), nthreads);
    const N::Value v = parse_json(variables.empty() ? "{}" : variables, "Context.variables");
    for (auto it = v.begin(); it != v.end(); ++it)
        ctx.variables[it.key()] = it.value();
    return ctx;
}

py::object evaluate(N::Node& node, int frame, py::handle roi_obj, int nthreads,
                    const std::string& variables)
{
    const N::Context ctx = context_argument(frame, roi_obj, nthreads, variables);
    const OIIO::ROI roi = ctx.roi;
    N::Result r;
    {
        py::gil_scoped_release release;
        r = node.result(ctx);
    }
    if (!r.ok())
        throw Error(r.error_kind, {}, r.error);
    // A cached image answers any region it was made for; one outside it holds no pixel.
    const OIIO::ROI inside = OIIO::roi_intersection(roi, r.image->roi());
    if (roi.defined() && (inside.width() <= 0 || inside.height() <= 0))
        throw Error(ErrorKind::Usage, node.name().empty() ? node.type() : node.name(),
                    "the region does not overlap the image's data window");
    return image_view(r.image, roi);
}

py::object edit(N::Node& node, int x, int y, bool add, int frame)
{
    auto* key = dynamic_cast<N::Keyer*>(&node);
    if (!key)
        throw py::type_error(std::string("pick: ") + node.type() + " is not a Keyer");
    std::string record;
    {
        py::gil_scoped_release release;
        const N::Context ctx(frame);
        record = (add ? key->pick(x, y, ctx) : key->unpick(x, y, ctx)).to_json();
    }
    // The core's record, as Layer.pick and the CLI's --pick:format=json give it.
    return py::module_::import("json").attr("loads")(record);
}

std::vector<std::string> input_names(const N::Node& n)
{
    std::vector<std::string> out;
    for (const N::InputSpec& s : n.input_specs())
        out.push_back(s.name);
    return out;
}

std::vector<std::string> param_names(const N::Node& n)
{
    std::vector<std::string> out;
    for (const N::ParamSpec& s : n.param_specs())
        out.push_back(s.name);
    return out;
}

py::dict layout_dict(const N::Layout& l)
{
    py::dict d;
    d["data_window"] = window_tuple(l.data_window);
    d["display_window"] = window_tuple(l.display_window);
    d["channels"] = l.channels;
    d["format"] = std::string(l.format.c_str());
    return d;
}

using NodeClass = py::class_<N::Node, std::shared_ptr<N::Node>>;

// Name, parameters (as JSON text) and connections.
void declare_node_state(NodeClass& node)
{
    node
        .def_property_readonly("type", [](const N::Node& n) { return std::string(n.type()); })
        .def_property("name", &N::Node::name,
                      [](N::Node& n, std::string name) { n.set_name(std::move(name)); })
        .def_property_readonly("input_names", &input_names)
        .def_property_readonly("param_names", &param_names)
        .def("param_json", [](const N::Node& n, const std::string& p) { return n.param(p).dump(); })
        .def("param_help",
             [](const N::Node& n, const std::string& p) {
                 for (const N::ParamSpec& s : n.param_specs())
                     if (s.name == p)
                         return s.help;
                 return std::string();
             })
        .def("set_param_json",
             [](N::Node& n, const std::string& p, const std::string& text) {
                 n.set_param(p, parse_json(text, n.name() + "." + p));
             })
        .def("params_json", [](const N::Node& n) { return n.params().dump(); })
        .def("set_input", &N::Node::set_input)
        .def("input", &N::Node::input);
}

// Evaluation in a context (frame, roi, nthreads, variables as JSON): images, layouts,
// fingerprints, each with the GIL released.
void declare_node_evaluation(NodeClass& node)
{
    node
        .def("fingerprint",
             [](const N::Node& n) {
                 py::gil_scoped_release release;
                 return n.fingerprint();
             })
        .def_property_readonly("compute_count", &N::Node::compute_count)
        .def("evaluate", &evaluate, py::arg("frame"), py::arg("roi"), py::arg("nthreads"),
             py::arg("variables"))
        .def("layout",
             [](const N::Node& n, int frame, py::handle roi, int nthreads,
                const std::string& variables) {
                 const N::Context ctx = context_argument(frame, roi, nthreads, variables);
                 N::Layout l;
                 {
                     py::gil_scoped_release release;
                     l = n.layout(ctx);
                 }
                 return layout_dict(l);
             })
        .def(
            "result_layout",
            [](N::Node& n, int frame, py::handle roi_obj, int nthreads,
               const std::string& variables) {
                const N::Context ctx = context_argument(frame, roi_obj, nthreads, variables);
                const OIIO::ROI roi = ctx.roi;
                N::Result r;
                {
                    py::gil_scoped_release release;
                    r = n.result(ctx);
                }
                if (!r.ok())
                    throw Error(r.error_kind, {}, r.error);
                const OIIO::ROI data = roi.defined() ? OIIO::roi_intersection(roi, r.image->roi())
                                                     : r.image->roi();
                // Everything an OpenImageIO ImageBuf of the result needs besides its pixels:
                // the windows, the channel names and the string attributes (a Decrypt's
                // idmatte/channel_names, for one).
                const OIIO::ImageSpec& spec = r.image->spec();
                py::dict attributes;
                for (const OIIO::ParamValue& p : spec.extra_attribs)
                    if (p.type() == OIIO::TypeDesc::STRING)
                        attributes[py::str(p.name().string())] = py::str(p.get_string());
                return py::make_tuple(window_tuple(data), window_tuple(r.image->roi_full()),
                                      spec.channelnames, attributes);
            });
}

// What only a CryptoSource or a Keyer answers: picks, layers, manifests, paths.
void declare_crypto_methods(NodeClass& node)
{
    node
        .def("pick", [](N::Node& n, int x, int y, int frame) { return edit(n, x, y, true, frame); })
        .def("unpick",
             [](N::Node& n, int x, int y, int frame) { return edit(n, x, y, false, frame); })
        .def("layers",
             [](const N::Node& n) {
                 auto* src = dynamic_cast<const N::CryptoSource*>(&n);
                 if (!src)
                     throw py::type_error("layers: not a CryptoSource");
                 py::gil_scoped_release release;
                 return src->file()->layer_names();
             })
        .def("manifest",
             [](const N::Node& n) {
                 auto* c = dynamic_cast<const N::CryptoNode*>(&n);
                 if (!c)
                     throw py::type_error("manifest: not a CryptoSource or Keyer");
                 N::CryptoLayer cl;
                 {
                     py::gil_scoped_release release;
                     cl = c->crypto_layer();
                 }
                 py::dict d;
                 for (const Manifest::Entry& e : cl.manifest->entries())
                     d[py::str(e.name)] = py::str(id_hex(e.id));
                 return d;
             })
        .def("crypto_layer",
             [](const N::Node& n, int frame) {
                 auto* c = dynamic_cast<const N::CryptoNode*>(&n);
                 if (!c)
                     throw py::type_error(std::string("crypto_layer: ") + n.type()
                                          + " is not a crypto node");
                 LayerRef layer;
                 {
                     py::gil_scoped_release release;
                     layer = c->crypto_layer(N::Context(frame)).layer;
                 }
                 return PyLayer { layer, nullptr };
             })
        .def("layer_name",
             [](const N::Node& n) {
                 auto* c = dynamic_cast<const N::CryptoNode*>(&n);
                 if (!c)
                     throw py::type_error("layer: not a CryptoSource or Keyer");
                 py::gil_scoped_release release;
                 return c->crypto_layer().layer->name();
             })
        .def("resolved_path", [](const N::Node& n, int frame) {
            auto* src = dynamic_cast<const N::CryptoSource*>(&n);
            if (!src)
                throw py::type_error("resolved_path: not a CryptoSource");
            return src->resolved_path(frame);
        });
}

void declare_graph(py::module_& m)
{
    py::class_<N::Graph>(m, "Graph", "A graph handle (internal).")
        .def(py::init<>())
        .def_static("load",
                    [](py::handle path) {
                        const std::string p = path_argument(path, "path");
                        py::gil_scoped_release release;
                        return N::Graph::load(p);
                    })
        .def_static("from_json",
                    [](const std::string& text, const std::string& base_dir) {
                        return N::Graph::from_json(parse_json(text, "graph"), base_dir);
                    })
        .def("to_json", [](const N::Graph& g) { return g.to_json().dump(); })
        .def("save", [](const N::Graph& g, py::handle path) { g.save(path_argument(path, "path")); })
        .def("add", &N::Graph::add)
        .def("find", &N::Graph::find)
        .def("node", &N::Graph::node)
        .def("names",
             [](const N::Graph& g) {
                 std::vector<std::string> out;
                 for (const N::NodeRef& n : g.nodes())
                     out.push_back(n->name());
                 return out;
             })
        .def_property("output", &N::Graph::output,
                      [](N::Graph& g, std::string name) { g.set_output(std::move(name)); })
        .def("check", [](const N::Graph& g) { g.check(); })
        .def("set_from_text", &N::Graph::set_from_text)
        .def("provenance_json",
             [](const N::Graph& g, const std::string& name, int frame) {
                 py::gil_scoped_release release;
                 return g.provenance(name, N::Context(frame)).dump();
             })
        .def("frame_pattern", &N::Graph::frame_pattern)
        .def_property_readonly("base_dir", &N::Graph::base_dir)
        .def("write",
             [](const N::Graph& g, py::handle path, const std::string& name, int frame,
                int nthreads) {
                 const std::string p = path_argument(path, "path");
                 py::gil_scoped_release release;
                 g.write(p, name, N::Context(frame, {}, nthreads));
             })
        .def("check_write",
             [](const N::Graph& g, py::handle path, const std::string& name, int frame) {
                 const std::string p = path_argument(path, "path");
                 N::Layout l;
                 {
                     py::gil_scoped_release release;
                     l = g.check_write(p, name, N::Context(frame));
                 }
                 return layout_dict(l);
             })
        .def("export_looks",
             [](const N::Graph& g, py::handle path, int frame) {
                 const std::string p = path_argument(path, "path");
                 py::gil_scoped_release release;
                 g.export_looks(p, N::Context(frame));
             })
        .def("looks_json", [](const N::Graph& g, int frame) {
            py::gil_scoped_release release;
            return g.looks(N::Context(frame)).dump();
        });
}

// The shared result cache (result_cache.h).
void declare_result_cache(py::module_& m)
{
    m.def("cache_stats", [] {
        const auto& cache = N::ResultCache::shared();
        const N::ResultCache::Stats s = cache->stats();
        py::dict d;
        d["hits"] = s.hits;
        d["waits"] = s.waits;
        d["misses"] = s.misses;
        d["evictions"] = s.evictions;
        d["entries"] = s.entries;
        d["bytes"] = cache->bytes();
        d["max_bytes"] = cache->max_bytes();
        return d;
    });
    m.def("set_cache_limit", [](size_t max_bytes) { N::ResultCache::shared()->set_max_bytes(max_bytes); });
    m.def("clear_cache", [] { N::ResultCache::shared()->clear(); });
}

}  // namespace

void declare_nodes(py::module_& parent)
{
    py::module_ m = parent.def_submodule("_nodes", "The compiled nodes (use idmatte.nodes).");
    NodeClass node(m, "Node", "A node handle (internal).");
    declare_node_state(node);
    declare_node_evaluation(node);
    declare_crypto_methods(node);
    m.def("make", [](const std::string& type, std::string name) {
        return N::make_node(type, std::move(name));
    });
    m.def("types", &N::node_types);
    // Context's roi check, the one evaluate() makes: four integers (numpy's too), else a
    // TypeError that says what was passed.
    m.def("window", [](py::handle roi) -> py::object {
        const OIIO::ROI r = window_argument(roi, "roi");
        return r.defined() ? py::object(window_tuple(r)) : py::object(py::none());
    });
    declare_graph(m);
    declare_result_cache(m);
}
