// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Shared plumbing of the pixel kernels: ROI resolution, result allocation, the parallel row and
// band loops.

#include <idmatte/error.h>
#include <idmatte/rank_image.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo_util.h>
#include <OpenImageIO/parallel.h>

#include <initializer_list>
#include <string>

namespace idmatte::pvt {

// A default ROI means everything the ranks hold; any other is clipped to it.
inline OIIO::ROI resolve_roi(const RankImage& ranks, OIIO::ROI roi)
{
    OIIO::ROI r = roi.defined() ? OIIO::roi_intersection(roi, ranks.roi()) : ranks.roi();
    r.zbegin = 0, r.zend = 1, r.chbegin = 0, r.chend = 1;
    if (r.width() <= 0 || r.height() <= 0)
        throw Error("roi", "the region does not overlap the layer's data window");
    return r;
}

// A float image over `roi` with the source's display window and the given channel names.
inline OIIO::ImageBuf make_result(const RankImage& ranks, OIIO::ROI roi,
                                  std::initializer_list<const char*> channels)
{
    OIIO::ImageSpec spec(roi.width(), roi.height(), int(channels.size()), OIIO::TypeDesc::FLOAT);
    spec.x = roi.xbegin;
    spec.y = roi.ybegin;
    const OIIO::ROI& d = ranks.display_window();
    spec.full_x = d.xbegin;
    spec.full_y = d.ybegin;
    spec.full_width = d.width();
    spec.full_height = d.height();
    spec.channelnames.assign(channels.begin(), channels.end());
    spec.alpha_channel = -1;
    return OIIO::ImageBuf(spec, OIIO::InitializePixels::No);
}

// Run `f(x, y, ranks_of_pixel, out_pixel)` for every pixel of roi on OIIO's pool.
template<class F>
void for_each_pixel(const RankImage& ranks, OIIO::ImageBuf& dst, OIIO::ROI roi, int nthreads, F f)
{
    float* base = static_cast<float*>(dst.localpixels());
    const int nch = dst.nchannels();
    const int width = dst.spec().width;
    OIIO::ImageBufAlgo::parallel_image(roi, OIIO::paropt(nthreads), [&](OIIO::ROI r) {
        for (int y = r.ybegin; y < r.yend; ++y) {
            float* out = base + (size_t(y - roi.ybegin) * size_t(width) + size_t(r.xbegin - roi.xbegin))
                                    * size_t(nch);
            const RankSample* px = ranks.pixel(r.xbegin, y);
            for (int x = r.xbegin; x < r.xend; ++x, out += nch, px += ranks.depth())
                f(px, out);
        }
    });
}

// Run `f(band, ybegin, yend)` for `bands` contiguous, near-equal bands of roi's rows on OIIO's
// pool. For kernels that keep state per band and merge it afterwards in band order: no locks
// per pixel, and the merged result is that of a serial scan whatever the thread count.
template<class F> void for_each_band(OIIO::ROI roi, int bands, int nthreads, F f)
{
    OIIO::parallel_for(
        0, bands,
        [&](int band) {
            f(band, roi.ybegin + int(int64_t(roi.height()) * band / bands),
              roi.ybegin + int(int64_t(roi.height()) * (band + 1) / bands));
        },
        OIIO::paropt(nthreads));
}

}  // namespace idmatte::pvt
