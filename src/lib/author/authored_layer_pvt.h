// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// What merge and encrypt share: the per-pixel rule that turns non-null pairs into ranks (combine
// one id's pairs, give the null id the rest, sort, truncate) and the making of the in-memory
// layer they return.

#include <idmatte/file.h>
#include <idmatte/manifest.h>

#include <OpenImageIO/imageio.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace idmatte::pvt {

// The pairs of one output pixel, gathered from the inputs. Reused from pixel to pixel.
class PixelPairs {
public:
    void clear()
    {
        m_pairs.clear();
        m_any = false;
    }
    // Coverage `c` for id `id`. The null id, and ids dropped by the caller, only mark the pixel
    // as covered: the null id's coverage is recomputed in finish().
    void add(uint32_t id, double c)
    {
        if (c != 0.0)
            m_any = true;
        if (id == 0 || c == 0.0)
            return;
        for (auto& p : m_pairs)
            if (p.first == id) {
                p.second += c;
                return;
            }
        m_pairs.emplace_back(id, c);
    }
    // The pixel holds coverage (of any id, even the null or a dropped one).
    void mark_covered() { m_any = true; }
    // The sum of the non-null coverages so far.
    double sum() const
    {
        double s = 0.0;
        for (const auto& p : m_pairs)
            s += p.second;
        return s;
    }
    // Multiply every pair so far by `f`.
    void scale(double f)
    {
        for (auto& p : m_pairs)
            p.second *= f;
    }
    // Write `depth` ranks, ids at `ids` and coverages at `coverage`; returns the largest
    // |coverage| truncation discarded.
    float finish(uint32_t* ids, float* coverage, int depth);

private:
    std::vector<std::pair<uint32_t, double>> m_pairs;
    bool m_any = false;
};

// A layer made in memory: its name, hash, manifest and windows; the extra header attributes
// it carries (the merge's truncation loss).
struct AuthoredLayer {
    std::string name;
    std::string source;  // what the layer's messages name, e.g. "a.exr + b.exr"
    HashKind hash = HashKind::Murmur3;
    Manifest manifest;
    OIIO::ROI region;   // its data window
    OIIO::ROI display;  // its display window
    int depth = 1;
};

// Fill `layer.region` row by row: `pixel(x, y, pairs)` gathers one pixel's pairs (pairs are
// cleared before each call). Records the largest truncation loss in the header (and warns
// through `warnings` above 1e-3) and returns the layer (Layer::from_ranks: the ranks are made
// in their planes, never copied).
LayerRef make_layer(const AuthoredLayer& layer,
                    const std::function<void(int x, int y, PixelPairs& pairs)>& pixel,
                    std::vector<std::string>* warnings, int nthreads);

// The key of the header attribute holding a merge's largest truncation loss.
constexpr const char* k_max_dropped_attribute = "idmatte/merge/max_dropped_coverage";

// The union of two windows (either may be empty: the other one).
OIIO::ROI window_union(const OIIO::ROI& a, const OIIO::ROI& b);

// `depth` when set (a Usage error naming `context` below 1), else `fallback`.
int checked_depth(const std::optional<int>& depth, int fallback, std::string_view context);

}  // namespace idmatte::pvt
