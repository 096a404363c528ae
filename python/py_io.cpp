// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Writing arrays and mattes as EXR through the core (output.h, write.h): a temporary name in
// the destination folder, renamed when complete, no DateTime stamp, the input never
// overwritten, and the header every front end writes.
#include "py_common.h"

#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>

#include <cstring>

using namespace idmatte;
using namespace idmatte::python;

namespace {

OIIO::ParamValueList string_attributes(py::handle attrs)
{
    OIIO::ParamValueList out;
    if (attrs.is_none())
        return out;
    if (!py::isinstance<py::dict>(attrs))
        throw py::type_error("attributes: expected a dict {str: str}");
    for (auto item : py::reinterpret_borrow<py::dict>(attrs)) {
        if (!py::isinstance<py::str>(item.first) || !py::isinstance<py::str>(item.second))
            throw py::type_error("attributes: keys and values must be str");
        out.attribute(item.first.cast<std::string>(), item.second.cast<std::string>());
    }
    return out;
}

}  // namespace

void declare_io(py::module_& m)
{
    m.def(
        "_write_exr",
        [](py::object path_obj, py::object array_obj, std::pair<int, int> origin,
           std::tuple<int, int, int, int> display, py::object channels_obj, py::object attrs,
           const std::string& compression) {
            // idmatte.write_exr (_interop.py) has checked the array and chosen the windows and
            // the default channel names; this only converts and writes.
            const std::string path = path_argument(path_obj, "write_exr");
            py::object np = py::module_::import("numpy");
            py::array_t<float, py::array::c_style | py::array::forcecast> arr
                = np.attr("ascontiguousarray")(array_obj, py::arg("dtype") = np.attr("float32"));
            if (arr.ndim() != 2 && arr.ndim() != 3)
                throw py::type_error("write_exr: expected an array of shape (h, w) or (h, w, c)");
            const int h = int(arr.shape(0)), w = int(arr.shape(1));
            const int c = arr.ndim() == 3 ? int(arr.shape(2)) : 1;
            const std::vector<std::string> channels
                = string_sequence(channels_obj, "write_exr: channels");
            if (int(channels.size()) != c)
                throw Error(ErrorKind::Usage, path, std::to_string(channels.size()) + " channel names for "
                                      + std::to_string(c) + " channels");
            OIIO::ImageSpec spec(w, h, c, OIIO::TypeDesc::FLOAT);
            spec.x = origin.first, spec.y = origin.second;
            spec.full_x = std::get<0>(display), spec.full_y = std::get<1>(display);
            spec.full_width = std::get<2>(display) - std::get<0>(display);
            spec.full_height = std::get<3>(display) - std::get<1>(display);
            spec.channelnames = channels;
            spec.alpha_channel = -1;
            WriteImageOptions options;
            options.compression = compression;
            options.attributes = string_attributes(attrs);
            OIIO::ImageBuf buf(spec, OIIO::InitializePixels::No);
            std::memcpy(buf.localpixels(), arr.data(), size_t(w) * size_t(h) * size_t(c) * 4);
            require_exr(path);
            options.type = OIIO::TypeDesc::FLOAT;
            py::gil_scoped_release release;
            write_image(buf, path, options);
        },
        py::arg("path"), py::arg("array"), py::arg("origin"), py::arg("display_window"),
        py::arg("channels"), py::arg("attributes") = py::none(), py::arg("compression") = "zip",
        "Write an array as a float EXR atomically (internal; see idmatte.write_exr).");

    auto layer_cls = py::reinterpret_borrow<py::class_<PyLayer>>(m.attr("Layer"));
    layer_cls.def(
        "save_matte",
        [](const PyLayer& l, py::object items, py::object path_obj, const std::string& compression,
           int nthreads) {
            ListArg arg = list_argument(items, "save_matte");
            const std::string path = path_argument(path_obj, "save_matte");
            require_exr(path);
            py::gil_scoped_release release;
            write_matte(arg.matte(*l.layer, nthreads), *l.layer, format_list(arg.entries), path,
                        exr_options(compression, l.layer->file_path(), nthreads));
        },
        py::arg("items"), py::arg("path"), py::kw_only(), py::arg("compression") = "zip",
        py::arg("nthreads") = 0,
        R"doc(Write the matte of a list as an EXR, as the CLI's --matte ... -o does.

One float channel "A", the layer's data and display windows, and in the header the list it was
made from (``idmatte/matte_list``, list text), the layer (``idmatte/layer``) and the input
(``idmatte/source``), the same header the CLI writes, and no DateTime stamp, so the same input
and list always give the same bytes. Written to a temporary name in the same folder and renamed
when complete: a failure leaves nothing behind, and the input file is never overwritten.
``items`` as for matte(). ``compression`` is lossless (zip, zip:1 to zip:9, zips, piz, rle,
none): a lossy one is an Error, as for the CLI. GIL released.
)doc");
}
