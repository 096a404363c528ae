// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file beauty.h
/// The colour image that travels with the ranks (the beauty R, G, B, A), read through the same
/// checked path as the rank channels (the OpenEXR reader only, after File::open's header
/// checks), and a matte applied to it.

#include <idmatte/file.h>

#include <OpenImageIO/imagebuf.h>

namespace idmatte {

/// The beauty of `file` over `roi` (default: its part's data window; clipped to it): four
/// float channels R, G, B, A (alpha_channel 3; A is 1 when the part has none), the part's
/// display window. From the first part that has channels R, G and B.
/// Throws Error naming the file when no part has them or the pixels cannot be read.
OIIO::ImageBuf read_beauty(const File& file, OIIO::ROI roi = {}, int nthreads = 0);

/// As above, but from the part that holds `layer` when that part has R, G and B (a
/// multi-part file with a beauty per view keeps each layer with its own), else the first part
/// that does.
OIIO::ImageBuf read_beauty(const File& file, const Layer& layer, OIIO::ROI roi = {},
                           int nthreads = 0);

/// The part read_beauty(file, layer) reads from (read_beauty(file) when `layer` is null), or
/// -1 when no part has R, G and B: for callers that go on without a beauty (a matte alone).
int beauty_subimage(const File& file, const Layer* layer = nullptr);

/// The beauty `rgba` (four channels, as read_beauty gives) multiplied by a one-channel `matte`,
/// over `roi` (default: the region either covers, 0 where one is missing): what a compositor's
/// "premultiply by the matte" gives. The result keeps alpha_channel 3 (it is premultiplied
/// colour) and the beauty's display window. Throws Error on mismatched channel counts.
OIIO::ImageBuf premultiply(const OIIO::ImageBuf& rgba, const OIIO::ImageBuf& matte,
                           OIIO::ROI roi = {}, int nthreads = 0);

}  // namespace idmatte
