// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Pictures for people (picture.h): the display window, the display transform, the file's type.
#include <idmatte/color.h>
#include <idmatte/error.h>
#include <idmatte/picture.h>

#include <OpenImageIO/imagebufalgo.h>

namespace idmatte {

OIIO::ImageBuf display_picture(const OIIO::ImageBuf& image, ImageRole role, OIIO::TypeDesc type,
                               std::string_view colorspace, int nthreads)
{
    // No data window in a picture: show the display window, black outside the data.
    OIIO::ImageBuf shown = OIIO::ImageBufAlgo::crop(image, image.roi_full(), nthreads);
    if (shown.has_error())
        throw Error(ErrorKind::Output, "picture", shown.geterror());
    const bool display_referred = type != OIIO::TypeDesc::FLOAT && type != OIIO::TypeDesc::HALF;
    if (role != ImageRole::Data && display_referred && colorspace != "none") {
        const bool premultiplied = role == ImageRole::PremultipliedColour;
        try {
            shown = colorspace.empty()
                        ? to_display(shown, {}, {}, premultiplied, {}, nthreads)
                        : to_colorspace(shown, colorspace, premultiplied, {}, nthreads);
        } catch (const Error& e) {
            throw Error(ErrorKind::Output, {}, std::string("colour transform: ") + e.what());
        }
    }
    if (!display_referred || shown.spec().format == type)
        return shown;
    OIIO::ImageBuf out = OIIO::ImageBufAlgo::copy(shown, type, {}, nthreads);
    if (out.has_error())
        throw Error(ErrorKind::Output, "picture", out.geterror());
    return out;
}

}  // namespace idmatte
