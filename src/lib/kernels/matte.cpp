// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The matte: per pixel, the summed coverage of the selected ids (integer compares only).
#include <idmatte/matte.h>

#include "../memory_pvt.h"
#include "id_set_pvt.h"
#include "kernel_pvt.h"
#include "rank_index_pvt.h"

#include <algorithm>

namespace idmatte {

namespace {

// A pixel's matte: the coverage of its ranks whose id matches, added in rank order.
template<class Match> inline float covered_sum(const uint32_t* ids, const float* cov, size_t depth, Match match)
{
    float sum = 0.f;
    for (size_t k = 0; k < depth; ++k)
        if (match(ids[k]))
            sum += cov[k];
    return sum;
}

// The matte over `roi` (inside the ranks' region, of a local float dst) through the index:
// a tile without coverage past rank 0 is matched on the rank-0 plane alone, one without
// coverage past rank 1 on the rank-0 and rank-1 planes.
template<class Match>
void indexed_matte(OIIO::ImageBuf& dst, const RankImage& ranks, const pvt::RankIndex& index,
                   OIIO::ROI roi, int nthreads, Match match)
{
    constexpr int tile = pvt::RankIndex::kTile;
    const size_t depth = size_t(ranks.depth());
    const OIIO::ROI& held = ranks.roi();
    const size_t width = size_t(held.width());
    const size_t step = size_t(dst.pixel_stride()) / sizeof(float);
    OIIO::ImageBufAlgo::parallel_image(roi, OIIO::paropt(nthreads), [&](OIIO::ROI r) {
        for (int y = r.ybegin; y < r.yend; ++y) {
            float* out = static_cast<float*>(dst.pixeladdr(r.xbegin, y, roi.zbegin)) + roi.chbegin;
            const size_t row = size_t(y - held.ybegin);
            const uint32_t* first = index.first_ids.data() + row * width;
            const uint32_t* second = index.second_ids.data() + row * width;
            const uint8_t* tiles = index.tiles.data() + row * size_t(index.tiles_per_row);
            const uint32_t* ids = ranks.ids(held.xbegin, y);
            const float* cov = ranks.coverage(held.xbegin, y);
            for (int x = r.xbegin; x < r.xend;) {
                const int t = (x - held.xbegin) / tile;
                const int end = std::min(r.xend, held.xbegin + (t + 1) * tile);
                switch (tiles[t]) {
                case pvt::RankIndex::Empty:
                    for (; x < end; ++x, out += step)
                        *out = 0.f;
                    break;
                case pvt::RankIndex::FirstOnly:
                    for (; x < end; ++x, out += step) {
                        const size_t i = size_t(x - held.xbegin);
                        *out = match(first[i]) ? 0.f + cov[i * depth] : 0.f;  // the full sum's 0 + c
                    }
                    break;
                case pvt::RankIndex::FirstTwo:
                    for (; x < end; ++x, out += step) {
                        const size_t i = size_t(x - held.xbegin);
                        float sum = 0.f;  // ranks 0 then 1, as the full sum adds them
                        if (match(first[i]))
                            sum += cov[i * depth];
                        if (match(second[i]))
                            sum += cov[i * depth + 1];
                        *out = sum;
                    }
                    break;
                default:
                    for (; x < end; ++x, out += step) {
                        const size_t i = size_t(x - held.xbegin) * depth;
                        *out = covered_sum(ids + i, cov + i, depth, match);
                    }
                }
            }
        }
    });
}

bool inside(const OIIO::ROI& roi, const OIIO::ROI& held)
{
    return roi.xbegin >= held.xbegin && roi.xend <= held.xend && roi.ybegin >= held.ybegin
           && roi.yend <= held.yend;
}

}  // namespace

bool matte(OIIO::ImageBuf& dst, const RankImage& ranks, const Selection& selection, OIIO::ROI roi,
           int nthreads)
{
    return pvt::run_into(dst, [&] {
        roi = pvt::prepare_dst(dst, ranks, roi, { "A" });
        const int depth = ranks.depth();
        const std::vector<uint32_t>& ids = selection.ids();
        // Kept ranks (a cache's, a keyer's) are matched through their index; a band of a stream,
        // or a region the ranks do not hold all of, pixel by pixel.
        const pvt::RankIndex* index = nullptr;
        if (dst.localpixels() && dst.spec().format == OIIO::TypeDesc::FLOAT && inside(roi, ranks.roi()))
            index = pvt::RankIndexer::of(ranks, nthreads);
        // Per rank an integer compare; coverage is read only where an id matches, so the loop
        // streams the id plane alone (the coverage plane is touched inside the selected
        // objects only). Coverage is added in rank order, whatever the ids.
        const auto run = [&](auto match) {
            if (index)
                return indexed_matte(dst, ranks, *index, roi, nthreads, match);
            pvt::for_each_pixel(ranks, dst, roi, nthreads,
                                [&](const uint32_t* px, const float* cov, float* out) {
                                    out[0] = covered_sum(px, cov, size_t(depth), match);
                                });
        };
        if (ids.size() == 1) {
            const uint32_t id = ids.front();
            run([id](uint32_t v) { return v == id; });
        } else {
            const pvt::IdSet set(ids);
            run([&set](uint32_t v) { return set.contains(v); });
        }
    });
}

OIIO::ImageBuf matte(const RankImage& ranks, const Selection& selection, OIIO::ROI roi, int nthreads)
{
    return pvt::returned(ranks, roi, [&](OIIO::ImageBuf& dst, OIIO::ROI r) {
        return matte(dst, ranks, selection, r, nthreads);
    });
}

std::vector<OIIO::ImageBuf> mattes(const Layer& layer, const std::vector<Selection>& selections,
                                   int nthreads)
{
    std::vector<OIIO::ImageBuf> out(selections.size());
    if (const auto all = pvt::ranks_to_reuse(layer, nthreads)) {
        for (size_t i = 0; i < selections.size(); ++i)
            out[i] = matte(*all, selections[i], {}, nthreads);
        return out;
    }
    const OIIO::ROI dw = layer.data_window();
    const size_t bytes = selections.size() * size_t(dw.npixels()) * sizeof(float);
    if (pvt::exceeds_physical_memory(bytes))
        throw Error(ErrorKind::Resource, layer.context(), std::to_string(selections.size()) + " matte(s) of "
                              + std::to_string(dw.width()) + "x" + std::to_string(dw.height())
                              + " are too large to hold (" + std::to_string(bytes >> 20) + " MiB)");
    // Each band is matched right after its decode, while it is in cache; several selections
    // in one scan of it (a pixel's ids are read once, compared against every selection).
    std::vector<pvt::IdSet> sets;
    for (const Selection& sel : selections)
        sets.emplace_back(sel.ids());
    layer.stream_ranks(
        [&](const RankImage& band) {
            for (OIIO::ImageBuf& o : out)
                if (!o.initialized())
                    pvt::prepare_dst(o, band, dw, { "A" });  // local float over the data window
            if (selections.size() == 1) {
                if (!matte(out[0], band, selections[0], band.roi(), nthreads))
                    throw Error(ErrorKind::Usage, band.context(), out[0].geterror());
                return;
            }
            const int depth = band.depth();
            const OIIO::ROI& r = band.roi();
            OIIO::ImageBufAlgo::parallel_image(r, OIIO::paropt(nthreads), [&](OIIO::ROI part) {
                std::vector<float*> rows(out.size());
                for (int y = part.ybegin; y < part.yend; ++y) {
                    for (size_t s = 0; s < out.size(); ++s)
                        rows[s] = static_cast<float*>(out[s].pixeladdr(part.xbegin, y));
                    const uint32_t* ids = band.ids(part.xbegin, y);
                    const float* cov = band.coverage(part.xbegin, y);
                    // A rank without coverage adds nothing (+0 stays +0): skipped before the
                    // compares, which are many here (every rank against every selection).
                    for (int x = 0; x < part.width(); ++x, ids += depth, cov += depth) {
                        for (size_t s = 0; s < sets.size(); ++s)
                            rows[s][x] = 0.f;
                        for (int k = 0; k < depth; ++k)
                            if (cov[k] != 0.f)
                                for (size_t s = 0; s < sets.size(); ++s)
                                    if (sets[s].contains(ids[k]))
                                        rows[s][x] += cov[k];
                    }
                }
            });
        },
        128, nthreads);
    return out;
}

OIIO::ImageBuf matte(const Layer& layer, const Selection& selection, int nthreads)
{
    return std::move(mattes(layer, { selection }, nthreads).front());
}

}  // namespace idmatte
