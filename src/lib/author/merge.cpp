// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// merge_layers: two layers' ranks combined per pixel (over or plus), and the beauty to go with
// them.
#include "authored_layer_pvt.h"

#include "../file/exr_input_pvt.h"

#include <idmatte/author.h>
#include <idmatte/error.h>

#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <map>
#include <set>

namespace idmatte {

using pvt::in_quotes;
using pvt::roi_text;

const char* merge_mode_name(MergeMode mode) { return mode == MergeMode::Plus ? "plus" : "over"; }

MergeMode parse_merge_mode(std::string_view name, std::string_view context)
{
    if (name == "over")
        return MergeMode::Over;
    if (name == "plus")
        return MergeMode::Plus;
    throw Error(ErrorKind::Usage, context,
                "unknown merge mode " + in_quotes(name) + " (expected over or plus)");
}

namespace {

    // The union of both manifests; a name with two ids, or an id that two names of different
    // inputs share, is a warning (the first input's id wins, as Manifest keeps the first).
    Manifest merged_manifest(const Layer& a, const Layer& b, const std::string& context,
                             std::vector<std::string>* warnings)
    {
        std::vector<Manifest::Entry> entries = a.manifest().entries();
        for (const Manifest::Entry& e : b.manifest().entries()) {
            const std::optional<uint32_t> in_a = a.manifest().find_id(e.name);
            if (in_a && *in_a != e.id && warnings)
                warnings->push_back(context + ": manifest collision: " + in_quotes(e.name)
                                    + " has the ids " + id_hex(*in_a) + " and " + id_hex(e.id)
                                    + "; keeping the first");
            entries.push_back(e);
        }
        Manifest merged(std::move(entries));
        if (warnings)
            for (const std::vector<std::string>& group : merged.collisions()) {
                const auto only_in = [&](const Manifest& m) {
                    return std::all_of(group.begin(), group.end(),
                                       [&](const std::string& n) { return m.find_id(n).has_value(); });
                };
                if (only_in(a.manifest()) || only_in(b.manifest()))
                    continue;  // an input's own collision, not the merge's
                std::string names;
                for (const std::string& n : group)
                    names += (names.empty() ? "" : ", ") + in_quotes(n);
                warnings->push_back(context + ": manifest collision: " + names
                                    + " share one id");
            }
        return merged;
    }

    // One input's ranks over the output, with its dropped ids.
    struct Input {
        std::shared_ptr<const RankImage> ranks;
        Selection drop;
        // Add this input's pairs at (x, y), scaled by `f`; returns false when it has no pixel
        // there.
        bool add(int x, int y, double f, pvt::PixelPairs& pairs) const
        {
            const uint32_t* ids = ranks->ids(x, y);
            if (!ids)
                return false;
            const float* cov = ranks->coverage(x, y);
            for (int k = 0; k < ranks->depth(); ++k) {
                if (!drop.empty() && drop.contains(ids[k]))
                    pairs.add(0u, f * cov[k]);  // dropped: what it covered is nothing now
                else
                    pairs.add(ids[k], f * cov[k]);
            }
            return true;
        }
    };

    // The ids `list` drops from `layer`; an entry that names nothing is a warning (a typo
    // would otherwise keep the hidden wheels silently).
    Selection dropped(const Layer& layer, const std::string& list, const char* option,
                      std::vector<std::string>* warnings)
    {
        std::vector<std::string> unmatched;
        Selection ids = layer.select(list, &unmatched);
        if (warnings)
            for (const std::string& entry : unmatched)
                warnings->push_back(layer.context() + ": " + option + " entry " + in_quotes(entry)
                                    + " names nothing in the manifest");
        return ids;
    }

}  // namespace

LayerRef merge_layers(const Layer& a, const Layer& b, const MergeOptions& options, OIIO::ROI roi,
                      int nthreads)
{
    const std::string both = a.file_path() + " and " + b.file_path();
    const std::string context = both + ": layer " + in_quotes(a.name());
    const int depth = pvt::checked_depth(options.depth, std::max(a.depth(), b.depth()), context);
    if (a.display_window() != b.display_window())
        throw Error(ErrorKind::Input, context,
                    "the display windows differ: " + roi_text(a.display_window()) + " in "
                        + a.file_path() + ", " + roi_text(b.display_window()) + " in "
                        + b.file_path());
    if (a.hash() != b.hash())
        throw Error(ErrorKind::Input, context,
                    std::string("the ids are made with different hashes: ") + hash_kind_name(a.hash())
                        + " in " + a.file_path() + ", " + hash_kind_name(b.hash()) + " in "
                        + b.file_path());
    const Input in_a { a.ranks(nthreads), dropped(a, options.drop_a, "drop_a", options.warnings) };
    const Input in_b { b.ranks(nthreads), dropped(b, options.drop_b, "drop_b", options.warnings) };

    pvt::AuthoredLayer out;
    out.name = a.name();
    out.source = a.file_path() + " + " + b.file_path();
    out.hash = a.hash();
    out.manifest = merged_manifest(a, b, context, options.warnings);
    out.region = pvt::window_union(a.data_window(), b.data_window());
    if (roi.defined())
        out.region = OIIO::roi_intersection(out.region, roi);
    if (out.region.width() <= 0 || out.region.height() <= 0)
        throw Error(ErrorKind::Usage, context, "the region " + roi_text(roi)
                                                   + " does not overlap the data windows");
    out.display = a.display_window();
    out.depth = depth;
    const bool over = options.mode == MergeMode::Over;
    return pvt::make_layer(
        out,
        [&](int x, int y, pvt::PixelPairs& pairs) {
            in_a.add(x, y, 1.0, pairs);
            const double alpha_a = over ? std::clamp(pairs.sum(), 0.0, 1.0) : 0.0;
            in_b.add(x, y, 1.0 - alpha_a, pairs);
        },
        options.warnings, nthreads);
}

OIIO::ImageBuf merge_beauty(const OIIO::ImageBuf& a, const OIIO::ImageBuf& b, MergeMode mode,
                            OIIO::ROI roi, int nthreads)
{
    if (!a.initialized() || !b.initialized()) {
        const OIIO::ImageBuf& one = a.initialized() ? a : b;
        return roi.defined() ? OIIO::ImageBufAlgo::copy(one, OIIO::TypeUnknown, roi, nthreads)
                             : one;
    }
    const std::string both = std::string(a.name()) + " and " + std::string(b.name());
    if (a.nchannels() != 4 || b.nchannels() != 4)
        throw Error(ErrorKind::Usage, both,
                    "a merged beauty needs R, G, B, A in both inputs");
    OIIO::ImageBuf result = mode == MergeMode::Plus
                                ? OIIO::ImageBufAlgo::add(a, b, roi, nthreads)
                                : OIIO::ImageBufAlgo::over(a, b, roi, nthreads);
    if (result.has_error())
        throw Error(ErrorKind::Input, both, "cannot merge the beauties: " + result.geterror());
    result.specmod().alpha_channel = 3;
    return result;
}

}  // namespace idmatte
