// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Decrypt: all mattes in two passes. Pass 1 finds each id's bounding box, pass 2 fills the
// cropped mattes. Both passes run over rows on OIIO's pool; pass 1 keeps one box table per
// chunk and merges them, so no locks are taken per pixel.
#include <idmatte/decrypt.h>

#include "kernel_pvt.h"

#include <OpenImageIO/parallel.h>

#include <algorithm>
#include <type_traits>
#include <unordered_map>

namespace idmatte {

float SparseMatte::at(int x, int y) const
{
    if (pixels.empty() || x < bbox.xbegin || x >= bbox.xend || y < bbox.ybegin || y >= bbox.yend)
        return 0.f;
    return pixels[size_t(y - bbox.ybegin) * size_t(bbox.width()) + size_t(x - bbox.xbegin)];
}

namespace {
struct Box {
    int x0 = INT32_MAX, y0 = INT32_MAX, x1 = INT32_MIN, y1 = INT32_MIN;
    void add(int x, int y)
    {
        x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x + 1),
        y1 = std::max(y1, y + 1);
    }
    void add(const Box& b)
    {
        x0 = std::min(x0, b.x0), y0 = std::min(y0, b.y0), x1 = std::max(x1, b.x1),
        y1 = std::max(y1, b.y1);
    }
    bool empty() const { return x1 <= x0; }
};
}  // namespace

std::vector<SparseMatte> decrypt(const RankImage& ranks, const Manifest& manifest, OIIO::ROI roi,
                                 int nthreads)
{
    roi = pvt::resolve_roi(ranks, roi);
    // Distinct ids of the manifest, each with a dense slot index.
    std::unordered_map<uint32_t, uint32_t> slot_of;
    std::vector<uint32_t> slot_ids;
    for (const Manifest::Entry& e : manifest.entries())
        if (slot_of.emplace(e.id, uint32_t(slot_ids.size())).second)
            slot_ids.push_back(e.id);
    const size_t nslots = slot_ids.size();
    const int depth = ranks.depth();

    // Calls f(x, y, slot, coverage) for every sample of rows [y0, y1) with coverage whose id
    // is a manifest id.
    // Neighbouring pixels mostly hold the same id at the same rank, so each rank remembers its
    // last lookup: the hash map is consulted where an object's edge is crossed, not per sample.
    constexpr int64_t unknown = -2, unlisted = -1;
    const auto scan = [&](int y0, int y1, auto fixed_depth, auto&& f) {
        // A depth known at compile time (the common 1 to 8) unrolls the rank loop.
        constexpr int fixed = decltype(fixed_depth)::value;
        const int d = fixed > 0 ? fixed : depth;
        std::vector<uint32_t> last_id(size_t(d), 0);
        std::vector<int64_t> last_slot(size_t(d), unknown);
        for (int y = y0; y < y1; ++y) {
            const uint32_t* ids = ranks.ids(roi.xbegin, y);
            const float* cov = ranks.coverage(roi.xbegin, y);
            for (int x = roi.xbegin; x < roi.xend; ++x, ids += d, cov += d)
                for (int k = 0; k < d; ++k) {
                    if (cov[k] == 0.f)
                        continue;
                    if (last_slot[size_t(k)] == unknown || last_id[size_t(k)] != ids[k]) {
                        const auto it = slot_of.find(ids[k]);
                        last_id[size_t(k)] = ids[k];
                        last_slot[size_t(k)] = it == slot_of.end() ? unlisted : int64_t(it->second);
                    }
                    if (last_slot[size_t(k)] != unlisted)
                        f(x, y, uint32_t(last_slot[size_t(k)]), cov[k]);
                }
        }
    };
    const auto for_each_listed = [&](int y0, int y1, auto&& f) {
        switch (depth) {
        case 1: return scan(y0, y1, std::integral_constant<int, 1>(), f);
        case 2: return scan(y0, y1, std::integral_constant<int, 2>(), f);
        case 3: return scan(y0, y1, std::integral_constant<int, 3>(), f);
        case 4: return scan(y0, y1, std::integral_constant<int, 4>(), f);
        case 5: return scan(y0, y1, std::integral_constant<int, 5>(), f);
        case 6: return scan(y0, y1, std::integral_constant<int, 6>(), f);
        case 7: return scan(y0, y1, std::integral_constant<int, 7>(), f);
        case 8: return scan(y0, y1, std::integral_constant<int, 8>(), f);
        default: return scan(y0, y1, std::integral_constant<int, 0>(), f);
        }
    };

    // Pass 1: bounding boxes, one table per row band, merged afterwards.
    // Few bands: each holds a box per manifest id, and manifests can have 100,000 names.
    const int bands = std::max(1, std::min(roi.height(), 8));
    std::vector<std::vector<Box>> band_boxes(static_cast<size_t>(bands), std::vector<Box>(nslots));
    pvt::for_each_band(roi, bands, nthreads, [&](int band, int y0, int y1) {
        std::vector<Box>& boxes = band_boxes[size_t(band)];
        for_each_listed(y0, y1, [&](int x, int y, uint32_t slot, float) { boxes[slot].add(x, y); });
    });
    std::vector<Box> boxes(nslots);
    for (const auto& b : band_boxes)
        for (size_t s = 0; s < nslots; ++s)
            boxes[s].add(b[s]);
    band_boxes.clear();

    // Pass 2: allocate each crop and fill it. Rows of one id never overlap between bands.
    // Ids spread over the frame make each crop most of the frame: say what it would cost
    // instead of letting std::bad_alloc (which names nothing) escape.
    std::vector<std::vector<float>> crops(nslots);
    size_t total = 0;
    for (size_t s = 0; s < nslots; ++s)
        if (!boxes[s].empty())
            total += size_t(boxes[s].x1 - boxes[s].x0) * size_t(boxes[s].y1 - boxes[s].y0);
    try {
        for (size_t s = 0; s < nslots; ++s)
            if (!boxes[s].empty())
                crops[s].assign(size_t(boxes[s].x1 - boxes[s].x0)
                                    * size_t(boxes[s].y1 - boxes[s].y0),
                                0.f);
    } catch (const std::bad_alloc&) {
        throw Error(ErrorKind::Resource, ranks.context(), "decrypt: the " + std::to_string(nslots) + " mattes need "
                                   + std::to_string((total * sizeof(float)) >> 20)
                                   + " MiB (their ids are spread over the frame); decrypt a "
                                     "smaller region or extract fewer names with a matte list");
    }
    pvt::for_each_band(roi, roi.height(), nthreads, [&](int, int y0, int y1) {
        for_each_listed(y0, y1, [&](int x, int y, uint32_t slot, float coverage) {
            const Box& b = boxes[slot];
            crops[slot][size_t(y - b.y0) * size_t(b.x1 - b.x0) + size_t(x - b.x0)] += coverage;
        });
    });

    // Names sharing an id (hash collisions) each get a copy; the last of them takes the crop.
    std::vector<uint32_t> users(nslots, 0);
    for (const Manifest::Entry& e : manifest.entries())
        ++users[slot_of.at(e.id)];
    std::vector<SparseMatte> out;
    out.reserve(manifest.size());
    for (const Manifest::Entry& e : manifest.entries()) {
        const uint32_t s = slot_of.at(e.id);
        SparseMatte m;
        m.name = e.name;
        m.id = e.id;
        if (!boxes[s].empty()) {
            m.bbox = OIIO::ROI(boxes[s].x0, boxes[s].x1, boxes[s].y0, boxes[s].y1);
            m.pixels = --users[s] == 0 ? std::move(crops[s]) : crops[s];
        }
        out.push_back(std::move(m));
    }
    return out;
}

OIIO::ImageBuf expand(const SparseMatte& matte, OIIO::ROI region, OIIO::ROI display)
{
    OIIO::ImageSpec spec(region.width(), region.height(), 1, OIIO::TypeDesc::FLOAT);
    spec.x = region.xbegin;
    spec.y = region.ybegin;
    spec.full_x = display.xbegin;
    spec.full_y = display.ybegin;
    spec.full_width = display.width();
    spec.full_height = display.height();
    spec.channelnames = { "A" };
    spec.alpha_channel = -1;
    OIIO::ImageBuf dst(spec, OIIO::InitializePixels::Yes);
    float* out = static_cast<float*>(dst.localpixels());
    if (!matte.pixels.empty()) {
        const OIIO::ROI r = OIIO::roi_intersection(matte.bbox, region);
        for (int y = r.ybegin; y < r.yend; ++y)
            for (int x = r.xbegin; x < r.xend; ++x)
                out[size_t(y - region.ybegin) * size_t(region.width()) + size_t(x - region.xbegin)]
                    = matte.at(x, y);
    }
    return dst;
}

}  // namespace idmatte
