// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file rank_image.h
/// The decoded pixels of one layer: for every pixel of a region, `depth` (id, coverage) pairs in
/// rank order, interleaved so that a pixel's ranks share a cache line. Ids are uint32 bits.
/// Immutable after construction; share it between threads and kernels.

#include <OpenImageIO/imageio.h>

#include <cstdint>
#include <string>
#include <vector>

namespace idmatte {

struct RankSample {
    uint32_t id = 0;       ///< id bits (0 is the null id)
    float coverage = 0.f;  ///< may be negative (negative filter lobes)
};

class RankImage {
public:
    /// `samples` holds roi.npixels() * depth entries, pixel-major, rows top to bottom.
    /// `display` is the display (full) window of the image the pixels come from. `context`
    /// names where they come from ("file: layer 'name'"), the prefix of the kernels' errors.
    RankImage(OIIO::ROI roi, OIIO::ROI display, int depth, std::vector<RankSample> samples,
              std::string context = {});

    /// The region held (a data window, z and channels unused).
    const OIIO::ROI& roi() const { return m_roi; }
    const OIIO::ROI& display_window() const { return m_display; }
    int depth() const { return m_depth; }
    /// Where the ranks come from, for messages ("ranks" when the maker named nothing).
    const std::string& context() const { return m_context; }
    /// Bytes held by the samples.
    size_t bytes() const { return m_samples.size() * sizeof(RankSample); }

    /// The `depth` ranks of pixel (x, y), or null outside roi().
    const RankSample* pixel(int x, int y) const
    {
        if (x < m_roi.xbegin || x >= m_roi.xend || y < m_roi.ybegin || y >= m_roi.yend)
            return nullptr;
        return m_samples.data()
               + (size_t(y - m_roi.ybegin) * size_t(m_roi.width()) + size_t(x - m_roi.xbegin))
                     * size_t(m_depth);
    }
    const std::vector<RankSample>& samples() const { return m_samples; }

private:
    OIIO::ROI m_roi;
    OIIO::ROI m_display;
    int m_depth;
    std::vector<RankSample> m_samples;
    std::string m_context;
};

}  // namespace idmatte
