// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file rank_image.h
/// The decoded pixels of one layer: for every pixel of a region, `depth` ranks of (id,
/// coverage) in rank order. Ids and coverage are held in two planes (each pixel-major, a
/// pixel's ranks adjacent): a kernel that compares ids streams only the ids and reads coverage
/// only where an id matches, half the memory traffic of interleaved pairs, and a matte is
/// bound by memory bandwidth. Ids are uint32 bits. Immutable after construction; share it
/// between threads and kernels.

#include <OpenImageIO/imageio.h>

#include <cstdint>
#include <string>
#include <vector>

namespace idmatte {

class RankImage {
public:
    /// `ids` and `coverage` each hold roi.npixels() * depth values, pixel-major (pixel (x, y)'s
    /// ranks at ((y - ybegin) * width + x - xbegin) * depth), rows top to bottom. `display` is
    /// the display (full) window of the image the pixels come from. `context` names where they
    /// come from ("file: layer 'name'"), the prefix of the kernels' errors. Throws Error
    /// (usage) when the sizes do not match.
    RankImage(OIIO::ROI roi, OIIO::ROI display, int depth, std::vector<uint32_t> ids,
              std::vector<float> coverage, std::string context = {});

    /// The region held (a data window, z and channels unused).
    const OIIO::ROI& roi() const { return m_roi; }
    const OIIO::ROI& display_window() const { return m_display; }
    int depth() const { return m_depth; }
    /// Where the ranks come from, for messages ("ranks" when the maker named nothing).
    const std::string& context() const { return m_context; }
    /// Bytes held by the two planes.
    size_t bytes() const { return m_ids.size() * sizeof(uint32_t) + m_coverage.size() * sizeof(float); }

    /// The `depth` ids of pixel (x, y), or null outside roi().
    const uint32_t* ids(int x, int y) const
    {
        const size_t i = index(x, y);
        return i == npos ? nullptr : m_ids.data() + i;
    }
    /// The `depth` coverages of pixel (x, y), or null outside roi().
    const float* coverage(int x, int y) const
    {
        const size_t i = index(x, y);
        return i == npos ? nullptr : m_coverage.data() + i;
    }
    /// The planes: roi().npixels() * depth() values each.
    const std::vector<uint32_t>& id_plane() const { return m_ids; }
    const std::vector<float>& coverage_plane() const { return m_coverage; }

private:
    static constexpr size_t npos = ~size_t(0);
    size_t index(int x, int y) const
    {
        if (x < m_roi.xbegin || x >= m_roi.xend || y < m_roi.ybegin || y >= m_roi.yend)
            return npos;
        return (size_t(y - m_roi.ybegin) * size_t(m_roi.width()) + size_t(x - m_roi.xbegin))
               * size_t(m_depth);
    }

    OIIO::ROI m_roi;
    OIIO::ROI m_display;
    int m_depth;
    std::vector<uint32_t> m_ids;
    std::vector<float> m_coverage;
    std::string m_context;
};

}  // namespace idmatte
