// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// File (file.h) and idmatte.open: the headers of a file and the layers they declare.
#include "py_common.h"

#include <idmatte/cache.h>

#include <OpenImageIO/strutil.h>

using namespace idmatte;
using namespace idmatte::python;

namespace {

void declare_file_class(py::module_& m)
{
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
                return PyLayer { f.file->layer(name), f.file };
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
                return py::cast(PyLayer { layer, f.file });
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
}

void declare_open(py::module_& m)
{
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

}  // namespace

void declare_file(py::module_& m)
{
    declare_file_class(m);
    declare_open(m);
}
