// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#include <idmatte/matte.h>

#include "kernel_pvt.h"

#include <algorithm>

namespace idmatte {

OIIO::ImageBuf matte(const RankImage& ranks, const Selection& selection, OIIO::ROI roi, int nthreads)
{
    roi = pvt::resolve_roi(ranks, roi);
    OIIO::ImageBuf dst = pvt::make_result(ranks, roi, { "A" });
    const int depth = ranks.depth();
    const std::vector<uint32_t>& ids = selection.ids();
    if (ids.size() == 1) {
        // One id: at most one rank matches, so the first match is the answer.
        const uint32_t id = ids.front();
        pvt::for_each_pixel(ranks, dst, roi, nthreads, [=](const RankSample* px, float* out) {
            float sum = 0.f;
            for (int k = 0; k < depth; ++k)
                if (px[k].id == id)
                    sum += px[k].coverage;
            out[0] = sum;
        });
    } else {
        const uint32_t* begin = ids.data();
        const uint32_t* end = ids.data() + ids.size();
        pvt::for_each_pixel(ranks, dst, roi, nthreads, [=](const RankSample* px, float* out) {
            float sum = 0.f;
            for (int k = 0; k < depth; ++k)
                if (std::binary_search(begin, end, px[k].id))
                    sum += px[k].coverage;
            out[0] = sum;
        });
    }
    return dst;
}

}  // namespace idmatte
