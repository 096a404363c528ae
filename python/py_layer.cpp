// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Layer (layer.h, matte.h): one ranked ID-coverage layer, the kernels that key it and the pictures
// of its ids. One declare_layer_<group> per group of methods, so each stays short.
#include "py_common.h"

#include <array>
#include <optional>

using namespace idmatte;
using namespace idmatte::python;

namespace {

const char* const k_windows_doc
    = "Windows are tuples (xbegin, ybegin, xend, yend) in image coordinates, ends exclusive, as\n"
      "OpenImageIO's ROI: width = xend - xbegin. Arrays cover the data window: pixel (x, y) of\n"
      "the image is array[y - ybegin, x - xbegin].";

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

// What a layer is: its name, file, hash, windows and channels.
void declare_layer_identity(py::class_<PyLayer>& cls)
{
    cls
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
        .def("__repr__", [](const PyLayer& l) {
            const OIIO::ROI r = l.layer->data_window();
            return "<idmatte.Layer '" + l.layer->name() + "' of '" + l.layer->file_path() + "': "
                   + std::to_string(l.layer->depth()) + " ranks, " + std::to_string(r.width())
                   + "x" + std::to_string(r.height()) + ">";
        });
}

// The names of a layer's ids, and what is wrong with it.
void declare_layer_manifest(py::class_<PyLayer>& cls)
{
    cls
        .def_property_readonly(
            "manifest_source",
            [](const PyLayer& l) {
                return std::string(manifest_source_name(l.layer->manifest_source()));
            },
            "Where the manifest comes from: \"inline\", \"sidecar\" or \"none\".")
        .def_property_readonly(
            "manifest", [](const PyLayer& l) { return manifest_mapping(l); },
            R"doc(The manifest: a read-only mapping {name: id_hex} ("%08x" of the id bits, exponent
fix applied), an idmatte.Manifest.

Parsed on first use (GIL released), and lazily: ``len``, ``in``, lookup and iteration (by name)
make no Python object per name until one is asked for, so 250,000 names cost nothing up front;
``dict(L.manifest)`` makes a dict. A missing or broken manifest gives an empty or partial
mapping and warnings (see ``warnings``): extraction by name does not need it, names are hashed.
Raises idmatte.Error only for a sidecar path that could reach outside the file's folder.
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
)doc");
}

// Lists into mattes: select, matte, premult.
void declare_layer_mattes(py::class_<PyLayer>& cls)
{
    cls
        .def(
            "select",
            [](const PyLayer& l, py::object items) {
                ListArg arg = list_argument(items, "select");
                PySelection sel;
                sel.layer = l.layer->name();
                {
                    py::gil_scoped_release release;
                    CheckedList checked = arg.check(*l.layer);
                    sel.selection = std::move(checked.selection);
                    sel.unmatched = std::move(checked.unmatched);
                    sel.diagnostics = std::move(checked.diagnostics);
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
            [](const PyLayer& l, py::object items, int nthreads, bool strict) {
                const ListArg arg = list_argument(items, "matte");
                CheckedList checked;
                {
                    py::gil_scoped_release release;
                    checked = arg.check(*l.layer);
                }
                report_diagnostics(*l.layer, checked, strict);  // before the work
                OIIO::ImageBuf buf;
                {
                    py::gil_scoped_release release;
                    buf = idmatte::matte(*l.layer, checked.selection, nthreads);
                }
                return image_to_numpy(std::move(buf), true);
            },
            py::arg("items"), py::kw_only(), py::arg("nthreads") = 0, py::arg("strict") = false,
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
A list that names something the layer does not have (a pattern matching no name, a name the
manifest lacks, an empty list) emits an idmatte.UnmatchedWarning naming the entry and the closest
manifest name, as the CLI warns: ``python -W error`` or
``warnings.simplefilter("error", idmatte.UnmatchedWarning)`` makes it an exception. ``strict=True`` raises idmatte.UsageError instead, before any work.
Raises idmatte.Error for bad list text or a layer that cannot be decoded (e.g. half-float ids),
TypeError for anything but str, list/tuple of str or Selection.
)doc")
        .def(
            "premult",
            [](const PyLayer& l, py::object items, int nthreads) {
                const ListArg arg = list_argument(items, "premult");
                if (!l.file)  // from_imagebuf(), merge() and encrypt() make layers in memory
                    throw Error(ErrorKind::Usage, l.layer->context(),
                                "a layer made in memory has no beauty to premultiply (multiply "
                                "your own RGBA by matte())");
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
)doc");
}

// The eyedropper.
void declare_layer_pick(py::class_<PyLayer>& cls)
{
    cls
        .def(
            "pick",
            [](const PyLayer& l, int x, int y, const std::string& mode_text, py::object current,
               int nthreads) {
                const PickMode mode = parse_pick_mode(mode_text);
                ListArg arg = list_argument(current, "pick: current", true);
                std::string record;
                {
                    py::gil_scoped_release release;
                    const Selection selected = arg.resolve(*l.layer);
                    record = pick_record(*l.layer->ranks(nthreads), l.layer->manifest(),
                                         l.layer->hash(), x, y, mode, arg.entries, false,
                                         &selected).to_json();
                }
                return py::module_::import("json").attr("loads")(record);
            },
            py::arg("x"), py::arg("y"), py::arg("mode") = "add", py::arg("current") = py::none(),
            py::kw_only(), py::arg("nthreads") = 0,
            R"doc(The eyedropper at pixel (x, y) (image coordinates), and the list it edits.

mode "add": the highest-ranked id there that is not 0, has coverage > 0 and is not yet selected
by ``current``; mode "remove": the highest-ranked id there that ``current`` selects.
``current`` is the list being edited (str list text, list of entries, Selection, or None).

Returns a dict, the record the CLI's ``--pick:format=json`` prints (pick.h PickRecord):
  x, y      as given; origin "top"; mode "add" or "remove"
  found     False when there is nothing to add or remove there (or (x, y) is outside the
            data window); id, coverage, rank and entry are then None
  id        the id's "%08x" spelling
  name      its manifest name, or None when the manifest does not name it
  coverage  its coverage at that pixel
  rank      its rank there (0 = highest)
  entry     the entry the id is picked as (escaped name, or <float> without a name)
  entries   ``current`` edited by the pick: "add" appends ``entry``; "remove" drops every
            entry that selects exactly that id (wildcard entries are kept)
  list      ``entries`` as list text
  ranks     the pixel's ranks that hold an id or coverage, top first: [{rank, id, name,
            coverage, entry, selected}] (``selected``: ``current`` selects it)
Raises idmatte.Error outside the image.
GIL released while reading the pixels.
)doc");
}

// Pictures of the ids and the raw ranks.
void declare_layer_images(py::class_<PyLayer>& cls)
{
    cls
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
)doc");
}


// numpy dtype -> the OpenImageIO type of a buffer holding it. Ids only survive float32; the
// others are here so that a buffer read as half or 8-bit reaches the core's type check (which
// names the channel and the type) instead of being converted by value here.
OIIO::TypeDesc pixel_type(const py::dtype& dtype)
{
    const char kind = dtype.kind();
    const size_t size = size_t(dtype.itemsize());
    if (kind == 'f')
        return size == 4 ? OIIO::TypeDesc::FLOAT : size == 2 ? OIIO::TypeDesc::HALF
                                                             : OIIO::TypeDesc::DOUBLE;
    if (kind == 'u')
        return size == 1 ? OIIO::TypeDesc::UINT8 : size == 2 ? OIIO::TypeDesc::UINT16
                                                             : OIIO::TypeDesc::UINT32;
    if (kind == 'i')
        return size == 1 ? OIIO::TypeDesc::INT8 : size == 2 ? OIIO::TypeDesc::INT16
                                                            : OIIO::TypeDesc::INT32;
    throw py::type_error("from_imagebuf: pixels of numpy type " + std::string(py::str(dtype.attr("name")))
                         + " are not an image");
}

// The pixels of a host's OpenImageIO ImageBuf (from Python: numpy pixels, their windows, channel
// names and string attributes, see _interop.py) as a C++ ImageBuf wrapping `pixels` (no copy).
// `stored`: the channel types the file stored, when they differ from the buffer's (ids read
// from a half file and converted to float are not ids).
OIIO::ImageBuf wrap_pixels(const py::array& pixels, const std::string& source,
                           std::tuple<int, int, int, int> data, std::tuple<int, int, int, int> display,
                           const std::vector<std::string>& channels,
                           const std::vector<std::string>& stored, const py::dict& attributes)
{
    const auto [x0, y0, x1, y1] = data;
    const auto [fx0, fy0, fx1, fy1] = display;
    OIIO::ImageSpec spec(x1 - x0, y1 - y0, int(channels.size()), pixel_type(pixels.dtype()));
    spec.x = x0, spec.y = y0;
    spec.full_x = fx0, spec.full_y = fy0, spec.full_width = fx1 - fx0, spec.full_height = fy1 - fy0;
    spec.channelnames = channels;
    // A channel is what the narrower of the two kept of it (as Layer::from_imagebuf judges a
    // C++ buffer by its native spec).
    for (const std::string& t : stored) {
        const OIIO::TypeDesc type(t);
        spec.channelformats.push_back(type.size() < spec.format.size() ? type : spec.format);
    }
    if (spec.channelformats.size() != channels.size())
        spec.channelformats.clear();
    for (auto item : attributes)
        spec.attribute(item.first.cast<std::string>(), item.second.cast<std::string>());
    if (pixels.ndim() != 3 || pixels.shape(0) != spec.height || pixels.shape(1) != spec.width
        || pixels.shape(2) != spec.nchannels || !(pixels.flags() & py::array::c_style))
        throw py::type_error("from_imagebuf: the pixels do not match the buffer's spec");
    OIIO::ImageBuf buf(source, spec, const_cast<void*>(pixels.data()));
    return buf;
}

// Layer.from_imagebuf's core: the layer `name` of the wrapped pixels; `manifest` (JSON text, or
// empty) replaces the buffer's own manifest.
LayerRef layer_from_pixels(OIIO::ImageBuf& buf, const std::string& name,
                           const std::string& manifest)
{
    LayerRef layer = Layer::from_imagebuf(buf, name);
    if (manifest.empty())
        return layer;
    // The key is known once the core has found the layer: read it again with that manifest.
    const std::string prefix = "cryptomatte/" + layer->key() + "/";
    buf.specmod().erase_attribute(prefix + "manif_file");
    buf.specmod().attribute(prefix + "manifest", manifest);
    return Layer::from_imagebuf(buf, name);
}

// Layers from pixels in memory (Layer::from_imagebuf).
void declare_layer_sources(py::class_<PyLayer>& cls)
{
    cls.def_static(
        "_from_pixels",
        [](py::array pixels, const std::string& source, std::tuple<int, int, int, int> data,
           std::tuple<int, int, int, int> display, py::object channels, py::object stored,
           py::dict attributes, const std::string& name, const std::string& manifest) {
            OIIO::ImageBuf buf;
            if (pixels.size() > 0)  // an empty pixels array stands for an empty ImageBuf
                buf = wrap_pixels(pixels, source, data, display,
                                  string_sequence(channels, "from_imagebuf: channels"),
                                  string_sequence(stored, "from_imagebuf: stored types"),
                                  attributes);
            py::gil_scoped_release release;
            return PyLayer { layer_from_pixels(buf, name, manifest), nullptr };
        },
        "Layer.from_imagebuf from the buffer's parts (internal; see Layer.from_imagebuf).");
}

}  // namespace

void declare_layer(py::module_& m)
{
    py::class_<PyLayer> cls(m, "Layer", (std::string(R"doc(One ranked ID-coverage layer of a file.

Made by File.layer(). Its manifest is parsed on first use and its pixels are read on first use
(only its own channels) and then kept, so many mattes from one Layer read the file once. A
Layer is immutable and safe to use from several threads; the heavy calls release the GIL.

)doc") + k_windows_doc).c_str());
    declare_layer_identity(cls);
    declare_layer_manifest(cls);
    declare_layer_mattes(cls);
    declare_layer_pick(cls);
    declare_layer_images(cls);
    declare_layer_sources(cls);
}
