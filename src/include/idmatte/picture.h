// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file picture.h
/// The one way an image becomes a picture for people: what a PNG, JPEG or integer TIFF holds,
/// and what the viewer shows. write_output (write.h) writes exactly these pixels, so a picture
/// seen in the browser equals the CLI's file of the same view, pixel for pixel.

#include <idmatte/write.h>

#include <OpenImageIO/imagebuf.h>

#include <string_view>

namespace idmatte {

/// The picture of `image`: its display window (black outside the data window); colour, every
/// role but Data, through the display transform as OutputOptions::colorspace says ("" the
/// config's default display and view, "none" no transform, else an OCIO colour space); then
/// converted to `type`. UINT8 and UINT16 clamp to [0, 1] and round to nearest, as OpenImageIO
/// writes float pixels into such a file; FLOAT and HALF keep the values, and then colour is
/// left scene-linear (a float file is not display-referred). Throws Error (kind Output) when
/// the transform or the conversion fails.
OIIO::ImageBuf display_picture(const OIIO::ImageBuf& image, ImageRole role, OIIO::TypeDesc type,
                               std::string_view colorspace = {}, int nthreads = 0);

}  // namespace idmatte
