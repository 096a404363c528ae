// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The kernels' index of a RankImage. Most pixels hold coverage in rank 0 only (an object's
// interior), yet a pixel's ranks are `depth` adjacent values, so a kernel streams them all:
// 48 bytes a pixel at depth 6 (ids and coverage), and the kernels are bound by memory
// bandwidth. The index keeps rank 0's id and coverage as planes of their own and, per tile of
// kTile pixels of a row, whether any pixel has coverage past rank 0: a tile that does not is
// read from the rank-0 planes (8 bytes a pixel), the others from every rank. Results are bit
// for bit those of the full scan (a rank without coverage adds nothing; 0 + c keeps the full
// scan's rounding).

#include <idmatte/rank_image.h>

#include <cstdint>
#include <memory>
#include <vector>

namespace idmatte::pvt {

struct RankIndex {
    static constexpr int kTile = 8;
    enum Depth : uint8_t { Empty = 0, FirstOnly = 1, Deeper = 2 };
    int width = 0, tiles_per_row = 0;
    Plane<uint32_t> first_ids;   ///< rank 0's id of every pixel, rows top to bottom
    Plane<float> first_coverage;  ///< rank 0's coverage of every pixel
    std::vector<uint8_t> tiles;   ///< per row, per tile: the Depth of its pixels' coverage

    /// Sized for `width` x `height` pixels, nothing indexed yet.
    RankIndex(int width, int height);
    size_t bytes() const;
    /// Index rows [y0, y1) (counted from the top of the planes) of planes `ids` and `coverage`
    /// (pixel-major, `depth` ranks a pixel, rows of `width` pixels).
    void index_rows(const uint32_t* ids, const float* coverage, int depth, int y0, int y1);
};

struct RankIndexer {
    /// Whether `ranks` should be read through an index: not a band of a stream (read once) nor
    /// depth 1 (nothing to skip).
    static bool worth_indexing(const RankImage& ranks);
    /// The index of `ranks`: the one attached, else made now (threads racing keep one of theirs);
    /// null when not worth_indexing().
    static const RankIndex* of(const RankImage& ranks, int nthreads);
    /// Attach an index made alongside the planes (Layer::decode indexes each band as it lands).
    static void attach(const RankImage& ranks, std::shared_ptr<const RankIndex> index);
};

}  // namespace idmatte::pvt
