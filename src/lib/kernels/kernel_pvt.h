// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Shared plumbing of the pixel kernels: ROI resolution, result allocation, the parallel row and
// band loops.

#include "../file/exr_input_pvt.h"

#include <idmatte/error.h>
#include <idmatte/layer.h>
#include <idmatte/rank_image.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo_util.h>
#include <OpenImageIO/parallel.h>

#include <algorithm>
#include <exception>
#include <initializer_list>
#include <string>
#include <vector>

namespace idmatte::pvt {

// The returning kernels cover the ranks' data window: a default ROI means all of it; any other
// is clipped to it, and must overlap it.
inline OIIO::ROI resolve_roi(const RankImage& ranks, OIIO::ROI roi)
{
    OIIO::ROI r = roi.defined() ? OIIO::roi_intersection(roi, ranks.roi()) : ranks.roi();
    r.zbegin = 0, r.zend = 1, r.chbegin = 0, r.chend = 1;
    if (r.width() <= 0 || r.height() <= 0)
        throw Error(ErrorKind::Usage, ranks.context(), "the region " + roi_text(roi)
                                         + " does not overlap the data window "
                                         + roi_text(ranks.roi()));
    return r;
}

// ImageBufAlgo's rules for a destination: a default ROI is dst's region when dst holds pixels,
// else the ranks' data window; an uninitialised dst is allocated over the ROI (float, the
// ranks' display window, `channels`); an initialised one is written only inside the ROI
// (clipped to dst) and only in channels.size() channels from the ROI's chbegin (0 for a
// default ROI). Throws Error naming the ranks on a dst the kernel cannot fill.
inline OIIO::ROI prepare_dst(OIIO::ImageBuf& dst, const RankImage& ranks, OIIO::ROI roi,
                             std::initializer_list<const char*> channels)
{
    const int nch = int(channels.size());
    if (!dst.initialized()) {
        OIIO::ROI r = roi.defined() ? roi : ranks.roi();
        if (r.width() <= 0 || r.height() <= 0)
            throw Error(ErrorKind::Usage, ranks.context(), "the region " + roi_text(r) + " is empty");
        OIIO::ImageSpec spec(r.width(), r.height(), nch, OIIO::TypeDesc::FLOAT);
        spec.x = r.xbegin;
        spec.y = r.ybegin;
        const OIIO::ROI& d = ranks.display_window();
        spec.full_x = d.xbegin;
        spec.full_y = d.ybegin;
        spec.full_width = d.width();
        spec.full_height = d.height();
        spec.channelnames.assign(channels.begin(), channels.end());
        spec.alpha_channel = -1;
        dst.reset(spec, OIIO::InitializePixels::No);
        r.zbegin = 0, r.zend = 1, r.chbegin = 0, r.chend = nch;
        return r;
    }
    const int first = roi.defined() ? roi.chbegin : 0;
    if (first < 0 || dst.nchannels() < first + nch)
        throw Error(ErrorKind::Usage, ranks.context(), "the destination has " + std::to_string(dst.nchannels())
                                         + " channel(s); this result needs "
                                         + std::to_string(nch) + " from channel "
                                         + std::to_string(first));
    if (dst.spec().depth != 1)
        throw Error(ErrorKind::Usage, ranks.context(), "the destination is a volume; it must be a 2D image");
    OIIO::ROI r = roi.defined() ? OIIO::roi_intersection(roi, dst.roi()) : dst.roi();
    r.zbegin = dst.spec().z, r.zend = dst.spec().z + 1, r.chbegin = first, r.chend = first + nch;
    if (r.width() <= 0 || r.height() <= 0)
        throw Error(ErrorKind::Usage, ranks.context(), "the region " + roi_text(roi)
                                         + " does not overlap the destination "
                                         + roi_text(dst.roi()));
    if (!dst.localpixels() && !dst.make_writable(true))
        throw Error(ErrorKind::Usage, ranks.context(), "the destination cannot be written: " + dst.geterror());
    return r;
}

// Run `f(ids, coverage, out_pixel)` (a pixel's `depth` ids and coverages) for every pixel of
// roi on OIIO's pool, writing channels [roi.chbegin, roi.chend) of dst (out_pixel points at
// the first). Pixels of roi outside the ranks' data window hold no ids: they get 0.
// A local float dst is written in place; any other through a float row and set_pixels (which
// converts to dst's type).
template<class F>
void for_each_pixel(const RankImage& ranks, OIIO::ImageBuf& dst, OIIO::ROI roi, int nthreads, F f)
{
    const int nch = roi.chend - roi.chbegin;
    const int depth = ranks.depth();
    const OIIO::ROI& held = ranks.roi();
    const bool direct = dst.localpixels() && dst.spec().format == OIIO::TypeDesc::FLOAT;
    FirstException first;
    OIIO::ImageBufAlgo::parallel_image(roi, OIIO::paropt(nthreads), [&](OIIO::ROI r) {
        first.run([&] {
            std::vector<float> row;
            if (!direct)
                row.resize(size_t(r.width()) * size_t(nch));
            const int x0 = std::clamp(held.xbegin, r.xbegin, r.xend);
            const int x1 = std::clamp(held.xend, r.xbegin, r.xend);
            const size_t step = direct ? size_t(dst.pixel_stride()) / sizeof(float) : size_t(nch);
            for (int y = r.ybegin; y < r.yend; ++y) {
                float* out = direct ? static_cast<float*>(dst.pixeladdr(r.xbegin, y, roi.zbegin))
                                          + roi.chbegin
                                    : row.data();
                const bool inside = y >= held.ybegin && y < held.yend;
                int x = r.xbegin;
                for (; x < (inside ? x0 : r.xend); ++x, out += step)
                    std::fill(out, out + nch, 0.f);
                if (inside) {
                    const uint32_t* ids = ranks.ids(x0, y);
                    const float* cov = ranks.coverage(x0, y);
                    for (; x < x1; ++x, out += step, ids += depth, cov += depth)
                        f(ids, cov, out);
                    for (; x < r.xend; ++x, out += step)
                        std::fill(out, out + nch, 0.f);
                }
                if (!direct)
                    dst.set_pixels(OIIO::ROI(r.xbegin, r.xend, y, y + 1, roi.zbegin, roi.zend,
                                             roi.chbegin, roi.chend),
                                   OIIO::TypeDesc::FLOAT, row.data());
            }
        });
    });
    first.rethrow();
}

// The dst form's contract: errors go to dst (errorfmt) and false is returned; nothing throws
// through to the caller.
template<class F> bool run_into(OIIO::ImageBuf& dst, F body)
{
    try {
        body();
        return true;
    } catch (const std::exception& e) {
        dst.errorfmt("{}", e.what());
    } catch (...) {
        dst.errorfmt("unknown error");
    }
    return false;
}

// The returning form over the dst form: a fresh image over the data window part of roi.
template<class F> OIIO::ImageBuf returned(const RankImage& ranks, OIIO::ROI roi, F into)
{
    roi = resolve_roi(ranks, roi);
    OIIO::ImageBuf dst;
    if (!into(dst, roi))
        throw Error(ErrorKind::Usage, ranks.context(), dst.geterror());
    return dst;
}

// The ranks a one-pass call over a whole layer (mattes(), decrypt()) works on: the cached
// ones; or, when the layer was streamed once already (it is being asked again, and more will
// likely follow), decoded into the cache now; null: stream the layer, keeping nothing.
inline std::shared_ptr<const RankImage> ranks_to_reuse(const Layer& layer, int nthreads)
{
    std::shared_ptr<const RankImage> all = layer.cached_ranks();
    if (!all && layer.was_streamed())
        all = layer.ranks(nthreads);
    return all;
}

// Run `f(band, ybegin, yend)` for `bands` contiguous, near-equal bands of roi's rows on OIIO's
// pool. For kernels that keep state per band and merge it afterwards in band order: no locks
// per pixel, and the merged result is that of a serial scan whatever the thread count. An
// exception thrown by `f` (a band's state failing to allocate) is rethrown after the loop.
template<class F> void for_each_band(OIIO::ROI roi, int bands, int nthreads, F f)
{
    FirstException first;
    OIIO::parallel_for(
        0, bands,
        [&](int band) {
            first.run([&] {
                f(band, roi.ybegin + int(int64_t(roi.height()) * band / bands),
                  roi.ybegin + int(int64_t(roi.height()) * (band + 1) / bands));
            });
        },
        OIIO::paropt(nthreads));
    first.rethrow();
}

}  // namespace idmatte::pvt
