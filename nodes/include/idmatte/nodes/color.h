// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file color.h
/// Colour through OpenColorIO: a transform applied only through a matte (MatteGrade) and
/// colour-space / display conversion (ColorConvert), plus the free function both run.
/// (Merge, which is no colour node, is in merge.h.)
///
/// Transforms are JSON objects:
///   {"type": "cdl", "slope": [r,g,b], "offset": [r,g,b], "power": [r,g,b], "sat": s}
///   {"type": "exposure_contrast", "exposure": e, "contrast": c, "pivot": p}
///   {"type": "colorspace", "src": name, "dst": name}
///   {"type": "look", "name": look, "src": name, "dst": name}   (src/dst default scene_linear)
/// Missing numbers take the identity (slope 1, offset 0, power 1, sat 1, exposure 0, contrast 1,
/// pivot 0.18); unknown keys and wrong types are errors. Colour space and look names come from
/// the config: `config` names an .ocio file; empty uses $OCIO, else the config idmatte ships
/// (scene-linear, an sRGB display, CDL looks). A processor is built once per (transform,
/// config) and shared; it is applied with OCIO's CPU processor on packed rows, in parallel.

#include <idmatte/nodes/node.h>

#include <string>

namespace idmatte::nodes {

/// Check a transform object (type, keys, value types); throws Error(context: ...) when bad.
void check_transform(const Value& transform, std::string_view context);

/// out = in + matte * (ocio(in) - in) on R, G, B over `roi`; alpha and other channels copied.
/// `matte` is the matte node's image: its channel "A" (else its first channel) is used, 0
/// outside its data window; null means a matte of 1 everywhere. With `premultiplied`, colour
/// is divided by alpha before the transform and multiplied back after (pixels of alpha 0 are
/// transformed as they are). Where the matte is 0 the output is the input bit for bit; where
/// it is 1 it is exactly the transform's result. Throws Error on a bad transform or config.
OIIO::ImageBuf apply_color(const OIIO::ImageBuf& image, const OIIO::ImageBuf* matte,
                           const Value& transform, bool premultiplied,
                           const std::string& config = {}, OIIO::ROI roi = {}, int nthreads = 0);

/// What apply_color gives of an image of layout `image` over `roi`: the same channels and
/// display window, float, over `roi` clipped to the data window.
Layout colour_layout(Layout image, const OIIO::ROI& roi);

/// A transform only through a matte. Inputs `image` and `matte` (any node; its A channel).
/// Parameters: `transform` (above), `premultiplied` (the image has associated alpha; default
/// true, as renders and CryptoSource have), `config` (an .ocio path; empty: the default),
/// `whole_image` (grade everywhere: the only way to leave `matte` unconnected, which is
/// otherwise refused, so a forgotten connection never grades the whole image unnoticed).
class MatteGrade : public Node {
public:
    explicit MatteGrade(std::string name = {});
    const char* type() const override { return "MatteGrade"; }
    bool input_required(const InputSpec& input) const override;

protected:
    OIIO::ImageBuf compute(const Context& ctx) override;
    Layout compute_layout(const Context& ctx) const override;
    void check_param(const std::string& name, const Value& value) const override;
};

/// Colour conversion for output. Input `image`. Parameters: `src` (default "scene_linear"),
/// and either `dst` (a colour space) or `display` (with `view`, default the display's default
/// view); `premultiplied` (default true), `config` as MatteGrade.
class ColorConvert : public Node {
public:
    explicit ColorConvert(std::string name = {});
    const char* type() const override { return "ColorConvert"; }
    /// The transform the parameters make (colorspace or display). Throws Error (Usage) when
    /// neither `dst` nor `display` is set.
    Value transform() const;

protected:
    OIIO::ImageBuf compute(const Context& ctx) override;
    Layout compute_layout(const Context& ctx) const override;
    void check_param(const std::string& name, const Value& value) const override;
};

}  // namespace idmatte::nodes
