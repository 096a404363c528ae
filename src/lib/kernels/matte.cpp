// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The matte: per pixel, the summed coverage of the selected ids (integer compares only).
#include <idmatte/matte.h>

#include "../memory_pvt.h"
#include "id_set_pvt.h"
#include "kernel_pvt.h"

namespace idmatte {

bool matte(OIIO::ImageBuf& dst, const RankImage& ranks, const Selection& selection, OIIO::ROI roi,
           int nthreads)
{
    return pvt::run_into(dst, [&] {
        roi = pvt::prepare_dst(dst, ranks, roi, { "A" });
        const int depth = ranks.depth();
        const std::vector<uint32_t>& ids = selection.ids();
        // Per rank an integer compare; coverage is read only where an id matches, so the loop
        // streams the id plane alone (the coverage plane is touched inside the selected
        // objects only). Coverage is added in rank order, whatever the ids.
        if (ids.size() == 1) {
            const uint32_t id = ids.front();
            pvt::for_each_pixel(ranks, dst, roi, nthreads,
                                [=](const uint32_t* px, const float* cov, float* out) {
                                    float sum = 0.f;
                                    for (int k = 0; k < depth; ++k)
                                        if (px[k] == id)
                                            sum += cov[k];
                                    out[0] = sum;
                                });
        } else {
            const pvt::IdSet set(ids);
            pvt::for_each_pixel(ranks, dst, roi, nthreads,
                                [&set, depth](const uint32_t* px, const float* cov, float* out) {
                                    float sum = 0.f;
                                    for (int k = 0; k < depth; ++k)
                                        if (set.contains(px[k]))
                                            sum += cov[k];
                                    out[0] = sum;
                                });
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
    std::shared_ptr<const RankImage> all = layer.cached_ranks();
    if (!all && layer.was_streamed())
        all = layer.ranks(nthreads);  // asked again: keep them this time
    std::vector<OIIO::ImageBuf> out(selections.size());
    if (all) {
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
    // Every selection's kernel runs on each band while it is in cache, right after its decode.
    layer.stream_ranks(
        [&](const RankImage& band) {
            for (size_t i = 0; i < selections.size(); ++i) {
                if (!out[i].initialized())
                    pvt::prepare_dst(out[i], band, dw, { "A" });
                if (!matte(out[i], band, selections[i], band.roi(), nthreads))
                    throw Error(ErrorKind::Usage, band.context(), out[i].geterror());
            }
        },
        128, nthreads);
    return out;
}

OIIO::ImageBuf matte(const Layer& layer, const Selection& selection, int nthreads)
{
    return std::move(mattes(layer, { selection }, nthreads).front());
}

}  // namespace idmatte
