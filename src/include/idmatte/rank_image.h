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
#include <cstdlib>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include <sys/mman.h>

namespace idmatte {

namespace pvt {
struct RankBand;
struct RankIndex;
struct RankIndexer;
}

/// The allocator of the rank planes. A large plane is aligned to 2 MiB and advised for
/// transparent huge pages before it is touched: a matte streams a whole plane, and with 4 KiB
/// pages the page-table walks cost about a third of that stream (numpy's large arrays do the
/// same). Small planes come from malloc.
template<class T> struct PlaneAllocator {
    using value_type = T;
    PlaneAllocator() = default;
    template<class U> PlaneAllocator(const PlaneAllocator<U>&) {}
    T* allocate(size_t n);
    void deallocate(T* p, size_t) { std::free(p); }
    template<class U> bool operator==(const PlaneAllocator<U>&) const { return true; }
    template<class U> bool operator!=(const PlaneAllocator<U>&) const { return false; }
};

/// One plane of ranks (ids or coverage).
template<class T> using Plane = std::vector<T, PlaneAllocator<T>>;

template<class T> T* PlaneAllocator<T>::allocate(size_t n)
{
    constexpr size_t huge = size_t(2) << 20;
    const size_t bytes = n * sizeof(T);
    void* p = nullptr;
    if (bytes >= 2 * huge) {
        p = std::aligned_alloc(huge, (bytes + huge - 1) / huge * huge);
        if (p)
            ::madvise(p, (bytes + huge - 1) / huge * huge, MADV_HUGEPAGE);
    } else {
        p = std::malloc(bytes ? bytes : 1);
    }
    if (!p)
        throw std::bad_alloc();
    return static_cast<T*>(p);
}

class RankImage {
public:
    /// `ids` and `coverage` each hold roi.npixels() * depth values, pixel-major (pixel (x, y)'s
    /// ranks at ((y - ybegin) * width + x - xbegin) * depth), rows top to bottom. `display` is
    /// the display (full) window of the image the pixels come from. `context` names where they
    /// come from ("file: layer 'name'"), the prefix of the kernels' errors. Throws Error
    /// (usage) when the sizes do not match.
    RankImage(OIIO::ROI roi, OIIO::ROI display, int depth, Plane<uint32_t> ids,
              Plane<float> coverage, std::string context = {});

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
    const Plane<uint32_t>& id_plane() const { return m_ids; }
    const Plane<float>& coverage_plane() const { return m_coverage; }

private:
    friend struct pvt::RankBand;     // Layer::stream_ranks decodes band after band into one image
    friend struct pvt::RankIndexer;  // the matte kernel's index, made on first use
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
    Plane<uint32_t> m_ids;
    Plane<float> m_coverage;
    std::string m_context;
    // Which runs of pixels hold coverage beyond rank 0, and the rank-0 ids on their own: a
    // re-extracted matte reads a fraction of the id plane (src/lib/kernels/rank_index.cpp).
    // Made on first use, shared (atomically) by every kernel after; never for a band of a
    // stream, which is read once.
    mutable std::shared_ptr<const pvt::RankIndex> m_index;
    bool m_transient = false;
};

}  // namespace idmatte
