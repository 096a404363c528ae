// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file decrypt.h
/// Every manifest name's matte at once, in one pass over the pixels. Most objects cover a small
/// part of the frame, so each matte is kept cropped to the bounding box of the pixels where its
/// id has non-zero coverage: a 1,500-name UHD layer then costs megabytes, not tens of gigabytes.
/// Shared rules as in matte.h (ROI, nthreads, float32, exact id comparison).

#include <idmatte/layer.h>
#include <idmatte/manifest.h>
#include <idmatte/rank_image.h>

#include <OpenImageIO/imagebuf.h>

#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

/// One name's matte, cropped: `pixels` holds bbox.width() * bbox.height() floats, rows top to
/// bottom; outside bbox (and within the decrypted region) the matte is 0. An id found in no
/// pixel has an empty bbox and no pixels.
struct SparseMatte {
    std::string name;
    uint32_t id = 0;
    OIIO::ROI bbox;             ///< in image coordinates; empty (undefined) when no coverage
    std::vector<float> pixels;  ///< cropped to bbox
    /// The matte at (x, y), 0 outside bbox.
    float at(int x, int y) const;
};

/// The mattes of every manifest name (names sharing an id each get the same matte), in manifest
/// name order, over `roi` (default: everything the ranks hold).
std::vector<SparseMatte> decrypt(const RankImage& ranks, const Manifest& manifest,
                                 OIIO::ROI roi = {}, int nthreads = 0);

/// decrypt() of every name of `layer`'s manifest over its data window. From the cached ranks
/// when Cache::shared() holds them (or the layer is from memory); else streamed from the file
/// band by band (Layer::stream_ranks), nothing kept, so the memory is the crops' and a band's,
/// not the layer's; a layer decrypted again is cached first, as mattes() does (matte.h).
/// Throws Error (naming the layer) as Layer::ranks() does.
std::vector<SparseMatte> decrypt(const Layer& layer, int nthreads = 0);

/// A sparse matte expanded to a full one-channel "A" image over `region` with display window
/// `display` (the same layout matte() produces).
OIIO::ImageBuf expand(const SparseMatte& matte, OIIO::ROI region, OIIO::ROI display);

/// Every matte of `mattes` as one float channel of one image over `region` (display window
/// `display`), in order: channels named channel_names() of the names (file_names.h: ASCII, as
/// Nuke needs), the real names in the spec attribute `idmatte/channel_names` (JSON object
/// channel -> name). Throws Error of kind Resource naming `context` when the image would pass
/// 8 GiB (a split decrypt, one file per name, is the way out).
OIIO::ImageBuf decrypt_image(const std::vector<SparseMatte>& mattes, OIIO::ROI region,
                             OIIO::ROI display, std::string_view context);

}  // namespace idmatte
