// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The matte kernel's index of a RankImage. Most pixels hold coverage in rank 0 only (an
// object's interior), yet a pixel's ids are `depth` adjacent values, so a kernel comparing ids
// streams them all: 24 bytes a pixel at depth 6, and a matte is bound by memory bandwidth.
// The index keeps the rank-0 and rank-1 ids as planes of their own and, per tile of kTile
// pixels of a row, how deep its coverage goes: a tile with coverage in rank 0 only (an object's
// interior) is matched on the rank-0 plane (4 bytes a pixel), one with coverage in ranks 0 and
// 1 only (an edge between two objects, the most of the rest) on both planes (8 bytes), the
// others on every rank. Coverage is read only where an id matches. The result is bit for bit
// the full scan's (a rank without coverage adds nothing; 0 + c keeps the full scan's rounding).

#include <idmatte/rank_image.h>

#include <cstdint>
#include <vector>

namespace idmatte::pvt {

struct RankIndex {
    static constexpr int kTile = 8;
    enum Depth : uint8_t { Empty = 0, FirstOnly = 1, FirstTwo = 2, Deeper = 3 };
    int tiles_per_row = 0;
    Plane<uint32_t> first_ids;   ///< rank 0's id of every pixel, rows top to bottom
    Plane<uint32_t> second_ids;  ///< rank 1's id of every pixel, rows top to bottom
    std::vector<uint8_t> tiles;  ///< per row, per tile: the Depth of its pixels' coverage
};

struct RankIndexer {
    /// The index of `ranks`, made on the first call (threads racing keep one of theirs); null for
    /// a band of a stream (read once: indexing would cost more than it saves) and for depth 1
    /// (nothing to skip).
    static const RankIndex* of(const RankImage& ranks, int nthreads);
};

}  // namespace idmatte::pvt
