// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The kernels' index (rank_index_pvt.h): one pass over the planes, by rows.
#include "rank_index_pvt.h"

#include <OpenImageIO/parallel.h>

#include <algorithm>
#include <atomic>

namespace idmatte::pvt {

RankIndex::RankIndex(int w, int h)
    : width(w), tiles_per_row((w + kTile - 1) / kTile), first_ids(size_t(w) * size_t(h)),
      first_coverage(first_ids.size()), tiles(size_t(tiles_per_row) * size_t(h))
{
}

size_t RankIndex::bytes() const
{
    return first_ids.size() * sizeof(uint32_t) + first_coverage.size() * sizeof(float) + tiles.size();
}

void RankIndex::index_rows(const uint32_t* ids, const float* coverage, int depth, int y0, int y1)
{
    for (int y = y0; y < y1; ++y) {
        const size_t p0 = size_t(y) * size_t(width);
        const uint32_t* pi = ids + p0 * size_t(depth);
        const float* pc = coverage + p0 * size_t(depth);
        uint32_t* fi = first_ids.data() + p0;
        float* fc = first_coverage.data() + p0;
        uint8_t* row_tiles = tiles.data() + size_t(y) * size_t(tiles_per_row);
        for (int t = 0; t < tiles_per_row; ++t) {
            const int x0 = t * kTile, x1 = std::min(width, x0 + kTile);
            bool any = false, deeper = false;
            for (int x = x0; x < x1; ++x) {
                const uint32_t* i = pi + size_t(x) * size_t(depth);
                const float* c = pc + size_t(x) * size_t(depth);
                fi[x] = i[0];
                fc[x] = c[0];
                any |= c[0] != 0.f;
                for (int k = 1; k < depth; ++k)
                    deeper |= c[k] != 0.f;
            }
            row_tiles[t] = deeper ? Deeper : any ? FirstOnly : Empty;
        }
    }
}

bool RankIndexer::worth_indexing(const RankImage& ranks)
{
    return !ranks.m_transient && ranks.depth() >= 2 && ranks.roi().npixels() > 0;
}

const RankIndex* RankIndexer::of(const RankImage& ranks, int nthreads)
{
    if (!worth_indexing(ranks))
        return nullptr;
    if (auto made = std::atomic_load(&ranks.m_index))
        return made.get();
    const int h = ranks.roi().height();
    auto index = std::make_shared<RankIndex>(ranks.roi().width(), h);
    OIIO::parallel_for(
        0, h,
        [&](int y) { index->index_rows(ranks.m_ids.data(), ranks.m_coverage.data(), ranks.depth(), y, y + 1); },
        OIIO::paropt(nthreads));
    std::shared_ptr<const RankIndex> expected;
    std::shared_ptr<const RankIndex> built = std::move(index);
    if (!std::atomic_compare_exchange_strong(&ranks.m_index, &expected, built))
        return expected.get();  // another thread's, made meanwhile
    return built.get();
}

void RankIndexer::attach(const RankImage& ranks, std::shared_ptr<const RankIndex> index)
{
    std::atomic_store(&ranks.m_index, std::move(index));
}

}  // namespace idmatte::pvt
