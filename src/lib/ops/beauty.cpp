// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Reading the beauty RGBA through the checked EXR path, and premultiplying it by a matte.
#include "../file/exr_input_pvt.h"
#include "../memory_pvt.h"

#include <idmatte/beauty.h>
#include <idmatte/error.h>

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/parallel.h>

#include <algorithm>
#include <functional>
#include <new>
#include <vector>

#include <unistd.h>

namespace idmatte {

namespace {

struct BeautyChannels {
    int subimage = -1;
    int rgba[4] = { -1, -1, -1, -1 };  // channel indices; A may be -1
};

bool has_rgb(const OIIO::ImageSpec& spec, BeautyChannels& out, int subimage)
{
    static const char* const names[4] = { "R", "G", "B", "A" };
    BeautyChannels c;
    c.subimage = subimage;
    for (int i = 0; i < 4; ++i)
        c.rgba[i] = spec.channelindex(names[i]);
    if (c.rgba[0] < 0 || c.rgba[1] < 0 || c.rgba[2] < 0)
        return false;
    out = c;
    return true;
}

// The rows read (x0..x1, from row y0; nch channels from lo) as RGBA over `roi`, with the
// file's display window; A is 1 where the part has none.
OIIO::ImageBuf rgba_from_rows(const std::vector<float>& rows, int x0, int x1, int y0, int lo,
                              int nch, const BeautyChannels& ch, const OIIO::ImageSpec& spec,
                              const OIIO::ROI& roi, const std::function<Error()>& too_large,
                              int nthreads)
{
    OIIO::ImageSpec out_spec(roi.width(), roi.height(), 4, OIIO::TypeDesc::FLOAT);
    out_spec.x = roi.xbegin, out_spec.y = roi.ybegin;
    out_spec.full_x = spec.full_x, out_spec.full_y = spec.full_y;
    out_spec.full_width = spec.full_width, out_spec.full_height = spec.full_height;
    out_spec.channelnames = { "R", "G", "B", "A" };
    out_spec.alpha_channel = 3;
    OIIO::ImageBuf out;
    try {
        out.reset(out_spec, OIIO::InitializePixels::No);
    } catch (const std::bad_alloc&) {
        throw too_large();
    }
    float* dst = static_cast<float*>(out.localpixels());
    const size_t row_len = size_t(x1 - x0) * size_t(nch);
    OIIO::parallel_for(int64_t(0), int64_t(roi.height()), [&](int64_t row) {
        const float* src = rows.data() + size_t(roi.ybegin + row - y0) * row_len
                           + size_t(roi.xbegin - x0) * size_t(nch);
        float* d = dst + size_t(row) * size_t(roi.width()) * 4;
        for (int x = 0; x < roi.width(); ++x, src += nch, d += 4)
            for (int c = 0; c < 4; ++c)
                d[c] = ch.rgba[c] < 0 ? 1.f : src[ch.rgba[c] - lo];
    }, OIIO::paropt(nthreads));
    return out;
}

OIIO::ImageBuf read_part(const File& file, const BeautyChannels& ch, OIIO::ROI roi,
                         int nthreads)
{
    const OIIO::ImageSpec& spec = file.specs()[size_t(ch.subimage)];
    const OIIO::ROI data(spec.x, spec.x + spec.width, spec.y, spec.y + spec.height);
    roi = roi.defined() ? OIIO::roi_intersection(roi, data) : data;
    roi.zbegin = 0, roi.zend = 1, roi.chbegin = 0, roi.chend = 4;
    const std::string part = "part " + std::to_string(ch.subimage);
    if (roi.width() <= 0 || roi.height() <= 0)
        throw Error(ErrorKind::Usage, file.path(),
                    part + ": the region is outside the beauty's data window");

    // OIIO reads a contiguous channel range; A is fetched only when the part has it.
    int lo = ch.rgba[0], hi = ch.rgba[0] + 1;
    for (int c : ch.rgba)
        if (c >= 0)
            lo = std::min(lo, c), hi = std::max(hi, c + 1);
    const int nch = hi - lo;

    // The rows the region needs, whole rows (or whole tiles) of the data window: a header can
    // claim any size, so refuse what cannot fit before allocating (Linux would grant it and
    // kill the process on first touch), and name the file when an allocation fails.
    int y0 = roi.ybegin, y1 = roi.yend, x0 = data.xbegin, x1 = data.xend;
    if (spec.tile_width > 0) {
        const int th = std::max(1, spec.tile_height);
        y0 = data.ybegin + (roi.ybegin - data.ybegin) / th * th;
        y1 = std::min(data.yend, data.ybegin + (roi.yend - data.ybegin + th - 1) / th * th);
    }
    const size_t rows_bytes = size_t(x1 - x0) * size_t(y1 - y0) * size_t(nch) * sizeof(float);
    const size_t out_bytes = size_t(roi.width()) * size_t(roi.height()) * 4 * sizeof(float);
    const std::function<Error()> too_large = [&] {
        return Error(ErrorKind::Resource, file.path(),
                     part + ": beauty window " + std::to_string(roi.width()) + "x"
                         + std::to_string(roi.height()) + " is too large to read");
    };
    if (pvt::exceeds_physical_memory(rows_bytes + out_bytes))
        throw too_large();
    std::vector<float> rows;
    try {
        rows.resize(rows_bytes / sizeof(float));
    } catch (const std::bad_alloc&) {
        throw too_large();
    }

    std::string open_error;
    auto in = pvt::open_exr(file.path(), open_error);
    if (!in)
        throw Error(ErrorKind::Input, file.path(), "cannot open: " + open_error);
    const bool ok = spec.tile_width > 0
                        ? in->read_tiles(ch.subimage, 0, x0, x1, y0, y1, 0, 1, lo, hi,
                                         OIIO::TypeDesc::FLOAT, rows.data())
                        : in->read_scanlines(ch.subimage, 0, y0, y1, 0, lo, hi,
                                             OIIO::TypeDesc::FLOAT, rows.data());
    if (!ok) {
        const std::string err = in->geterror();
        throw Error(ErrorKind::Input, file.path(), part + ": cannot read the beauty: "
                                     + (err.empty() ? std::string("unknown error") : err));
    }
    return rgba_from_rows(rows, x0, x1, y0, lo, nch, ch, spec, roi, too_large, nthreads);
}

// The beauty's channels in the preferred part when it has R, G, B, else in the first that does.
bool find_beauty(const File& file, int prefer, BeautyChannels& ch)
{
    const auto& specs = file.specs();
    bool found = prefer >= 0 && prefer < int(specs.size()) && has_rgb(specs[size_t(prefer)], ch, prefer);
    for (int s = 0; !found && s < int(specs.size()); ++s)
        found = has_rgb(specs[size_t(s)], ch, s);
    return found;
}

OIIO::ImageBuf read_first(const File& file, int prefer, OIIO::ROI roi, int nthreads)
{
    BeautyChannels ch;
    if (!find_beauty(file, prefer, ch))
        throw Error(ErrorKind::Input, file.path(), "no beauty channels R, G, B in any part");
    return read_part(file, ch, roi, nthreads);
}

}  // namespace

OIIO::ImageBuf read_beauty(const File& file, OIIO::ROI roi, int nthreads)
{
    return read_first(file, -1, roi, nthreads);
}

OIIO::ImageBuf read_beauty(const File& file, const Layer& layer, OIIO::ROI roi, int nthreads)
{
    return read_first(file, layer.subimage(), roi, nthreads);
}

int beauty_subimage(const File& file, const Layer* layer)
{
    BeautyChannels ch;
    return find_beauty(file, layer ? layer->subimage() : -1, ch) ? ch.subimage : -1;
}

OIIO::ImageBuf premultiply(const OIIO::ImageBuf& rgba, const OIIO::ImageBuf& matte,
                           OIIO::ROI roi, int nthreads)
{
    if (rgba.nchannels() != 4 || matte.nchannels() != 1)
        throw Error(ErrorKind::Usage, "premultiply", "expected an RGBA image and a one-channel matte, got "
                                       + std::to_string(rgba.nchannels()) + " and "
                                       + std::to_string(matte.nchannels()) + " channels");
    if (!roi.defined())
        roi = OIIO::roi_union(rgba.roi(), matte.roi());
    roi.chbegin = 0, roi.chend = 4;
    const int spread[4] = { 0, 0, 0, 0 };
    const OIIO::ImageBuf m4 = OIIO::ImageBufAlgo::channels(matte, 4, spread, {}, {}, false,
                                                            nthreads);
    OIIO::ImageBuf out = OIIO::ImageBufAlgo::mul(rgba, m4, roi, nthreads);
    if (out.has_error())
        throw Error(ErrorKind::Output, "premultiply", out.geterror());
    OIIO::ImageSpec& spec = out.specmod();
    spec.channelnames = { "R", "G", "B", "A" };
    spec.alpha_channel = 3;
    spec.full_x = rgba.spec().full_x, spec.full_y = rgba.spec().full_y;
    spec.full_width = rgba.spec().full_width, spec.full_height = rgba.spec().full_height;
    return out;
}

}  // namespace idmatte
