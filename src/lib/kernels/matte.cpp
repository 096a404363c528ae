// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The matte: per pixel, the summed coverage of the selected ids (integer compares only).
#include <idmatte/matte.h>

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
        // Per rank an integer compare and a select instead of a branch on the data: coverage
        // is added as is or as 0 (adding +0 to a sum that starts at +0 changes no bit), so the
        // loop streams the ranks at memory speed whatever the ids look like.
        if (ids.size() == 1) {
            const uint32_t id = ids.front();
            pvt::for_each_pixel(ranks, dst, roi, nthreads, [=](const RankSample* px, float* out) {
                float sum = 0.f;
                for (int k = 0; k < depth; ++k)
                    sum += px[k].id == id ? px[k].coverage : 0.f;
                out[0] = sum;
            });
        } else {
            const pvt::IdSet set(ids);
            pvt::for_each_pixel(ranks, dst, roi, nthreads,
                                [&set, depth](const RankSample* px, float* out) {
                                    float sum = 0.f;
                                    for (int k = 0; k < depth; ++k)
                                        sum += set.contains(px[k].id) ? px[k].coverage : 0.f;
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

}  // namespace idmatte
