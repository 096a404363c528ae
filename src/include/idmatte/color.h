// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file color.h
/// Colour for people: scene-linear colour images (previews, keyable pictures, premultiplied
/// RGBA) turned into display colour through OpenColorIO, by way of OpenImageIO's ColorConfig
/// and ImageBufAlgo::ociodisplay / colorconvert. Mattes and ids are data and never go through
/// here. Premultiplied input is unpremultiplied before the transform and premultiplied again
/// after, so a half-covered pixel shows the transformed colour at half strength instead of the
/// transform of a darkened colour.
///
/// The config is $OCIO when set, else the one shipped with idmatte (share/idmatte/ocio/
/// config.ocio: scene-linear Rec.709 to an sRGB display).

#include <OpenImageIO/color.h>
#include <OpenImageIO/imagebuf.h>

#include <string>
#include <string_view>

namespace idmatte {

/// $OCIO when it is set and not empty, else the path of the shipped config (next to the
/// running binary or Python module in ocio/config.ocio, in <prefix>/share/idmatte/ocio, or in
/// the source tree it was built from). Empty when none of them exists.
std::string default_ocio_config();

/// The ColorConfig of default_ocio_config(), loaded once per process and shared (OpenImageIO's
/// ColorConfig is safe to use from several threads). Throws Error when there is no config or
/// it cannot be loaded.
OIIO::ColorConfig& color_config();

/// `src` (scene-linear, role scene_linear) through the display/view transform of `display`
/// and `view` (empty: the config's default display, and its default view). `premultiplied`:
/// the colour channels are premultiplied by the alpha channel (spec alpha_channel), so they
/// are divided by it before the transform and multiplied after. Throws Error when the display
/// or view is unknown or the transform fails.
OIIO::ImageBuf to_display(const OIIO::ImageBuf& src, std::string_view display = {},
                          std::string_view view = {}, bool premultiplied = true,
                          OIIO::ROI roi = {}, int nthreads = 0);

/// `src` (scene-linear) converted to the colour space `colorspace` (a name or role of the
/// config); the same treatment of premultiplied colour as to_display.
OIIO::ImageBuf to_colorspace(const OIIO::ImageBuf& src, std::string_view colorspace,
                             bool premultiplied = true, OIIO::ROI roi = {}, int nthreads = 0);

/// Throws Error when the config cannot turn scene-linear colour into `colorspace` (an unknown
/// name, a config that does not load). "" (the default display view) is always accepted when
/// the config loads.
void check_colorspace(std::string_view colorspace);

}  // namespace idmatte
