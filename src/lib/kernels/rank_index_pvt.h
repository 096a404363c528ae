// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The matte kernel's index of a RankImage. Most pixels hold coverage in rank 0 only (an
// object's interior), yet a pixel's ids are `depth` adjacent values, so a kernel comparing ids
// streams them all: 24 bytes a pixel at depth 6, and a matte is bound by memory bandwidth.
// The index keeps the rank-0 ids as a plane of their own and, per tile of kTile pixels of a
// row, whether any pixel has coverage past rank 0: tiles that do not are matched on the
// rank-0 plane (4 bytes a pixel), the others on every rank. The result is bit for bit the
// full scan's (a rank without coverage adds nothing; 0 + c keeps the full scan's rounding).

#include <idmatte/rank_image.h>

#include <cstdint>
#include <vector>

namespace idmatte::pvt {

struct RankIndex {
    static constexpr int kTile = 8;
    enum Depth : uint8_t { Empty = 0, FirstOnly = 1, Deeper = 2 };
    int tiles_per_row = 0;
    Plane<uint32_t> first_ids;  ///< rank 0's id of every pixel, rows top to bottom
    std::vector<uint8_t> tiles;  ///< per row, per tile: the Depth of its pixels' coverage
};

struct RankIndexer {
    /// The index of `ranks`, made on the first call (threads racing keep one of theirs); null for
    /// a band of a stream (read once: indexing would cost more than it saves) and for depth 1
    /// (nothing to skip).
    static const RankIndex* of(const RankImage& ranks, int nthreads);
};

}  // namespace idmatte::pvt
