// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The matte kernel's index (rank_index_pvt.h): built in one parallel pass over the planes.
#include "rank_index_pvt.h"

#include <OpenImageIO/parallel.h>

#include <algorithm>
#include <atomic>

namespace idmatte::pvt {

const RankIndex* RankIndexer::of(const RankImage& ranks, int nthreads)
{
    if (ranks.m_transient || ranks.depth() < 2 || ranks.roi().npixels() == 0)
        return nullptr;
    if (auto made = std::atomic_load(&ranks.m_index))
        return made.get();
    const int w = ranks.roi().width(), h = ranks.roi().height(), depth = ranks.depth();
    auto index = std::make_shared<RankIndex>();
    index->tiles_per_row = (w + RankIndex::kTile - 1) / RankIndex::kTile;
    index->first_ids.resize(size_t(w) * size_t(h));
    index->second_ids.resize(size_t(w) * size_t(h));
    index->tiles.resize(size_t(index->tiles_per_row) * size_t(h));
    OIIO::parallel_for(
        0, h,
        [&](int row) {
            const size_t p0 = size_t(row) * size_t(w);
            const uint32_t* ids = ranks.m_ids.data() + p0 * size_t(depth);
            const float* cov = ranks.m_coverage.data() + p0 * size_t(depth);
            uint32_t* first = index->first_ids.data() + p0;
            uint32_t* second = index->second_ids.data() + p0;
            uint8_t* tiles = index->tiles.data() + size_t(row) * size_t(index->tiles_per_row);
            for (int t = 0; t < index->tiles_per_row; ++t) {
                const int x0 = t * RankIndex::kTile, x1 = std::min(w, x0 + RankIndex::kTile);
                bool any = false, second_covered = false, deeper = false;
                for (int x = x0; x < x1; ++x) {
                    const uint32_t* pi = ids + size_t(x) * size_t(depth);
                    const float* pc = cov + size_t(x) * size_t(depth);
                    first[x] = pi[0];
                    second[x] = pi[1];
                    any |= pc[0] != 0.f;
                    second_covered |= pc[1] != 0.f;
                    for (int k = 2; k < depth; ++k)
                        deeper |= pc[k] != 0.f;
                }
                tiles[t] = deeper           ? RankIndex::Deeper
                           : second_covered ? RankIndex::FirstTwo
                           : any            ? RankIndex::FirstOnly
                                            : RankIndex::Empty;
            }
        },
        OIIO::paropt(nthreads));
    std::shared_ptr<const RankIndex> expected;
    std::shared_ptr<const RankIndex> built = std::move(index);
    if (!std::atomic_compare_exchange_strong(&ranks.m_index, &expected, built))
        return expected.get();  // another thread's, made meanwhile
    return built.get();
}

}  // namespace idmatte::pvt
