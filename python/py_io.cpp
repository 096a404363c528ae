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

// An array (h, w) or (h, w, c) as a float ImageBuf with these windows and channel names.
OIIO::ImageBuf image_of_array(const std::string& path, py::object array_obj,
                              std::pair<int, int> origin, std::tuple<int, int, int, int> display,
                              py::object channels_obj)
{
    py::object np = py::module_::import("numpy");
    py::array_t<float, py::array::c_style | py::array::forcecast> arr
        = np.attr("ascontiguousarray")(array_obj, py::arg("dtype") = np.attr("float32"));
    if (arr.ndim() != 2 && arr.ndim() != 3)
        throw py::type_error("write_exr: expected an array of shape (h, w) or (h, w, c)");
    const int h = int(arr.shape(0)), w = int(arr.shape(1));
    const int c = arr.ndim() == 3 ? int(arr.shape(2)) : 1;
    const std::vector<std::string> channels = string_sequence(channels_obj, "write_exr: channels");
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
    OIIO::ImageBuf buf(spec, OIIO::InitializePixels::No);
    std::memcpy(buf.localpixels(), arr.data(), size_t(w) * size_t(h) * size_t(c) * 4);
    return buf;
}

}  // namespace

void declare_io(py::module_& m)
{
    m.def(
        "_write_exr",
        [](py::object path_obj, py::object array_obj, std::pair<int, int> origin,
           std::tuple<int, int, int, int> display, py::object channels_obj, py::object attrs,
           const std::string& compression, py::object protect_obj) {
            // idmatte.write_exr (_interop.py) has checked the array and chosen the windows and
            // the default channel names; this only converts and writes.
            const std::string path = path_argument(path_obj, "write_exr");
            const OIIO::ImageBuf buf = image_of_array(path, array_obj, origin, display, channels_obj);
            WriteImageOptions options;
            options.compression = compression;
            options.attributes = string_attributes(attrs);
            options.protect = string_sequence(protect_obj, "write_exr: protect");
            require_exr(path);
            options.type = OIIO::TypeDesc::FLOAT;
            py::gil_scoped_release release;
            write_image(buf, path, options);
        },
        py::arg("path"), py::arg("array"), py::arg("origin"), py::arg("display_window"),
        py::arg("channels"), py::arg("attributes") = py::none(), py::arg("compression") = "zip",
        py::arg("protect") = py::list(),
        "Write an array as a float EXR atomically, never over a file of ``protect`` (internal; "
        "see idmatte.write_exr).");

    m.def(
        "_write_display_picture",
        [](py::object path_obj, py::object array_obj) {
            // The viewer's saves: pixels already display-referred, 8 bits per channel.
            const std::string path = path_argument(path_obj, "write_display_picture");
            py::array a = py::array::ensure(array_obj);
            if (!a || a.ndim() != 3 || a.shape(2) != 3)
                throw py::type_error("write_display_picture: expected an array of shape (h, w, 3)");
            const int h = int(a.shape(0)), w = int(a.shape(1));
            const OIIO::ImageBuf buf = image_of_array(path, array_obj, { 0, 0 }, { 0, 0, w, h },
                                                      py::cast(std::vector<std::string> { "R", "G", "B" }));
            OutputOptions options;
            options.type = OIIO::TypeDesc::UINT8;
            py::gil_scoped_release release;
            write_output(buf, ImageRole::Data, path, options);  // display-referred already
        },
        py::arg("path"), py::arg("array"),
        "Write display-referred RGB (h, w, 3) in [0, 1] as an 8-bit picture (.png, .jpg, .tif) "
        "through the core's writer: atomic, 0666 less the umask (internal; the viewer's saves).");

    auto layer_cls = py::reinterpret_borrow<py::class_<PyLayer>>(m.attr("Layer"));
    layer_cls.def(
        "save_matte",
        [](const PyLayer& l, py::object items, py::object path_obj, const std::string& compression,
           int nthreads, bool strict) {
            ListArg arg = list_argument(items, "save_matte");
            const std::string path = path_argument(path_obj, "save_matte");
            require_exr(path);
            CheckedList checked;
            {
                py::gil_scoped_release release;
                checked = arg.check(*l.layer);
            }
            report_diagnostics(*l.layer, checked, strict);  // as matte(): before the work
            py::gil_scoped_release release;
            write_matte(idmatte::matte(*l.layer, checked.selection, nthreads), *l.layer,
                        format_list(arg.entries), path, exr_options(compression, nthreads));
        },
        py::arg("items"), py::arg("path"), py::kw_only(), py::arg("compression") = "zip",
        py::arg("nthreads") = 0, py::arg("strict") = false,
        R"doc(Write the matte of a list as an EXR, as the CLI's --matte ... -o does.

One float channel "A", the layer's data and display windows, and in the header the list it was
made from (``idmatte/matte_list``, list text), the layer (``idmatte/layer``) and the input
(``idmatte/source``), the same header the CLI writes, and no DateTime stamp, so the same input
and list always give the same bytes. Written to a temporary name in the same folder and renamed
when complete: a failure leaves nothing behind, and the input file is never overwritten.
``items`` as for matte(), and so are its warnings: a list naming what the layer lacks emits an
idmatte.UnmatchedWarning, and ``strict=True`` raises idmatte.UsageError (nothing written).
``compression`` is lossless (zip, zip:1 to zip:9, zips, piz, rle,
none): a lossy one is an Error, as for the CLI. GIL released.
)doc");
}
