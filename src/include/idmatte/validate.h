// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file validate.h
/// Checking a layer against FORMAT.md: what a compositor would silently get wrong or choke on.
/// Each problem is one message that starts with the layer's context ("file: layer 'name'"). A
/// kind of pixel problem is reported once, with how often it occurs and its first example in
/// scanline order, so a broken frame gives a few lines, not millions. Nothing here throws for
/// a broken file: what is wrong is the result. Shared rules as in matte.h (ROI, nthreads).

#include <idmatte/manifest.h>
#include <idmatte/rank_image.h>

#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

class Layer;

/// Every problem of `layer`, in this order: its header and manifest warnings
/// (Layer::warnings()); no conversion metadata; no manifest; both an inline and a sidecar
/// manifest; manifest ids that are not the hash of their name; pixels that cannot be read;
/// then validate_pixels(). Reads the pixels (kept by the layer, as Layer::ranks() does).
/// Empty when the layer is sound.
std::vector<std::string> validate(const Layer& layer, int nthreads = 0);

/// The pixel rules: id samples that are not valid ids (float exponent 0 or 255, id 0 excepted),
/// pixels holding one id in two ranks, NaN or infinite coverage, and ids with coverage that
/// `manifest` does not name (not checked when the manifest is empty). Messages start with
/// `context`.
std::vector<std::string> validate_pixels(const RankImage& ranks, const Manifest& manifest,
                                         std::string_view context, OIIO::ROI roi = {},
                                         int nthreads = 0);

}  // namespace idmatte
