// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The colour nodes: an OpenColorIO transform inside a matte (MatteGrade) and colour conversion
// (ColorConvert), both through apply_color: the shared processor applied with OCIO's CPU
// processor on packed rows of the pixels inside the matte, in parallel.
#include <idmatte/error.h>
#include <idmatte/nodes/color.h>

#include "node_pvt.h"
#include "ocio_cache_pvt.h"
#include "transform_pvt.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imagebufalgo_util.h>

#include <cstring>
#include <mutex>

namespace idmatte::nodes {

namespace IBA = OIIO::ImageBufAlgo;

namespace {

int alpha_index(const OIIO::ImageSpec& spec)
{
    if (spec.alpha_channel >= 0)
        return spec.alpha_channel;
    return spec.channelindex("A");
}

// A float copy of `image` over `r`, bit for bit: pixels outside the matte stay as they are.
// A local float input is copied row by row (ImageBufAlgo::copy over a ROI goes through its
// pixel iterators, several times slower).
OIIO::ImageBuf float_copy(const OIIO::ImageBuf& image, const OIIO::ROI& r, int nthreads)
{
    OIIO::ImageBuf out;
    if (image.localpixels() && image.spec().format == OIIO::TypeDesc::FLOAT) {
        OIIO::ImageSpec spec = image.spec();
        spec.x = r.xbegin, spec.y = r.ybegin, spec.width = r.width(), spec.height = r.height();
        out.reset(spec, OIIO::InitializePixels::No);
        IBA::parallel_image(r, nthreads, [&](OIIO::ROI block) {
            for (int y = block.ybegin; y < block.yend; ++y)
                std::memcpy(out.pixeladdr(block.xbegin, y), image.pixeladdr(block.xbegin, y),
                            size_t(block.width()) * spec.pixel_bytes());
        });
    } else {
        out = IBA::copy(image, OIIO::TypeDesc::FLOAT, r, nthreads);
    }
    if (out.has_error())
        throw Error("image", out.geterror());
    return out;
}

// The matte's values over a region: read in place when the matte is a local float image
// covering the region (a Keyer's output), else from a float plane of its own.
struct MatteView {
    OIIO::ImageBuf plane;
    const float* values = nullptr;  // at the region's first pixel; null: 1 everywhere
    size_t stride = 1, row_stride = 0;

    MatteView(const OIIO::ImageBuf* matte, const OIIO::ROI& r, int nthreads)
        : row_stride(size_t(r.width()))
    {
        if (matte && matte->localpixels() && matte->spec().format == OIIO::TypeDesc::FLOAT
            && matte->xbegin() <= r.xbegin && matte->xend() >= r.xend
            && matte->ybegin() <= r.ybegin && matte->yend() >= r.yend) {
            values = static_cast<const float*>(matte->pixeladdr(r.xbegin, r.ybegin))
                     + matte_channel(*matte);
            stride = size_t(matte->nchannels());
            row_stride = size_t(matte->scanline_stride()) / sizeof(float);
        } else if (matte) {
            plane = matte_plane(*matte, r, nthreads);
            values = static_cast<const float*>(plane.localpixels());
        }
    }
};

// One row of the grade: the pixels inside the matte gathered as straight colour, transformed
// in one OCIO call, mixed back as (1 - m) * in + m * ocio(in) (the input where m = 0, the
// transform's result exactly where m = 1) and premultiplied again.
void grade_row(float* row, const float* mrow, size_t mstride, int width, int nch, int alpha,
               const OCIO::ConstCPUProcessorRcPtr& cpu, std::vector<float>& colour,
               std::vector<int>& xs)
{
    int n = 0;
    for (int i = 0; i < width; ++i) {
        if (mrow && mrow[size_t(i) * mstride] == 0.f)
            continue;
        const float* px = row + size_t(i) * size_t(nch);
        const float a = alpha >= 0 ? px[alpha] : 1.f;
        const float k = (alpha >= 0 && a != 0.f) ? a : 1.f;
        for (int c = 0; c < 3; ++c)
            colour[size_t(n) * 3 + size_t(c)] = k == 1.f ? px[c] : px[c] / k;
        xs[size_t(n)] = i;
        ++n;
    }
    if (n == 0)
        return;
    OCIO::PackedImageDesc desc(colour.data(), n, 1, 3);
    cpu->apply(desc);
    for (int j = 0; j < n; ++j) {
        const int i = xs[size_t(j)];
        float* px = row + size_t(i) * size_t(nch);
        const float m = mrow ? mrow[size_t(i) * mstride] : 1.f;
        const float a = alpha >= 0 ? px[alpha] : 1.f;
        const float k = (alpha >= 0 && a != 0.f) ? a : 1.f;
        for (int c = 0; c < 3; ++c) {
            const float in = k == 1.f ? px[c] : px[c] / k;
            const float mixed = (1.f - m) * in + m * colour[size_t(j) * 3 + size_t(c)];
            px[c] = k == 1.f ? mixed : mixed * k;
        }
    }
}

}  // namespace

Layout colour_layout(Layout image, const OIIO::ROI& roi)
{
    image.data_window = clip_roi(roi, image.data_window);
    image.format = OIIO::TypeDesc::FLOAT;
    return image;
}

OIIO::ImageBuf apply_color(const OIIO::ImageBuf& image, const OIIO::ImageBuf* matte,
                           const Value& transform, bool premultiplied, const std::string& config,
                           OIIO::ROI roi, int nthreads)
{
    check_transform(transform, "transform");
    const OCIO::ConstCPUProcessorRcPtr cpu = processor_for(transform, config);
    if (image.nchannels() < 3)
        throw Error(ErrorKind::Usage, image.name().empty() ? "image" : image.name(),
                    "colour needs R, G, B (the image has "
                        + std::to_string(image.nchannels()) + " channels)");
    const OIIO::ROI r = clip_roi(roi, image.roi());
    OIIO::ImageBuf out = float_copy(image, r, nthreads);
    const MatteView mattes(matte, r, nthreads);
    const int nch = out.nchannels();
    const int alpha = premultiplied ? alpha_index(out.spec()) : -1;

    std::mutex error_mutex;
    std::string error;
    IBA::parallel_image(r, nthreads, [&](OIIO::ROI block) {
        std::vector<float> colour(size_t(block.width()) * 3);
        std::vector<int> xs(size_t(block.width()));
        for (int y = block.ybegin; y < block.yend; ++y) {
            float* row = static_cast<float*>(out.pixeladdr(block.xbegin, y));
            const float* mrow = mattes.values
                                    ? mattes.values + size_t(y - r.ybegin) * mattes.row_stride
                                          + size_t(block.xbegin - r.xbegin) * mattes.stride
                                    : nullptr;
            try {
                grade_row(row, mrow, mattes.stride, block.width(), nch, alpha, cpu, colour, xs);
            } catch (const std::exception& e) {
                std::lock_guard<std::mutex> lock(error_mutex);
                error = e.what();
                return;
            }
        }
    });
    if (!error.empty())
        throw Error("OCIO", error);
    return out;
}

// ---------------------------------------------------------------------------------------------

MatteGrade::MatteGrade(std::string name)
    : Node(std::move(name),
           { { "image", true, "the image to grade" },
             { "matte", false, "the matte (its A channel); required unless whole_image" } },
           {
               { "transform", Value { { "type", "exposure_contrast" }, { "exposure", 0.0 } },
                 "the OpenColorIO transform (cdl, exposure_contrast, colorspace, look)" },
               { "premultiplied", true, "the image has associated alpha" },
               { "config", "", "an .ocio config; empty: $OCIO, else the shipped one" },
               { "whole_image", false, "grade the whole image (no matte connected)" },
           })
{
}

bool MatteGrade::input_required(const InputSpec& input) const
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    return input.name == "matte" ? !bool_param("whole_image") : input.required;
}

void MatteGrade::check_param(const std::string& name, const Value& v) const
{
    if (name == "transform")
        check_transform(v, context() + ".transform");
}

OIIO::ImageBuf MatteGrade::compute(const Context& ctx)
{
    std::shared_ptr<const OIIO::ImageBuf> image = input_image("image", ctx);
    std::shared_ptr<const OIIO::ImageBuf> matte;
    if (input("matte"))
        matte = input_image("matte", ctx);
    return apply_color(*image, matte.get(), value("transform"), bool_param("premultiplied"),
                       string_param("config"), clip_roi(ctx.roi, image->roi()), ctx.nthreads);
}

Layout MatteGrade::compute_layout(const Context& ctx) const
{
    return colour_layout(input_layout("image", ctx), ctx.roi);
}

ColorConvert::ColorConvert(std::string name)
    : Node(std::move(name), { { "image", true, "the image to convert" } },
           {
               { "src", "scene_linear", "the image's colour space" },
               { "dst", "", "the colour space to convert to" },
               { "display", "", "or: the display to convert to" },
               { "view", "", "the display's view (empty: its default)" },
               { "premultiplied", true, "the image has associated alpha" },
               { "config", "", "an .ocio config; empty: $OCIO, else the shipped one" },
           })
{
}

void ColorConvert::check_param(const std::string&, const Value&) const {}

Value ColorConvert::transform() const
{
    Value t;
    if (!string_param("display").empty())
        t = { { "type", "display" }, { "src", string_param("src") },
              { "display", string_param("display") }, { "view", string_param("view") } };
    else if (!string_param("dst").empty())
        t = { { "type", "colorspace" }, { "src", string_param("src") },
              { "dst", string_param("dst") } };
    else
        throw Error(ErrorKind::Usage, context(), "set 'dst' (a colour space) or 'display'");
    return t;
}

OIIO::ImageBuf ColorConvert::compute(const Context& ctx)
{
    const Value t = transform();
    std::shared_ptr<const OIIO::ImageBuf> image = input_image("image", ctx);
    return apply_color(*image, nullptr, t, bool_param("premultiplied"), string_param("config"),
                       clip_roi(ctx.roi, image->roi()), ctx.nthreads);
}

Layout ColorConvert::compute_layout(const Context& ctx) const
{
    transform();  // refused as compute() refuses it
    return colour_layout(input_layout("image", ctx), ctx.roi);
}

}  // namespace idmatte::nodes
