// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// File, Layer and Selection (file.h, matte.h): the stages of the API and their kernels.
#include "py_common.h"

#include <idmatte/cache.h>

#include <OpenImageIO/strutil.h>

#include <array>
#include <optional>

using namespace idmatte;
using namespace idmatte::python;

namespace {

const char* const k_windows_doc
    = "Windows are tuples (xbegin, ybegin, xend, yend) in image coordinates, ends exclusive, as\n"
      "OpenImageIO's ROI: width = xend - xbegin. Arrays cover the data window: pixel (x, y) of\n"
      "the image is array[y - ybegin, x - xbegin].";

py::dict manifest_dict(const Manifest& manifest)
{
    py::dict d;
    for (const Manifest::Entry& e : manifest.entries())
        d[py::str(e.name)] = py::str(id_hex(e.id));
    return d;
}

const Manifest& manifest_nogil(const Layer& layer)
{
    py::gil_scoped_release release;
    return layer.manifest();
}

py::object name_or_none(const Manifest& manifest, uint32_t id)
{
    const std::string* name = manifest.find_name(id);
    return name ? py::object(py::str(*name)) : py::object(py::none());
}

// The rank pixels of a layer as two zero-copy read-only views of the RankImage's planes: ids
// (h, w, depth) uint32 and coverage (h, w, depth) float32.
py::tuple rank_views(std::shared_ptr<const RankImage> ranks)
{
    const OIIO::ROI& roi = ranks->roi();
    const std::vector<py::ssize_t> shape { roi.height(), roi.width(), ranks->depth() };
    auto* holder = new std::shared_ptr<const RankImage>(ranks);
    py::capsule owner(holder, [](void* p) {
        delete static_cast<std::shared_ptr<const RankImage>*>(p);
    });
    py::array ids(py::dtype::of<uint32_t>(), shape, ranks->id_plane().data(), owner);
    py::array cov(py::dtype::of<float>(), shape, ranks->coverage_plane().data(), owner);
    make_read_only(ids);
    make_read_only(cov);
    return py::make_tuple(ids, cov);
}

}  // namespace

void declare_file(py::module_& m)
{
    // ---------------------------------------------------------------------------------------
    py::class_<PySelection>(m, "Selection", R"doc(A matte list resolved once against one layer.

Made by Layer.select(). Resolution hashes plain names (so names missing from the manifest still
work), matches wildcard patterns against the manifest names and reads raw ``<float>`` ids; after
that, mattes, previews and picks only compare integers. Pass a Selection wherever a list is
accepted to skip resolving again. Immutable.
)doc")
        .def_property_readonly(
            "entries", [](const PySelection& s) { return s.entries; },
            "The list as entries (one pattern each).")
        .def_property_readonly(
            "ids",
            [](const PySelection& s) {
                std::vector<std::string> out;
                for (uint32_t id : s.selection.ids())
                    out.push_back(id_hex(id));
                return out;
            },
            "The selected ids as sorted manifest spellings (\"%08x\" of the bits).")
        .def_property_readonly(
            "unmatched", [](const PySelection& s) { return s.unmatched; },
            "Wildcard patterns that matched no manifest name (they select nothing).")
        .def_property_readonly(
            "layer", [](const PySelection& s) { return s.layer; },
            "The name of the layer it was resolved against.")
        .def_property_readonly(
            "text", [](const PySelection& s) { return format_list(s.entries); },
            "The list as list text (format_list of the entries).")
        .def("__len__", [](const PySelection& s) { return s.selection.size(); })
        .def(
            "__contains__",
            [](const PySelection& s, const std::string& id_or_name) {
                uint32_t bits = 0;
                if (parse_id_hex(id_or_name, bits))
                    return s.selection.contains(bits);
                return false;
            },
            py::arg("id_hex"), "Whether the id (its \"%08x\" spelling) is selected.")
        .def("__repr__", [](const PySelection& s) {
            return "<idmatte.Selection " + std::to_string(s.selection.size()) + " id(s) of layer '"
                   + s.layer + "': " + format_list(s.entries) + ">";
        });

    // ---------------------------------------------------------------------------------------
    py::class_<PyLayer>(m, "Layer", (std::string(R"doc(One ranked ID-coverage layer of a file.

Made by File.layer(). Its manifest is parsed on first use and its pixels are read on first use
(only its own channels) and then kept, so many mattes from one Layer read the file once. A
Layer is immutable and safe to use from several threads; the heavy calls release the GIL.

)doc") + k_windows_doc)
                                          .c_str())
        .def_property_readonly(
            "name", [](const PyLayer& l) { return l.layer->name(); },
            "The layer (type) name, e.g. \"CryptoObject\".")
        .def_property_readonly(
            "path", [](const PyLayer& l) { return l.layer->file_path(); },
            "The path of the file the layer is in.")
        .def_property_readonly(
            "key", [](const PyLayer& l) { return l.layer->key(); },
            "The key of its cryptomatte/<key>/... metadata (opaque).")
        .def_property_readonly(
            "hash", [](const PyLayer& l) { return std::string(hash_kind_name(l.layer->hash())); },
            "The hash its ids were made with: \"MurmurHash3_32\" or \"DJB2\".")
        .def_property_readonly(
            "depth", [](const PyLayer& l) { return l.layer->depth(); },
            "Number of ranks (id, coverage pairs) per pixel.")
        .def_property_readonly(
            "data_window", [](const PyLayer& l) { return window_tuple(l.layer->data_window()); },
            "The data window (xbegin, ybegin, xend, yend), ends exclusive: the region every array "
            "covers.")
        .def_property_readonly(
            "display_window",
            [](const PyLayer& l) { return window_tuple(l.layer->display_window()); },
            "The display window (xbegin, ybegin, xend, yend), ends exclusive.")
        .def_property_readonly(
            "shape",
            [](const PyLayer& l) {
                const OIIO::ROI r = l.layer->data_window();
                return py::make_tuple(r.height(), r.width());
            },
            "(height, width) of the data window: the shape of matte().")
        .def_property_readonly(
            "channels", [](const PyLayer& l) { return l.layer->channel_names(); },
            "The rank channels in rank order, id then coverage (e.g. CryptoObject00.R, ...G).")
        .def_property_readonly(
            "id_channel_type", [](const PyLayer& l) { return l.layer->id_channel_type(); },
            "The type of the id channels: \"float\" when sound, \"half\" in a corrupt file.")
        .def_property_readonly(
            "manifest_source",
            [](const PyLayer& l) {
                return std::string(manifest_source_name(l.layer->manifest_source()));
            },
            "Where the manifest comes from: \"inline\", \"sidecar\" or \"none\".")
        .def_property_readonly(
            "manifest",
            [](PyLayer& l) {
                if (!l.manifest_cache)
                    l.manifest_cache = manifest_dict(manifest_nogil(*l.layer));
                return l.manifest_cache.attr("copy")();  // callers may edit theirs
            },
            R"doc(The manifest as a dict {name: id_hex} ("%08x" of the id bits, exponent fix applied).

Parsed on first use (GIL released). A missing or broken manifest gives an empty or partial dict
and warnings (see ``warnings``): extraction by name does not need it, names are hashed. Raises
idmatte.Error only for a sidecar path that could reach outside the file's folder.
)doc")
        .def_property_readonly(
            "warnings",
            [](const PyLayer& l) {
                py::gil_scoped_release release;
                return l.layer->warnings();
            },
            "Problems found in the header and the manifest, one message each.")
        .def(
            "validate",
            [](const PyLayer& l, int nthreads) {
                py::gil_scoped_release release;
                return idmatte::validate(*l.layer, nthreads);
            },
            py::kw_only(), py::arg("nthreads") = 0,
            R"doc(Check the layer against FORMAT.md: a list of problems, empty when it is sound.

The same check as the CLI's ``--info:check=1`` (validate.h): the header and manifest warnings
(``warnings``); missing conversion metadata or manifest; both an inline and a sidecar manifest;
manifest ids that are not the hash of their name; pixels that cannot be read; id samples that
are not valid ids (float exponent 0 or 255), one id in two ranks of a pixel, NaN or infinite
coverage, ids with coverage that the manifest does not name. Each kind of pixel problem is one
message with its count and first example in scanline order. Reads the pixels (kept, as for
matte()). Never raises for a broken file: what is wrong is the result. GIL released.
)doc")
        .def(
            "select",
            [](const PyLayer& l, py::object items) {
                ListArg arg = list_argument(items, "select");
                PySelection sel;
                sel.layer = l.layer->name();
                {
                    py::gil_scoped_release release;
                    sel.selection = arg.resolved ? *arg.resolved
                                                 : l.layer->select(arg.entries, &sel.unmatched);
                }
                sel.entries = std::move(arg.entries);
                return sel;
            },
            py::arg("items"),
            R"doc(Resolve a list once into a Selection (GIL released while resolving).

``items`` is list text (str: commas, quotes and escapes as Nuke writes them) or a list of entries
(one pattern per item, no comma splitting). See matte() for the entry grammar.
)doc")
        .def(
            "matte",
            [](const PyLayer& l, py::object items, int nthreads) {
                const ListArg arg = list_argument(items, "matte");
                OIIO::ImageBuf buf;
                {
                    py::gil_scoped_release release;
                    buf = arg.matte(*l.layer, nthreads);
                }
                return image_to_numpy(std::move(buf), true);
            },
            py::arg("items"), py::kw_only(), py::arg("nthreads") = 0,
            R"doc(The matte of a list: numpy float32 (height, width) over the data window.

Per pixel, the summed coverage of the ranks whose id the list selects (exact 32-bit equality).

``items`` is one of
- a str: Nuke-style list text, e.g. 'bunny*, "comma, inside", <0.25>' (parsed by parse_list);
- a list (or any other iterable) of str: one entry per item, no comma splitting and no quotes, e.g.
  ["bunny1:*", "ground"];
- a Selection from select().
An entry is a name pattern: unescaped * ? [...] are wildcards matched against the manifest
names (escape_name() makes an entry that matches a name literally); an entry without wildcards
is hashed, so it works even when the manifest lacks the name; ``<number>`` is a raw float id.

``nthreads``: 0 uses OpenImageIO's thread setting, 1 runs in the calling thread only.
A layer's first matte is streamed from the file a band of rows at a time and nothing is kept
(a one-off matte costs the matte's memory, not the layer's); a second matte of the same layer
decodes its ranks into the shared cache, and later ones are re-extractions (milliseconds).
Call ranks() first to cache from the start. The GIL is released while reading and computing,
so other Python threads run meanwhile. The array owns the C++ buffer (no copy).
Raises idmatte.Error for bad list text or a layer that cannot be decoded (e.g. half-float ids),
TypeError for anything but str, list/tuple of str or Selection.
)doc")
        .def(
            "pick",
            [](const PyLayer& l, int x, int y, const std::string& mode_text, py::object current,
               int nthreads) {
                const PickMode mode = parse_pick_mode(mode_text);
                ListArg arg = list_argument(current, "pick: current", true);
                Pick picked;
                std::vector<std::string> edited;
                const Manifest* manifest = nullptr;
                {
                    py::gil_scoped_release release;
                    manifest = &l.layer->manifest();
                    const Selection sel = arg.resolve(*l.layer);
                    picked = idmatte::pick(*l.layer->ranks(nthreads), x, y, mode, sel);
                    edited = apply_pick(arg.entries, picked, mode, *manifest, l.layer->hash());
                }
                py::dict out;
                out["found"] = picked.found;
                out["id"] = picked.found ? py::object(py::str(id_hex(picked.id))) : py::none();
                out["name"] = picked.found ? name_or_none(*manifest, picked.id) : py::none();
                out["coverage"] = picked.found ? picked.coverage : 0.f;
                out["rank"] = picked.rank;
                out["entry"] = picked.found ? py::object(py::str(entry_for_id(picked.id, *manifest)))
                                            : py::none();
                out["entries"] = edited;
                out["list"] = format_list(edited);
                return out;
            },
            py::arg("x"), py::arg("y"), py::arg("mode") = "add", py::arg("current") = py::none(),
            py::kw_only(), py::arg("nthreads") = 0,
            R"doc(The eyedropper at pixel (x, y) (image coordinates), and the list it edits.

mode "add": the highest-ranked id there that is not 0, has coverage > 0 and is not yet selected
by ``current``; mode "remove": the highest-ranked id there that ``current`` selects.
``current`` is the list being edited (str list text, list of entries, Selection, or None).

Returns a dict:
  found     False when there is nothing to add or remove there (or (x, y) is outside the
            data window); the other fields are then None / 0 / -1
  id        the id's "%08x" spelling
  name      its manifest name, or None when the manifest does not name it
  coverage  its coverage at that pixel
  rank      its rank there (0 = highest)
  entry     the entry the id is picked as (escaped name, or <float> without a name)
  entries   ``current`` edited by the pick: "add" appends ``entry``; "remove" drops every
            entry that selects exactly that id (wildcard entries are kept)
  list      ``entries`` as list text
GIL released while reading the pixels.
)doc")
        .def(
            "keyable",
            [](const PyLayer& l, int nthreads) {
                OIIO::ImageBuf buf;
                {
                    py::gil_scoped_release release;
                    buf = idmatte::keyable(*l.layer->ranks(nthreads), {}, nthreads);
                }
                return image_to_numpy(std::move(buf), false);
            },
            py::kw_only(), py::arg("nthreads") = 0,
            R"doc(The keyable image: numpy float32 (height, width, 3) over the data window.

R and G are the coverage-weighted id colours (the reference tools' formula), B is the rank-0 id
itself, bit-exact, so a sample of B is an id: idmatte.id_hex(img[y, x, 2]). GIL released.
)doc")
        .def(
            "preview",
            [](const PyLayer& l, const std::string& mode_text, py::object highlight,
               int nthreads) {
                const PreviewMode mode = parse_preview_mode(mode_text);
                ListArg arg = list_argument(highlight, "preview: highlight", true);
                OIIO::ImageBuf buf;
                {
                    py::gil_scoped_release release;
                    const Selection sel = arg.resolve(*l.layer);
                    buf = idmatte::preview(*l.layer->ranks(nthreads), mode, sel, {}, nthreads);
                }
                return image_to_numpy(std::move(buf), false);
            },
            py::arg("mode") = "colors", py::arg("highlight") = py::none(), py::kw_only(),
            py::arg("nthreads") = 0,
            R"doc(An RGB preview: numpy float32 (height, width, 3) over the data window.

mode "colors": per-id colours blended by coverage, as artists know them from Nuke (the same id
gets the same colour in every tool); "edges": those colours weighted by 2 * rank-1 coverage, so
only boundaries between ids light up. Pixels selected by ``highlight`` (a list, as matte()
takes) are lifted halfway to white by their matte. GIL released.
)doc")
        .def(
            "ranks",
            [](const PyLayer& l, std::optional<std::array<int, 4>> window, int nthreads) {
                std::shared_ptr<const RankImage> ranks;
                {
                    py::gil_scoped_release release;
                    ranks = window ? l.layer->ranks(OIIO::ROI((*window)[0], (*window)[2],
                                                              (*window)[1], (*window)[3]),
                                                    nthreads)
                                   : l.layer->ranks(nthreads);
                }
                return rank_views(std::move(ranks));
            },
            py::kw_only(), py::arg("window") = py::none(), py::arg("nthreads") = 0,
            R"doc(The decoded rank pixels: (ids, coverage), each shape (height, width, depth).

ids are the id bits as uint32, coverage float32, in rank order; both are read-only views into
the layer's decoded pixels (no copy). ``ids.view(numpy.float32)`` gives the float ids.
``window`` (xbegin, ybegin, xend, yend), clipped to the data window, decodes only the
scanlines or tiles it touches and returns just that region. GIL released while reading.
)doc")
        .def(
            "premult",
            [](const PyLayer& l, py::object items, int nthreads) {
                const ListArg arg = list_argument(items, "premult");
                if (!l.file)  // merge() and encrypt() make layers in memory, without a file
                    throw Error(ErrorKind::Usage, l.layer->context(),
                                "a layer made in memory has no beauty to premultiply");
                OIIO::ImageBuf buf;
                {
                    py::gil_scoped_release release;
                    buf = premultiply(read_beauty(*l.file, *l.layer, {}, nthreads),
                                      arg.matte(*l.layer, nthreads), {}, nthreads);
                }
                return image_to_numpy(std::move(buf), false);
            },
            py::arg("items"), py::kw_only(), py::arg("nthreads") = 0,
            R"doc(The beauty premultiplied by the matte of a list, as the CLI's ``--premult``.

numpy float32 (height, width, 4): R G B A of the beauty (the layer's own part when it has R, G,
B, else the first part that does) times the matte. ``items`` as for matte(). GIL released.
)doc")
        .def("__repr__", [](const PyLayer& l) {
            const OIIO::ROI r = l.layer->data_window();
            return "<idmatte.Layer '" + l.layer->name() + "' of '" + l.layer->file_path() + "': "
                   + std::to_string(l.layer->depth()) + " ranks, " + std::to_string(r.width())
                   + "x" + std::to_string(r.height()) + ">";
        });

    // ---------------------------------------------------------------------------------------
    py::class_<PyFile>(m, "File", R"doc(A ranked ID-coverage EXR: the headers of every part and the
layers they declare.

Made by idmatte.open(). Opening reads headers only; a layer's manifest and pixels are read when
first needed. Immutable and safe to share between threads.
)doc")
        .def_property_readonly(
            "path", [](const PyFile& f) { return f.file->path(); }, "The path it was opened as.")
        .def_property_readonly(
            "layers", [](const PyFile& f) { return f.file->layer_names(); },
            "The layer names, sorted, e.g. [\"CryptoAsset\", \"CryptoMaterial\", \"CryptoObject\"].")
        .def_property_readonly(
            "subimages", [](const PyFile& f) { return f.file->specs().size(); },
            "Number of subimages (parts of a multi-part EXR).")
        .def_property_readonly(
            "warnings", [](const PyFile& f) { return f.file->warnings(); },
            "Problems found in the headers, one message each.")
        .def(
            "layer",
            [](const PyFile& f, const std::string& name) {
                return PyLayer { f.file->layer(name), f.file, py::object() };
            },
            py::arg("name") = "",
            R"doc(The layer of that name: an exact name, or an unambiguous suffix after a '.'
("CryptoObject" finds "ViewLayer.CryptoObject"). The default "" finds the only layer.

Raises idmatte.Error listing the layers there are when none or several match.
)doc")
        .def(
            "find_layer",
            [](const PyFile& f, const std::string& name) -> py::object {
                LayerRef layer = f.file->find_layer(name);
                if (!layer)
                    return py::none();
                return py::cast(PyLayer { layer, f.file, py::object() });
            },
            py::arg("name") = "",
            "Like layer(), but returns None instead of raising when none or several match.")
        .def(
            "info",
            [](const PyFile& f, bool check, int nthreads) {
                std::string text;
                {
                    py::gil_scoped_release release;
                    DescribeOptions options;
                    options.check = check;
                    options.nthreads = nthreads;
                    text = to_json(describe(*f.file, options), -1);
                }
                return py::module_::import("json").attr("loads")(text);
            },
            py::arg("check") = false, py::kw_only(), py::arg("nthreads") = 0,
            R"doc(What the file holds, as a dict: the model the CLI's ``--info:format=json`` prints.

{"file", "subimages": [{"index", "name", "nchannels", "tiled", "data_window",
"display_window"}], "layers": [{"name", "key", "subimage", "hash", "conversion", "depth",
"channels", "id_channel_type", "manifest": {"source", "path", "names", "ids"}, "data_window",
"display_window", "warnings"}], "warnings"}; windows are {"x", "y", "width", "height"}, absent
values None. ``check=True`` validates every layer (as ``--info:check=1``; reads the pixels) and
adds "problems", empty when the file is sound. GIL released.
)doc")
        .def(
            "beauty",
            [](const PyFile& f, int nthreads) {
                OIIO::ImageBuf buf;
                {
                    py::gil_scoped_release release;
                    buf = read_beauty(*f.file, {}, nthreads);
                }
                return image_to_numpy(std::move(buf), false);
            },
            py::kw_only(), py::arg("nthreads") = 0,
            R"doc(The beauty: numpy float32 (height, width, 4), R G B A over its part's data window.

From the first part with channels R, G and B (A is 1 where the part has none), read through the
same checked EXR reader as the ranks. Raises idmatte.Error when no part has them. GIL released.
)doc")
        .def("__repr__", [](const PyFile& f) {
            return "<idmatte.File '" + f.file->path()
                   + "': " + OIIO::Strutil::join(f.file->layer_names(), ", ") + ">";
        });

    m.def("default_ocio_config", &default_ocio_config,
          "The OCIO config display colour uses: $OCIO when set, else the one shipped with "
          "idmatte (\"\" when neither is found).");

    m.def(
        "open",
        [](py::object path) {
            const std::string p = path_argument(path, "open");
            FileRef file;
            {
                py::gil_scoped_release release;
                file = Cache::shared()->open(p);
            }
            return PyFile { file };
        },
        py::arg("path"),
        R"doc(Open a ranked ID-coverage (Cryptomatte) EXR: read its headers and find its layers.

Lazy: only headers are read here; manifests and pixels are read when first needed. Every part
of a multi-part file is searched, scanline and tiled files alike. The GIL is released while
reading. Opening a file again while it is unchanged on disk gives the same headers, manifests
and decoded pixels (the shared cache, see cache_stats()); a file re-rendered since is read
again. Raises idmatte.Error when the file cannot be read or declares no layer.

>>> f = idmatte.open("render.exr")
>>> f.layers
['CryptoAsset', 'CryptoMaterial', 'CryptoObject']
)doc");
}
