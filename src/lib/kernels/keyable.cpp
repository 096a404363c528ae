// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Images built for artists: the keyable image and the colour and edge previews.
#include <idmatte/matte.h>

#include "kernel_pvt.h"

#include <algorithm>
#include <cmath>

namespace idmatte {

void keyable_color(uint32_t id, float& r, float& g)
{
    // The reference tools' formula: the id's low bits shifted up, scaled to [0, 1].
    r = float(double(uint32_t(id << 8)) / 4294967295.0);
    g = float(double(uint32_t(id << 16)) / 4294967295.0);
}

bool keyable(OIIO::ImageBuf& dst, const RankImage& ranks, OIIO::ROI roi, int nthreads)
{
    return pvt::run_into(dst, [&] {
    roi = pvt::prepare_dst(dst, ranks, roi, { "R", "G", "B" });
    const int depth = ranks.depth();
    pvt::for_each_pixel(ranks, dst, roi, nthreads, [=](const uint32_t* ids, const float* cov, float* out) {
        float r = 0.f, g = 0.f;
        for (int k = 0; k < depth; ++k) {
            float cr, cg;
            keyable_color(ids[k], cr, cg);
            r += cov[k] * cr;
            g += cov[k] * cg;
        }
        out[0] = r;
        out[1] = g;
        out[2] = depth > 0 ? id_to_float(ids[0]) : 0.f;  // bit copy: eyedropper reads an id
    });
    });
}

OIIO::ImageBuf keyable(const RankImage& ranks, OIIO::ROI roi, int nthreads)
{
    return pvt::returned(ranks, roi, [&](OIIO::ImageBuf& dst, OIIO::ROI r) {
        return keyable(dst, ranks, r, nthreads);
    });
}

PreviewMode parse_preview_mode(std::string_view text)
{
    if (text == "colors" || text == "colours")
        return PreviewMode::Colors;
    if (text == "edges")
        return PreviewMode::Edges;
    throw Error(ErrorKind::Usage, {},
                "unknown preview mode '" + std::string(text) + "' (expected colors or edges)");
}

void preview_color(uint32_t id, float rgb[3])
{
    const float value = std::fabs(id_to_float(id));
    int exponent = 0;
    const float mantissa = std::isfinite(value) ? std::frexp(value, &exponent) : 0.f;
    static constexpr float factors[3] = { 1.f, 16.f, 64.f };
    for (int c = 0; c < 3; ++c)
        rgb[c] = std::fmod(mantissa * factors[c], 0.25f);
}

bool preview(OIIO::ImageBuf& dst, const RankImage& ranks, PreviewMode mode,
             const Selection& highlight, OIIO::ROI roi, int nthreads)
{
    return pvt::run_into(dst, [&] {
    roi = pvt::prepare_dst(dst, ranks, roi, { "R", "G", "B" });
    const int depth = ranks.depth();
    const int colour_ranks = std::min(depth, 4);  // as Nuke's preview: the first 4 ranks
    pvt::for_each_pixel(ranks, dst, roi, nthreads, [&](const uint32_t* ids, const float* cov, float* out) {
        float rgb[3] = { 0.f, 0.f, 0.f };
        for (int k = 0; k < colour_ranks; ++k) {
            float c[3];
            preview_color(ids[k], c);
            for (int i = 0; i < 3; ++i)
                rgb[i] += c[i] * cov[k];
        }
        if (mode == PreviewMode::Edges) {
            const float edge = depth > 1 ? 2.f * cov[1] : 0.f;
            for (float& v : rgb)
                v *= edge;
        }
        if (!highlight.empty()) {
            float m = 0.f;
            for (int k = 0; k < depth; ++k)
                if (highlight.contains(ids[k]))
                    m += cov[k];
            for (float& v : rgb)
                v += 0.5f * m * (1.f - v);
        }
        std::copy(rgb, rgb + 3, out);
    });
    });
}

OIIO::ImageBuf preview(const RankImage& ranks, PreviewMode mode, const Selection& highlight,
                       OIIO::ROI roi, int nthreads)
{
    return pvt::returned(ranks, roi, [&](OIIO::ImageBuf& dst, OIIO::ROI r) {
        return preview(dst, ranks, mode, highlight, r, nthreads);
    });
}

}  // namespace idmatte
