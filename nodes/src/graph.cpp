// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The graph: nodes connected by name, checked when built, JSON in and out.
#include <idmatte/author.h>
#include <idmatte/error.h>
#include <idmatte/nodes/author.h>
#include <idmatte/nodes/color.h>
#include <idmatte/nodes/crypto.h>
#include <idmatte/nodes/graph.h>
#include <idmatte/nodes/merge.h>
#include <idmatte/output.h>
#include <idmatte/sequence.h>

#include "source_io_pvt.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

namespace idmatte::nodes {

namespace fs = std::filesystem;

namespace {

using Factory = std::function<NodeRef(std::string)>;

const std::map<std::string, Factory>& factories()
{
    static const std::map<std::string, Factory> f = {
        { "CryptoSource", [](std::string n) { return std::make_shared<CryptoSource>(n); } },
        { "Keyer", [](std::string n) { return std::make_shared<Keyer>(n); } },
        { "Keyable", [](std::string n) { return std::make_shared<Keyable>(n); } },
        { "Preview", [](std::string n) { return std::make_shared<Preview>(n); } },
        { "Decrypt", [](std::string n) { return std::make_shared<Decrypt>(n); } },
        { "MatteGrade", [](std::string n) { return std::make_shared<MatteGrade>(n); } },
        { "ColorConvert", [](std::string n) { return std::make_shared<ColorConvert>(n); } },
        { "Merge", [](std::string n) { return std::make_shared<Merge>(n); } },
        { "CryptoMerge", [](std::string n) { return std::make_shared<CryptoMerge>(n); } },
        { "Encrypt", [](std::string n) { return std::make_shared<Encrypt>(n); } },
    };
    return f;
}

std::string join(const std::vector<std::string>& items)
{
    std::string out;
    for (const std::string& s : items)
        out += (out.empty() ? "" : ", ") + s;
    return out;
}

std::string node_context(const std::string& context, const std::string& name)
{
    return context + ": node '" + name + "'";
}

// A node's own error inside a graph: "file: node 'name': ...", the node's name not repeated.
Error node_error(const std::string& context, const std::string& name, const Error& error)
{
    const std::string message = error.what();
    std::string m = message;
    if (m.compare(0, name.size() + 2, name + ": ") == 0)
        m = m.substr(name.size() + 2);
    return Error(error.kind(), node_context(context, name), m);
}

}  // namespace

NodeRef make_node(std::string_view type, std::string name)
{
    auto it = factories().find(std::string(type));
    if (it == factories().end())
        throw Error(ErrorKind::Usage, name.empty() ? std::string("node") : name,
                    "unknown type '" + std::string(type) + "' (types: " + join(node_types())
                        + ")");
    return it->second(std::move(name));
}

std::vector<std::string> node_types()
{
    std::vector<std::string> out;
    for (const auto& [name, f] : factories())
        out.push_back(name);
    return out;
}

// ---------------------------------------------------------------------------------------------

Graph Graph::load(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in)
        throw Error(ErrorKind::Input, path, "cannot read the graph file");
    std::ostringstream text;
    text << in.rdbuf();
    Value json;
    try {
        json = Value::parse(text.str());
    } catch (const nlohmann::json::exception& e) {
        throw Error(path, std::string("not JSON: ") + e.what());
    }
    std::string dir = fs::path(path).parent_path().string();
    return from_json(json, dir.empty() ? "." : dir, path);
}

Graph Graph::from_json(const Value& json, const std::string& base_dir, const std::string& context)
{
    if (!json.is_object())
        throw Error(ErrorKind::Usage, context, "a graph must be a JSON object");
    for (auto it = json.begin(); it != json.end(); ++it)
        if (it.key() != "version" && it.key() != "nodes" && it.key() != "output")
            throw Error(ErrorKind::Usage, context, "unknown key '" + it.key() + "' (expected version, nodes, output)");
    if (json.contains("version") && json["version"] != 1)
        throw Error(ErrorKind::Usage, context, "unsupported version " + json["version"].dump() + " (expected 1)");
    if (!json.contains("nodes") || !json["nodes"].is_array())
        throw Error(ErrorKind::Usage, context, "a graph needs \"nodes\": an array");
    Graph g;
    g.m_base_dir = base_dir;
    // Pass 1: make every node and set its parameters, so inputs may name later nodes.
    std::vector<std::pair<NodeRef, const Value*>> pending;
    size_t index = 0;
    for (const Value& n : json["nodes"]) {
        const std::string where = context + ": nodes[" + std::to_string(index++) + "]";
        if (!n.is_object())
            throw Error(ErrorKind::Usage, where, "a node must be an object");
        for (auto it = n.begin(); it != n.end(); ++it)
            if (it.key() != "name" && it.key() != "type" && it.key() != "inputs"
                && it.key() != "params")
                throw Error(ErrorKind::Usage, where, "unknown key '" + it.key()
                                       + "' (expected name, type, inputs, params)");
        if (!n.contains("name") || !n["name"].is_string() || n["name"].get<std::string>().empty())
            throw Error(ErrorKind::Usage, where, "a node needs a \"name\" (a non-empty string)");
        const std::string name = n["name"].get<std::string>();
        const std::string ctx = node_context(context, name);
        if (!n.contains("type") || !n["type"].is_string())
            throw Error(ErrorKind::Usage, ctx, "needs a \"type\" (a string)");
        if (g.find(name))
            throw Error(ErrorKind::Usage, ctx, "the name is used twice");
        NodeRef node;
        try {
            node = make_node(n["type"].get<std::string>(), name);
            if (n.contains("params"))
                node->set_params(n["params"]);
        } catch (const Error& e) {
            throw node_error(context, name, e);
        }
        if (auto src = std::dynamic_pointer_cast<CryptoSource>(node))
            src->set_base_dir(base_dir);
        g.m_nodes.push_back(node);
        pending.emplace_back(node, n.contains("inputs") ? &n["inputs"] : nullptr);
    }
    // Pass 2: connect by name.
    for (auto& [node, inputs] : pending) {
        if (!inputs)
            continue;
        const std::string ctx = node_context(context, node->name());
        if (!inputs->is_object())
            throw Error(ErrorKind::Usage, ctx, "\"inputs\" must be an object {input: node name}");
        for (auto it = inputs->begin(); it != inputs->end(); ++it) {
            if (!it.value().is_string())
                throw Error(ErrorKind::Usage, ctx, "input '" + it.key() + "' must name a node (a string)");
            const std::string other = it.value().get<std::string>();
            NodeRef target = g.find(other);
            if (!target)
                throw Error(ErrorKind::Usage, ctx, "input '" + it.key() + "' names no node '" + other + "'");
            try {
                node->set_input(it.key(), target);
            } catch (const Error& e) {
                throw node_error(context, node->name(), e);
            }
        }
    }
    if (json.contains("output")) {
        if (!json["output"].is_string())
            throw Error(ErrorKind::Usage, context, "\"output\" must name a node");
        g.m_output = json["output"].get<std::string>();
        if (!g.find(g.m_output))
            throw Error(ErrorKind::Usage, context, "\"output\" names no node '" + g.m_output + "'");
    } else if (!g.m_nodes.empty()) {
        g.m_output = g.m_nodes.back()->name();
    }
    g.check(context);
    return g;
}

void Graph::check(const std::string& context) const
{
    std::set<const Node*> in_graph;
    for (const NodeRef& n : m_nodes)
        in_graph.insert(n.get());
    for (const NodeRef& n : m_nodes)
        for (const InputSpec& s : n->input_specs()) {
            NodeRef i = n->input(s.name);
            if (!i && n->input_required(s))
                throw Error(ErrorKind::Usage, node_context(context, n->name()),
                            "input '" + s.name + "' is not connected");
            if (i && !in_graph.count(i.get()))
                throw Error(ErrorKind::Usage, node_context(context, n->name()),
                            "input '" + s.name + "' is a node outside the graph");
        }
    // Cycles: depth-first, reporting the path that closes.
    std::map<const Node*, int> state;  // 1 visiting, 2 done
    std::vector<std::string> path;
    std::function<void(const NodeRef&)> visit = [&](const NodeRef& n) {
        int& s = state[n.get()];
        if (s == 2)
            return;
        path.push_back(n->name());
        if (s == 1) {
            auto first = std::find(path.begin(), path.end(), n->name());
            std::string cycle;
            for (auto it = first; it != path.end(); ++it)
                cycle += (cycle.empty() ? "" : " -> ") + *it;
            throw Error(ErrorKind::Usage, node_context(context, n->name()), "is in a cycle: " + cycle);
        }
        s = 1;
        for (const InputSpec& spec : n->input_specs())
            if (NodeRef i = n->input(spec.name))
                visit(i);
        state[n.get()] = 2;
        path.pop_back();
    };
    for (const NodeRef& n : m_nodes)
        visit(n);
}

Value Graph::to_json() const
{
    Value nodes = Value::array();
    for (const NodeRef& n : m_nodes) {
        Value j = { { "name", n->name() }, { "type", n->type() } };
        Value inputs = Value::object();
        for (const InputSpec& s : n->input_specs())
            if (NodeRef i = n->input(s.name))
                inputs[s.name] = i->name();
        if (!inputs.empty())
            j["inputs"] = inputs;
        j["params"] = n->params();
        nodes.push_back(j);
    }
    Value out = { { "version", 1 }, { "nodes", nodes } };
    if (!m_output.empty())
        out["output"] = m_output;
    return out;
}

void Graph::save(const std::string& path) const
{
    // Relative files name the same files from the new folder as they do now.
    Value json = to_json();
    const std::string folder = fs::path(path).parent_path().string();
    for (Value& n : json["nodes"])
        if (const auto src = std::dynamic_pointer_cast<CryptoSource>(find(n["name"].get<std::string>())))
            for (const char* key : { "file", "manifest" })
                n["params"][key] = rebase_path(n["params"][key].get<std::string>(),
                                               src->base_dir(), folder.empty() ? "." : folder);
    TemporaryFile tmp(path);
    {
        std::ofstream out(tmp.path(), std::ios::binary);
        out << json.dump(2) << "\n";
        if (!out)
            throw Error(ErrorKind::Output, path, "cannot write the graph file");
    }
    tmp.commit();
}

NodeRef Graph::add(NodeRef node)
{
    if (!node || node->name().empty())
        throw Error(ErrorKind::Usage, "graph", "a node needs a name to be added");
    if (find(node->name()))
        throw Error(ErrorKind::Usage, "graph", "a node named '" + node->name() + "' is already in the graph");
    if (auto src = std::dynamic_pointer_cast<CryptoSource>(node); src && !m_base_dir.empty()
                                                                  && src->base_dir().empty())
        src->set_base_dir(m_base_dir);
    m_nodes.push_back(node);
    return node;
}

NodeRef Graph::find(std::string_view name) const
{
    for (const NodeRef& n : m_nodes)
        if (n->name() == name)
            return n;
    return nullptr;
}

NodeRef Graph::node(std::string_view name) const
{
    NodeRef n = find(name);
    if (!n)
        throw Error(ErrorKind::Usage, "graph", missing_node_message(name));
    return n;
}

std::string Graph::missing_node_message(std::string_view name) const
{
    std::vector<std::string> names;
    for (const NodeRef& m : m_nodes)
        names.push_back(m->name());
    const std::string known = " (nodes: " + (names.empty() ? "none" : join(names)) + ")";
    // An empty name is the default output of a graph that has none.
    if (name.empty())
        return "no output node: set the graph's output or name the node to evaluate" + known;
    return "no node '" + std::string(name) + "'" + known;
}

void Graph::set_output(std::string name)
{
    node(name);
    m_output = std::move(name);
}

void Graph::set_from_text(std::string_view assignment)
{
    const std::string text(assignment);
    const size_t eq = text.find('=');
    const size_t dot = text.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot > eq)
        throw Error(ErrorKind::Usage, "--set " + text, "expected node.parameter=value");
    NodeRef n = node(text.substr(0, dot));
    const std::string param = text.substr(dot + 1, eq - dot - 1);
    const std::string raw = text.substr(eq + 1);
    const Value current = n->param(param);
    Value v = raw;
    if (!current.is_string()) {
        try {
            v = Value::parse(raw);
        } catch (const nlohmann::json::exception&) {
            throw Error(ErrorKind::Usage, "--set " + text, "the value is not JSON (the parameter is "
                                             + std::string(value_type_name(current)) + ")");
        }
    }
    n->set_param(param, v);
}

bool Graph::has_frame_token() const { return !frame_pattern().empty(); }

std::string Graph::frame_pattern() const
{
    // Any frame token the core's grammar knows (#, @, %0Nd, %d), joined to the graph's folder
    // as the CryptoSource joins its file.
    for (const NodeRef& n : m_nodes)
        if (auto src = std::dynamic_pointer_cast<CryptoSource>(n)) {
            const std::string file = src->param("file").get<std::string>();
            if (PathPattern(file).has_frame())
                return join_base_dir(file, src->base_dir());
        }
    return {};
}

namespace {

// `node` and everything it reads, each once, inputs before the nodes that read them.
void upstream(const NodeRef& node, std::vector<NodeRef>& out)
{
    if (std::find(out.begin(), out.end(), node) != out.end())
        return;
    for (const InputSpec& s : node->input_specs())
        if (NodeRef i = node->input(s.name))
            upstream(i, out);
    out.push_back(node);
}

}  // namespace

Value Graph::provenance(std::string_view name, const Context& ctx) const
{
    std::vector<NodeRef> used;
    upstream(node(name.empty() ? m_output : name), used);
    Value lists = Value::object();
    for (const NodeRef& n : used) {
        if (auto key = std::dynamic_pointer_cast<Keyer>(n))
            lists[key->name()] = { { "list", key->param("matte_list") },
                                   { "names", key->selected_names(ctx) } };
    }
    return { { "graph", to_json() }, { "sources", sources(name, ctx) }, { "lists", lists } };
}

std::vector<std::string> Graph::sources(std::string_view name, const Context& ctx) const
{
    std::vector<NodeRef> used;
    upstream(node(name.empty() ? m_output : name), used);
    std::vector<std::string> out;
    for (const NodeRef& n : used)
        if (auto src = std::dynamic_pointer_cast<CryptoSource>(n))
            out.push_back(src->resolved_path(ctx.frame));
    return out;
}

OIIO::ImageBuf Graph::output_image(std::string_view name, const Context& ctx) const
{
    const Result r = result(name, ctx);
    if (!r.ok())
        throw Error(r.error_kind, {}, r.error);
    OIIO::ImageBuf image;
    image.copy(*r.image);  // the shared result stays as the cache holds it
    image.specmod().attribute("idmatte/graph", provenance(name, ctx).dump());
    return image;
}

Layout Graph::check_write(const std::string& path, std::string_view name, const Context& ctx,
                          WriteImageOptions options) const
{
    for (std::string& s : sources(name, ctx))
        options.protect.push_back(std::move(s));
    const NodeRef target = node(name.empty() ? m_output : name);
    // An authoring node's file is its crypto layer (ids: float EXR only) with its image as beauty.
    const bool authoring = std::dynamic_pointer_cast<AuthoringNode>(target) != nullptr;
    check_output(path, authoring ? ImageRole::Ids : ImageRole::Colour, options);
    const Layout layout = target->layout(ctx);
    if (!authoring)
        check_output_channels(path, int(layout.channels.size()));
    return layout;
}

void Graph::write(const std::string& path, std::string_view name, const Context& ctx,
                  const OutputOptions& options) const
{
    check_write(path, name, ctx, options);  // before any pixel is computed
    OIIO::ImageBuf image = output_image(name, ctx);
    const auto author = std::dynamic_pointer_cast<AuthoringNode>(node(name.empty() ? m_output : name));
    if (!author) {
        // The CLI's writer of graph outputs: the same header, and the display transform for a
        // display-referred file (PNG, TIFF, JPEG), so a script's frames equal `idmatte --graph`'s.
        OutputOptions colour = options;
        if (colour.nthreads == 0)
            colour.nthreads = ctx.nthreads;
        write_unlayered_colour(image, path, colour);
        return;
    }
    // An authoring node's image is the beauty of its layer: one EXR holds both (write_layers).
    WriteLayersOptions layers;
    static_cast<WriteImageOptions&>(layers) = options;
    if (options.compression.empty())
        layers.compression = WriteLayersOptions().compression;
    layers.nthreads = ctx.nthreads;
    layers.attributes.attribute("idmatte/graph", image.spec().get_string_attribute("idmatte/graph"));
    write_layers(path, { author->crypto_layer(ctx).layer }, image, layers);
}

OIIO::ImageBuf Graph::evaluate(std::string_view name, const Context& ctx) const
{
    const std::string which = name.empty() ? m_output : std::string(name);
    NodeRef n = find(which);
    if (!n) {
        OIIO::ImageBuf out;
        out.errorfmt("graph: {}", missing_node_message(which));
        return out;
    }
    return n->evaluate(ctx);
}

Result Graph::result(std::string_view name, const Context& ctx) const
{
    const std::string which = name.empty() ? m_output : std::string(name);
    NodeRef n = find(which);
    if (!n) {
        Result r;
        r.error = "graph: no node '" + which + "'";
        r.error_kind = ErrorKind::Usage;
        return r;
    }
    return n->result(ctx);
}

}  // namespace idmatte::nodes
