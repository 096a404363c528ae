// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The rank decoder: one part's rank channels over a region, read with the OpenEXR C++ API
// straight into the caller's id and coverage planes. Only the scanline blocks (or tiles) the region
// touches are read; ids go into uint32 memory as a FLOAT slice, which is a bit copy, and
// coverage stored as half is converted by OpenEXR. No OpenImageIO types here: this one file
// may be compiled against another OpenEXR than the one OpenImageIO links.

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace idmatte::pvt {

/// Which channels of which part to decode.
struct RankSource {
    std::string name;  ///< the file's name, for OpenEXR's messages
    int part = 0;      ///< the part (OIIO subimage) index
    struct Rank {
        std::string id, coverage;  ///< channel names
    };
    std::vector<Rank> ranks;  ///< in rank order
    /// Threads for decompression (OpenEXR's global pool grows to this); 0 decodes serially.
    int nthreads = 0;
};

/// Where to decode: a region and two planes for it.
struct RankRegion {
    /// The region, ends exclusive, inside the part's data window.
    int xbegin = 0, xend = 0, ybegin = 0, yend = 0;
    /// Destination: two planes, ids (uint32) and coverage (float), of the same layout. Rank k
    /// of pixel (x, y) is at plane + (x - xbegin) * xstride + (y - ybegin) * ystride + k * 4.
    /// Pixels are contiguous: xstride = 4 * ranks.size().
    char* id_base = nullptr;
    char* coverage_base = nullptr;
    size_t xstride = 0, ystride = 0;
};

/// One part of an open file, its headers read and its rank channels checked once, decoded by
/// region as often as asked (a streamed matte decodes a band at a time).
class RankDecoder {
public:
    /// Reads from `fd` with pread (the descriptor's offset is not used; it must stay open while
    /// the decoder lives). Throws std::exception with a message that does not name the file
    /// (the caller adds the layer's context).
    RankDecoder(int fd, const RankSource& source);
    ~RankDecoder();
    RankDecoder(const RankDecoder&) = delete;
    RankDecoder& operator=(const RankDecoder&) = delete;

    /// The part's data window, ends exclusive.
    int xbegin() const, xend() const, ybegin() const, yend() const;
    /// Rows of one compressed block (scanlines per chunk, or the tile height): regions that
    /// start and end on these rows (from ybegin()) decode every block once.
    int block_rows() const;
    /// Decode `region` (inside the data window). Throws std::exception as the constructor does.
    void decode(const RankRegion& region);

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

}  // namespace idmatte::pvt
