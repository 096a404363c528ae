// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Validation against FORMAT.md: the header and manifest rules File::open does not already warn
// about, and one parallel pass over the pixels.
#include <idmatte/layer.h>
#include <idmatte/hash.h>
#include <idmatte/validate.h>

#include "kernel_pvt.h"

#include <algorithm>
#include <cmath>
#include <unordered_set>

namespace idmatte {

namespace {

    // Counts a kind of problem and keeps where it first occurs. The message is built once at
    // the end: formatting per pixel would cost more than the check itself.
    struct Tally {
        size_t count = 0;
        int x = 0, y = 0;
        uint32_t id = 0;
        void add(int px, int py, uint32_t pid)
        {
            if (count++ == 0)
                x = px, y = py, id = pid;
        }
        void add(const Tally& o)
        {
            if (o.count && !count)
                x = o.x, y = o.y, id = o.id;
            count += o.count;
        }
    };

    // What one band of rows finds; bands are merged in row order, so counts and first examples
    // are those of a serial scan whatever the thread count.
    struct BandFindings {
        Tally bad_id, duplicate, non_finite;
        std::vector<Tally> unlisted;  // first occurrence of each unlisted id, in scan order
    };

    std::string where(const Tally& t)
    {
        return "(" + std::to_string(t.x) + "," + std::to_string(t.y) + ")";
    }

    void report(std::vector<std::string>& problems, std::string_view context, const Tally& t,
                const char* what, bool with_id)
    {
        if (t.count)
            problems.push_back(std::string(context) + ": " + std::to_string(t.count) + " " + what
                               + " (e.g. " + (with_id ? id_hex(t.id) + " at " : std::string())
                               + where(t) + ")");
    }

}  // namespace

std::vector<std::string> validate_pixels(const RankImage& ranks, const Manifest& manifest,
                                         std::string_view context, OIIO::ROI roi, int nthreads)
{
    roi = pvt::resolve_roi(ranks, roi);
    const int depth = ranks.depth();
    std::unordered_set<uint32_t> listed;
    for (const Manifest::Entry& e : manifest.entries())
        listed.insert(e.id);

    // Enough bands to keep every thread busy; each holds only a few counters.
    const int bands = std::max(1, std::min(roi.height(), 64));
    std::vector<BandFindings> found(static_cast<size_t>(bands));
    pvt::for_each_band(roi, bands, nthreads, [&](int band, int y0, int y1) {
        BandFindings& f = found[size_t(band)];
        std::unordered_set<uint32_t> seen_unlisted;
        for (int y = y0; y < y1; ++y) {
            const uint32_t* ids = ranks.ids(roi.xbegin, y);
            const float* cov = ranks.coverage(roi.xbegin, y);
            for (int x = roi.xbegin; x < roi.xend; ++x, ids += depth, cov += depth)
                for (int k = 0; k < depth; ++k) {
                    const uint32_t id = ids[k];
                    const uint32_t exponent = (id >> 23) & 0xffu;
                    if (id != 0 && (exponent == 0 || exponent == 0xffu))
                        f.bad_id.add(x, y, id);
                    if (!std::isfinite(cov[k]))
                        f.non_finite.add(x, y, id);
                    if (id != 0 && cov[k] != 0.f && !listed.empty()
                        && !listed.count(id) && seen_unlisted.insert(id).second) {
                        f.unlisted.emplace_back();
                        f.unlisted.back().add(x, y, id);
                    }
                    for (int j = 0; j < k; ++j)
                        if (id != 0 && ids[j] == id) {
                            f.duplicate.add(x, y, id);
                            break;
                        }
                }
        }
    });

    BandFindings all;
    Tally unlisted;
    std::unordered_set<uint32_t> unlisted_ids;
    for (const BandFindings& f : found) {
        all.bad_id.add(f.bad_id);
        all.duplicate.add(f.duplicate);
        all.non_finite.add(f.non_finite);
        for (const Tally& u : f.unlisted)
            if (unlisted_ids.insert(u.id).second)
                unlisted.add(u);
    }
    std::vector<std::string> problems;
    report(problems, context, all.bad_id, "id samples are not valid ids (float exponent 0 or 255)",
           true);
    report(problems, context, all.duplicate, "pixels hold the same id in two ranks", true);
    report(problems, context, all.non_finite, "coverage samples are NaN or infinite", false);
    report(problems, context, unlisted, "ids in the pixels have no manifest name", true);
    return problems;
}

std::vector<std::string> validate(const Layer& layer, int nthreads)
{
    std::vector<std::string> problems = layer.warnings();
    const std::string ctx = layer.context();
    const LayerInfo& info = layer.info();
    if (info.conversion.empty())
        problems.push_back(ctx + ": no conversion metadata (expected uint32_to_float32)");
    if (layer.manifest_source() == ManifestSource::None)
        problems.push_back(ctx + ": no manifest (ids cannot be shown as names)");
    if (info.inline_manifest && !info.inline_manifest->empty() && !info.sidecar.empty())
        problems.push_back(ctx + ": both an inline manifest and a sidecar (the sidecar wins)");

    const Manifest* manifest = nullptr;
    try {
        manifest = &layer.manifest();
    } catch (const Error&) {
        // Refused (a sidecar reaching outside the folder): the reason is among the warnings.
    }
    if (manifest) {
        size_t wrong = 0;
        std::string example;
        for (const Manifest::Entry& e : manifest->entries()) {
            const uint32_t hashed = hash_name(e.name, layer.hash());
            if (hashed != e.id && wrong++ == 0)
                example = "'" + e.name + "' is " + id_hex(e.id) + " but hashes to "
                          + id_hex(hashed);
        }
        if (wrong)
            problems.push_back(ctx + ": " + std::to_string(wrong)
                               + " manifest ids are not the hash of their name (e.g. " + example
                               + ")");
    }

    // A layer that cannot be decoded is a header problem, already among the warnings; pixels
    // that cannot be read (or decoded in this memory) are a problem of their own.
    try {
        layer.check_decodable();
    } catch (const Error&) {
        return problems;
    }
    std::shared_ptr<const RankImage> ranks;
    try {
        ranks = layer.ranks(nthreads);
    } catch (const Error& e) {
        problems.push_back(e.what());
        return problems;
    }
    const Manifest none;
    const std::vector<std::string> pixels
        = validate_pixels(*ranks, manifest ? *manifest : none, ctx, {}, nthreads);
    problems.insert(problems.end(), pixels.begin(), pixels.end());
    return problems;
}

}  // namespace idmatte
