// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Authoring (author.h): merge, Layer.encrypt, write_layers and pack. Results are in-memory
// layers, held by Python as any Layer.
#include "py_common.h"

#include <idmatte/author.h>
#include <idmatte/beauty.h>

#include <cstring>
#include <map>

using namespace idmatte;
using namespace idmatte::python;

namespace {

// A float32 array of shape (h, w) or (h, w, c) as an image whose data window starts at
// `origin` inside `display`; TypeError otherwise.
OIIO::ImageBuf array_image(py::handle obj, const OIIO::ROI& origin, const OIIO::ROI& display,
                           int channels, const char* what)
{
    py::object np = py::module_::import("numpy");
    py::array_t<float, py::array::c_style | py::array::forcecast> arr
        = np.attr("ascontiguousarray")(obj, py::arg("dtype") = np.attr("float32"));
    const int c = arr.ndim() == 3 ? int(arr.shape(2)) : 1;
    if ((arr.ndim() != 2 && arr.ndim() != 3) || c != channels)
        throw py::type_error(std::string(what) + ": expected a float32 array of shape (h, w"
                             + (channels == 1 ? ")" : ", " + std::to_string(channels) + ")"));
    OIIO::ImageSpec spec(int(arr.shape(1)), int(arr.shape(0)), c, OIIO::TypeDesc::FLOAT);
    spec.x = origin.xbegin, spec.y = origin.ybegin;
    spec.full_x = display.xbegin, spec.full_y = display.ybegin;
    spec.full_width = display.width(), spec.full_height = display.height();
    if (c == 4) {
        spec.channelnames = { "R", "G", "B", "A" };
        spec.alpha_channel = 3;
    } else {
        spec.channelnames = { "A" };
    }
    OIIO::ImageBuf buf(spec, OIIO::InitializePixels::No);
    std::memcpy(buf.localpixels(), arr.data(), size_t(arr.size()) * sizeof(float));
    return buf;
}

// Warnings of the C++ call as Python warnings (with the GIL held).
void warn_all(const std::vector<std::string>& warnings)
{
    for (const std::string& w : warnings)
        if (PyErr_WarnEx(PyExc_UserWarning, w.c_str(), 2) < 0)
            throw py::error_already_set();
}

// A pack item: a path, or (path, {layer: new name}).
PackInput pack_input(py::handle item)
{
    if (py::isinstance<py::tuple>(item) && py::len(item) == 2) {
        const py::tuple pair = py::reinterpret_borrow<py::tuple>(item);
        return PackInput(path_argument(pair[0], "pack"),
                         py::cast<std::map<std::string, std::string>>(pair[1]));
    }
    return PackInput(path_argument(item, "pack"));
}

// merge_beauty's argument: a File's beauty, an RGBA array at the origin, or None (nothing).
OIIO::ImageBuf beauty_argument(py::handle obj, const char* what, int nthreads)
{
    if (obj.is_none())
        return {};
    if (py::isinstance<PyFile>(obj)) {
        const FileRef file = py::cast<const PyFile&>(obj).file;
        py::gil_scoped_release release;
        return read_beauty(*file, {}, nthreads);
    }
    const py::array arr = py::array::ensure(obj);
    const OIIO::ROI origin(0, arr && arr.ndim() >= 2 ? int(arr.shape(1)) : 0, 0,
                           arr && arr.ndim() >= 2 ? int(arr.shape(0)) : 0);
    return array_image(obj, origin, origin, 4, what);
}

std::string list_text(py::handle obj, const char* what)
{
    const ListArg arg = list_argument(obj, what, true);
    return arg.given ? format_list(arg.entries) : std::string();
}

}  // namespace

void declare_author(py::module_& m)
{
    m.def(
        "merge",
        [](const PyLayer& a, const PyLayer& b, const std::string& mode, py::object drop_a,
           py::object drop_b, std::optional<int> depth, int nthreads) {
            MergeOptions options;
            options.mode = parse_merge_mode(mode, "merge: mode");
            options.drop_a = list_text(drop_a, "merge: drop_a");
            options.drop_b = list_text(drop_b, "merge: drop_b");
            options.depth = depth;
            std::vector<std::string> warnings;
            options.warnings = &warnings;
            LayerRef merged;
            {
                py::gil_scoped_release release;
                merged = merge_layers(*a.layer, *b.layer, options, {}, nthreads);
            }
            warn_all(warnings);
            return PyLayer { merged, nullptr };
        },
        py::arg("a"), py::arg("b"), py::kw_only(), py::arg("mode") = "over",
        py::arg("drop_a") = py::none(), py::arg("drop_b") = py::none(),
        py::arg("depth") = py::none(), py::arg("nthreads") = 0,
        R"doc(Merge layer ``a`` (foreground) with ``b`` (background) into a new in-memory Layer.

Per pixel, with alpha_A the sum of A's non-null coverages: ``mode="over"`` gives
c = c_A + (1 - alpha_A) c_B, ``"plus"`` c = c_A + c_B (exact for renders split by holdouts).
``drop_a`` / ``drop_b`` (lists, as for matte()) remove ids from an input first; their coverage
becomes the null id. Pairs of one id are summed, sorted by coverage and truncated to ``depth``
(default: the larger input depth); the largest loss is in the result's header
``idmatte/merge/max_dropped_coverage`` and a UserWarning above 1e-3, as are manifest collisions.
The manifest is the union. Every Layer method works on the result; write it with
write_layers(). Different display windows or hashes raise idmatte.Error. GIL released.
)doc");

    auto layer_cls = py::reinterpret_borrow<py::class_<PyLayer>>(m.attr("Layer"));
    layer_cls.def(
        "encrypt",
        [](const PyLayer& l, const std::string& name, py::object matte_obj, const std::string& mode,
           std::optional<int> depth, int nthreads) {
            EncryptOptions options;
            options.mode = parse_encrypt_mode(mode, "encrypt: mode");
            options.depth = depth;
            std::vector<std::string> warnings;
            options.warnings = &warnings;
            const OIIO::ImageBuf matte = array_image(matte_obj, l.layer->data_window(),
                                                     l.layer->display_window(), 1, "encrypt");
            LayerRef encrypted;
            {
                py::gil_scoped_release release;
                encrypted = encrypt(*l.layer, name, matte, options, {}, nthreads);
            }
            warn_all(warnings);
            return PyLayer { encrypted, nullptr };
        },
        py::arg("name"), py::arg("matte"), py::kw_only(), py::arg("mode") = "over",
        py::arg("depth") = py::none(), py::arg("nthreads") = 0,
        R"doc(This layer with ``matte`` added as the id of ``name`` (Psyop's Encryptomatte).

``matte``: float32 (h, w) over the layer's data window. ``mode="over"`` gives the new id the
matte a and scales the existing ids by (1 - a); ``"under"`` gives it a * (1 - the existing
non-null coverage) and keeps the others; ``"plus"`` gives it a and keeps the others (a matte
already held out). The id is MurmurHash3 of the name and the name joins the manifest; a name
whose id the manifest gives to another name raises idmatte.Error naming both. Returns a new
in-memory Layer (depth: the layer's unless given). GIL released.
)doc");

    m.def(
        "write_layers",
        [](py::object path_obj, const std::vector<PyLayer>& layers, py::object beauty_obj,
           const std::string& compression, int nthreads) {
            const std::string path = path_argument(path_obj, "write_layers");
            std::vector<LayerRef> refs;
            for (const PyLayer& l : layers)
                refs.push_back(l.layer);
            OIIO::ImageBuf beauty;
            if (!beauty_obj.is_none() && !refs.empty())
                beauty = array_image(beauty_obj, refs.front()->data_window(),
                                     refs.front()->display_window(), 4, "write_layers: beauty");
            WriteLayersOptions options;
            options.compression = compression;
            options.nthreads = nthreads;
            py::gil_scoped_release release;
            write_layers(path, refs, beauty, options);
        },
        py::arg("path"), py::arg("layers"), py::arg("beauty") = py::none(), py::kw_only(),
        py::arg("compression") = "zips", py::arg("nthreads") = 0,
        R"doc(Write layers (from files, merge() or encrypt()) into one Cryptomatte EXR.

Float32 rank channels ``<layer>NN.R/G/B/A``, each layer's metadata under the key derived from
its name with its manifest inline, lossless ``compression``, written atomically; the layers'
own files are never overwritten. ``beauty``: None or float32 (h, w, 4) premultiplied RGBA at
the first layer's data window. Two layers of one name, or different display windows, raise
idmatte.Error naming both files. GIL released.
)doc");

    m.def(
        "pack",
        [](py::object paths_obj, py::object out_obj, const std::string& compression,
           int nthreads) {
            std::vector<PackInput> inputs;
            for (py::handle p : paths_obj)
                inputs.push_back(pack_input(p));
            const std::string out = path_argument(out_obj, "pack");
            WriteLayersOptions options;
            options.compression = compression;
            options.nthreads = nthreads;
            py::gil_scoped_release release;
            pack(inputs, out, options);
        },
        py::arg("paths"), py::arg("out"), py::kw_only(), py::arg("compression") = "zips",
        py::arg("nthreads") = 0,
        R"doc(Pack the crypto layers of several files, and the first file's beauty, into one EXR.

Each item of ``paths`` is a path, or a pair (path, {layer: new_name}) renaming layers of that
file (a full name or unambiguous suffix; the rank channels and the metadata key follow the new
name). As write_layers(); two layers of one name raise idmatte.Error naming both files (rename
one). GIL released.
)doc");

    m.def(
        "merge_beauty",
        [](py::object a_obj, py::object b_obj, const std::string& mode, int nthreads) {
            const MergeMode m = parse_merge_mode(mode, "merge_beauty: mode");
            const OIIO::ImageBuf a = beauty_argument(a_obj, "merge_beauty: a", nthreads);
            const OIIO::ImageBuf b = beauty_argument(b_obj, "merge_beauty: b", nthreads);
            OIIO::ImageBuf out;
            {
                py::gil_scoped_release release;
                out = merge_beauty(a, b, m, {}, nthreads);
            }
            return image_to_numpy(std::move(out), false);
        },
        py::arg("a"), py::arg("b"), py::kw_only(), py::arg("mode") = "over",
        py::arg("nthreads") = 0,
        R"doc(The beauty of a merge: A over B (premultiplied), or A + B for ``mode="plus"``.

``a`` and ``b``: an idmatte.File (its beauty, at its data window) or float32 (h, w, 4)
premultiplied RGBA starting at pixel (0, 0); one may be None (the other is returned). Returns
float32 (h, w, 4) over the union of the two data windows (0 where one is missing), the beauty
to give write_layers() with a merge() of the same files. GIL released.
)doc");
}
