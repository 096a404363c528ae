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

}  // namespace idmatte
