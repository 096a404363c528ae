// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Pictures for people (picture.h) from arrays: what the viewer shows is what the CLI writes.
#include "py_common.h"

#include <idmatte/picture.h>

using namespace idmatte;
using namespace idmatte::python;

namespace {

ImageRole parse_role(const std::string& text)
{
    if (text == "data")
        return ImageRole::Data;
    if (text == "colour")
        return ImageRole::Colour;
    if (text == "premultiplied")
        return ImageRole::PremultipliedColour;
    throw Error(ErrorKind::Usage, "role",
                "unknown role '" + text + "' (expected data, colour or premultiplied)");
}

py::dtype numpy_type(OIIO::TypeDesc type)
{
    if (type == OIIO::TypeDesc::UINT8)
        return py::dtype::of<uint8_t>();
    if (type == OIIO::TypeDesc::UINT16)
        return py::dtype::of<uint16_t>();
    if (type == OIIO::TypeDesc::FLOAT)
        return py::dtype::of<float>();
    throw Error(ErrorKind::Usage, "type",
                std::string("unknown picture type '") + type.c_str()
                    + "' (expected uint8, uint16 or float)");
}

}  // namespace

void declare_picture(py::module_& m)
{
    m.def(
        "_display_picture",
        [](py::array_t<float, py::array::c_style | py::array::forcecast> array,
           std::pair<int, int> origin, std::tuple<int, int, int, int> display,
           const std::string& role_text, const std::string& type_text,
           const std::string& colorspace, int nthreads) {
            const ImageRole role = parse_role(role_text);
            const OIIO::TypeDesc type(type_text);
            const py::dtype dtype = numpy_type(type);
            if (array.ndim() != 2 && array.ndim() != 3)
                throw py::type_error("picture: expected an array of shape (h, w) or (h, w, c)");
            const int c = array.ndim() == 3 ? int(array.shape(2)) : 1;
            OIIO::ImageSpec spec(int(array.shape(1)), int(array.shape(0)), c, OIIO::TypeDesc::FLOAT);
            spec.x = origin.first, spec.y = origin.second;
            const auto [fx0, fy0, fx1, fy1] = display;
            spec.full_x = fx0, spec.full_y = fy0, spec.full_width = fx1 - fx0;
            spec.full_height = fy1 - fy0;
            spec.alpha_channel = role == ImageRole::PremultipliedColour && c == 4 ? 3 : -1;
            // Read only: display_picture makes its own images.
            const OIIO::ImageBuf src(spec, const_cast<float*>(array.data()));
            OIIO::ImageBuf picture;
            {
                py::gil_scoped_release release;
                picture = display_picture(src, role, type, colorspace, nthreads);
            }
            const OIIO::ImageSpec& out = picture.spec();
            std::vector<py::ssize_t> shape { out.height, out.width };
            if (array.ndim() == 3)
                shape.push_back(out.nchannels);
            py::array result(dtype, shape);
            if (!picture.get_pixels(picture.roi(), type, result.mutable_data()))
                throw Error(ErrorKind::Output, "picture", picture.geterror());
            return result;
        },
        py::arg("array"), py::arg("origin"), py::arg("display_window"), py::arg("role"),
        py::arg("type") = "uint8", py::arg("colorspace") = "", py::arg("nthreads") = 0,
        "The picture of an array as a PNG of it holds (internal; picture.h's display_picture).");
}
