// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The rank decoder: one part's rank channels over a region, read with the OpenEXR C++ API
// straight into the caller's id and coverage planes. Only the scanline blocks (or tiles) the region
// touches are read; ids go into uint32 memory as a FLOAT slice, which is a bit copy, and
// coverage stored as half is converted by OpenEXR. No OpenImageIO types here: this one file
// may be compiled against another OpenEXR than the one OpenImageIO links.

#include <cstddef>
#include <string>
#include <vector>

namespace idmatte::pvt {

struct RankDecodeRequest {
    std::string name;  ///< the file's name, for OpenEXR's messages
    int part = 0;      ///< the part (OIIO subimage) index
    struct Rank {
        std::string id, coverage;  ///< channel names
    };
    std::vector<Rank> ranks;  ///< in rank order
    /// The region, ends exclusive, inside the part's data window.
    int xbegin = 0, xend = 0, ybegin = 0, yend = 0;
    /// Destination: two planes, ids (uint32) and coverage (float), of the same layout. Rank k
    /// of pixel (x, y) is at plane + (x - xbegin) * xstride + (y - ybegin) * ystride + k * 4.
    /// Pixels are contiguous: xstride = 4 * ranks.size().
    char* id_base = nullptr;
    char* coverage_base = nullptr;
    size_t xstride = 0, ystride = 0;
    /// Threads for decompression (OpenEXR's global pool grows to this); 0 decodes serially.
    int nthreads = 0;
};

/// Decode `request` from the open file `fd` (read with pread: the descriptor's offset is not
/// used). Throws std::exception with a message that does not name the file (the caller adds
/// the layer's context).
void decode_ranks(int fd, const RankDecodeRequest& request);

}  // namespace idmatte::pvt
