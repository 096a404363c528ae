// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The ranks of authored pixels and the in-memory layer that holds them.
#include "authored_layer_pvt.h"

#include "../file/exr_input_pvt.h"

#include <idmatte/error.h>
#include <idmatte/hash.h>
#include <idmatte/metadata.h>

#include <OpenImageIO/parallel.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>

namespace idmatte::pvt {

float PixelPairs::finish(uint32_t* ids, float* coverage, int depth)
{
    if (m_any) {
        // The null id is what the ids leave: held-out, dropped and occluded coverage included.
        const double rest = 1.0 - sum();
        if (rest > 0.0)
            m_pairs.emplace_back(0u, rest);
    }
    std::sort(m_pairs.begin(), m_pairs.end(), [](const auto& a, const auto& b) {
        const double ma = std::fabs(a.second), mb = std::fabs(b.second);
        return ma != mb ? ma > mb : a.first < b.first;
    });
    const size_t kept = std::min(m_pairs.size(), size_t(depth));
    for (size_t r = 0; r < size_t(depth); ++r) {
        const bool here = r < kept;
        ids[r] = here ? m_pairs[r].first : 0u;
        coverage[r] = here ? float(m_pairs[r].second) : 0.f;
    }
    return kept < m_pairs.size() ? float(std::fabs(m_pairs[kept].second)) : 0.f;
}

LayerRef make_layer(const AuthoredLayer& layer,
                    const std::function<void(int x, int y, PixelPairs& pairs)>& pixel,
                    std::vector<std::string>* warnings, int nthreads)
{
    OIIO::ROI r = layer.region;
    r.zbegin = 0, r.zend = 1, r.chbegin = 0, r.chend = 1;
    const size_t depth = size_t(layer.depth);
    OIIO::ImageSpec spec(r.width(), r.height(), 2 * layer.depth, OIIO::TypeDesc::FLOAT);
    spec.x = r.xbegin;
    spec.y = r.ybegin;
    spec.full_x = layer.display.xbegin;
    spec.full_y = layer.display.ybegin;
    spec.full_width = layer.display.width();
    spec.full_height = layer.display.height();
    spec.channelnames = rank_channel_names(layer.name, layer.depth);
    spec.alpha_channel = -1;
    set_cryptomatte_metadata(spec.extra_attribs, layer.name, layer.hash, layer.manifest);
    Plane<uint32_t> ids;
    Plane<float> coverage;
    try {
        ids.resize(size_t(r.npixels()) * depth);
        coverage.resize(ids.size());
    } catch (const std::bad_alloc&) {
        throw Error(ErrorKind::Resource, layer.source, "data window " + roi_text(r) + " is too large to hold");
    }

    // Per row the largest loss; a float's bits order like the float for values >= 0.
    std::atomic<uint32_t> largest { 0 };
    FirstException first;
    OIIO::parallel_for(
        r.ybegin, r.yend,
        [&](int y) {
            first.run([&] {
                PixelPairs pairs;
                float row_largest = 0.f;
                const size_t row = size_t(y - r.ybegin) * size_t(r.width()) * depth;
                uint32_t* id = ids.data() + row;
                float* cov = coverage.data() + row;
                for (int x = r.xbegin; x < r.xend; ++x, id += depth, cov += depth) {
                    pairs.clear();
                    pixel(x, y, pairs);
                    row_largest = std::max(row_largest, pairs.finish(id, cov, layer.depth));
                }
                uint32_t bits = float_to_id(row_largest), seen = largest.load();
                while (bits > seen && !largest.compare_exchange_weak(seen, bits)) {}
            });
        },
        OIIO::paropt(nthreads));
    first.rethrow();

    const float max_dropped = id_to_float(largest.load());
    spec.attribute(k_max_dropped_attribute, max_dropped);
    if (warnings && max_dropped > 1e-3f) {
        char text[160];
        std::snprintf(text, sizeof text,
                      ": depth %d drops coverage up to %.6g on some pixel (a larger depth keeps it)",
                      layer.depth, double(max_dropped));
        warnings->push_back(layer.source + ": layer " + in_quotes(layer.name) + text);
    }
    auto ranks = std::make_shared<const RankImage>(r, layer.display, layer.depth, std::move(ids),
                                                   std::move(coverage),
                                                   layer.source + ": layer " + in_quotes(layer.name));
    return Layer::from_ranks(layer.source, spec, std::move(ranks), layer.name);
}

OIIO::ROI window_union(const OIIO::ROI& a, const OIIO::ROI& b)
{
    if (!a.defined() || a.npixels() == 0)
        return b;
    if (!b.defined() || b.npixels() == 0)
        return a;
    OIIO::ROI u = OIIO::roi_union(a, b);
    u.zbegin = 0, u.zend = 1, u.chbegin = 0, u.chend = 1;
    return u;
}

int checked_depth(const std::optional<int>& depth, int fallback, std::string_view context)
{
    if (!depth)
        return fallback;
    if (*depth < 1)
        throw Error(ErrorKind::Usage, context, "depth " + std::to_string(*depth) + " must be >= 1");
    return *depth;
}

}  // namespace idmatte::pvt
