// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// --info (text and JSON) and --info:check=1, the validation against FORMAT.md.
//
// The pixel checks below are the one pixel loop of the command: the core has no validation
// function yet (they belong there, next to File::open, as `validate(const Layer&)`); until it
// does they live here, reading only the public RankImage.
#include "cli.h"

#include <OpenImageIO/strutil.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <set>
#include <sstream>
#include <unordered_set>

namespace idmatte::cli {

namespace {

using json = nlohmann::ordered_json;

json window_json(const OIIO::ROI& r)
{
    return json { { "x", r.xbegin }, { "y", r.ybegin }, { "width", r.width() },
                  { "height", r.height() } };
}

std::string window_text(const OIIO::ROI& r)
{
    return OIIO::Strutil::fmt::format("{}x{} at ({},{})", r.width(), r.height(), r.xbegin, r.ybegin);
}

OIIO::ROI data_roi(const OIIO::ImageSpec& s) { return OIIO::ROI(s.x, s.x + s.width, s.y, s.y + s.height); }
OIIO::ROI full_roi(const OIIO::ImageSpec& s)
{
    return OIIO::ROI(s.full_x, s.full_x + s.full_width, s.full_y, s.full_y + s.full_height);
}

struct ManifestSummary {
    size_t names = 0, ids = 0;
    const Manifest* manifest = nullptr;  // null when it could not be loaded (warned)
};

ManifestSummary summarize_manifest(const Layer& layer)
{
    ManifestSummary s;
    try {
        s.manifest = &layer.manifest();
        s.names = s.manifest->size();
        std::set<uint32_t> ids;
        for (const Manifest::Entry& e : s.manifest->entries())
            ids.insert(e.id);
        s.ids = ids.size();
    } catch (const Error&) {
        // The reason is among the layer's warnings.
    }
    return s;
}

// Counts a kind of problem and keeps its first example.
struct Tally {
    size_t count = 0;
    std::string example;
    void add(std::string_view what)
    {
        if (count++ == 0)
            example = std::string(what);
    }
};

// FORMAT.md rules a header and its pixels can break, beyond what File::open already warns.
void check_layer(const Layer& layer, const ManifestSummary& ms, std::vector<std::string>& problems)
{
    const std::string ctx = layer.context();
    const LayerInfo& info = layer.info();
    if (info.conversion.empty())
        problems.push_back(ctx + ": no conversion metadata (expected uint32_to_float32)");
    if (layer.manifest_source() == ManifestSource::None)
        problems.push_back(ctx + ": no manifest (ids cannot be shown as names)");
    if (!info.inline_manifest.empty() && !info.sidecar.empty())
        problems.push_back(ctx + ": both an inline manifest and a sidecar (the sidecar wins)");
    if (ms.manifest) {
        Tally wrong;
        for (const Manifest::Entry& e : ms.manifest->entries())
            if (hash_name(e.name, layer.hash()) != e.id)
                wrong.add("'" + e.name + "' is " + id_hex(e.id) + " but hashes to "
                          + id_hex(hash_name(e.name, layer.hash())));
        if (wrong.count)
            problems.push_back(ctx + ": " + std::to_string(wrong.count)
                               + " manifest ids are not the hash of their name (e.g. "
                               + wrong.example + ")");
    }
    std::shared_ptr<const RankImage> ranks;
    try {
        layer.check_decodable();
        ranks = layer.ranks();
    } catch (const Error& e) {
        if (layer.info().ranks.size() && std::string(e.what()).find("cannot read") != std::string::npos)
            problems.push_back(e.what());
        return;  // a header problem, already in the warnings
    }
    const int depth = ranks->depth();
    const OIIO::ROI roi = ranks->roi();
    std::unordered_set<uint32_t> listed;
    if (ms.manifest)
        for (const Manifest::Entry& e : ms.manifest->entries())
            listed.insert(e.id);
    Tally bad_id, duplicate, non_finite, unlisted;
    std::set<uint32_t> unlisted_ids;
    for (int y = roi.ybegin; y < roi.yend; ++y)
        for (int x = roi.xbegin; x < roi.xend; ++x) {
            const RankSample* px = ranks->pixel(x, y);
            const std::string where = "(" + std::to_string(x) + "," + std::to_string(y) + ")";
            for (int k = 0; k < depth; ++k) {
                const uint32_t id = px[k].id;
                const uint32_t exponent = (id >> 23) & 0xffu;
                if (id != 0 && (exponent == 0 || exponent == 0xffu))
                    bad_id.add(id_hex(id) + " at " + where);
                if (!std::isfinite(px[k].coverage))
                    non_finite.add(where);
                if (id != 0 && px[k].coverage != 0.f && !listed.empty() && !listed.count(id)
                    && unlisted_ids.insert(id).second)
                    unlisted.add(id_hex(id) + " at " + where);
                for (int j = 0; j < k; ++j)
                    if (id != 0 && px[j].id == id) {
                        duplicate.add(id_hex(id) + " at " + where);
                        break;
                    }
            }
        }
    auto report = [&](const Tally& t, const char* what) {
        if (t.count)
            problems.push_back(ctx + ": " + std::to_string(t.count) + " " + what + " (e.g. "
                               + t.example + ")");
    };
    report(bad_id, "id samples are not valid ids (float exponent 0 or 255)");
    report(duplicate, "pixels hold the same id in two ranks");
    report(non_finite, "coverage samples are NaN or infinite");
    report(unlisted, "ids in the pixels have no manifest name");
}

}  // namespace

int describe_file(const File& file, bool as_json, bool check, std::string& out)
{
    std::vector<std::string> problems;
    json j;
    std::ostringstream t;
    j["file"] = file.path();
    json parts = json::array();
    t << file.path() << ": " << file.specs().size() << " part(s), " << file.layers().size()
      << " layer(s)\n";
    for (size_t s = 0; s < file.specs().size(); ++s) {
        const OIIO::ImageSpec& spec = file.specs()[s];
        const std::string name = spec.get_string_attribute("oiio:subimagename");
        parts.push_back({ { "index", int(s) }, { "name", name }, { "nchannels", spec.nchannels },
                          { "tiled", spec.tile_width > 0 }, { "data_window", window_json(data_roi(spec)) },
                          { "display_window", window_json(full_roi(spec)) } });
        t << "  part " << s << (name.empty() ? "" : " '" + name + "'") << ": data "
          << window_text(data_roi(spec)) << ", display " << window_text(full_roi(spec)) << ", "
          << spec.nchannels << " channels, " << (spec.tile_width > 0 ? "tiled" : "scanline") << "\n";
    }
    j["subimages"] = parts;
    json layers = json::array();
    for (const LayerRef& l : file.layers()) {
        const ManifestSummary ms = summarize_manifest(*l);
        const std::vector<std::string> warnings = l->warnings();
        const LayerInfo& info = l->info();
        json lj;
        lj["name"] = l->name();
        lj["key"] = l->key();
        lj["subimage"] = l->subimage();
        lj["hash"] = info.hash_name.empty() ? nullptr : json(info.hash_name);
        lj["conversion"] = info.conversion.empty() ? nullptr : json(info.conversion);
        lj["depth"] = l->depth();
        lj["channels"] = l->channel_names();
        lj["id_channel_type"] = l->id_channel_type();
        lj["manifest"] = { { "source", manifest_source_name(l->manifest_source()) },
                           { "path", info.sidecar.empty() ? nullptr : json(info.sidecar) },
                           { "names", ms.names },
                           { "ids", ms.ids } };
        lj["data_window"] = window_json(l->data_window());
        lj["display_window"] = window_json(l->display_window());
        lj["warnings"] = warnings;
        layers.push_back(lj);

        t << "  layer '" << l->name() << "' (key " << l->key() << ", part " << l->subimage()
          << "): " << (info.hash_name.empty() ? "no hash" : info.hash_name) << ", "
          << (info.conversion.empty() ? "no conversion" : info.conversion) << ", depth "
          << l->depth() << ", id channels " << l->id_channel_type() << "\n";
        t << "    channels: " << OIIO::Strutil::join(l->channel_names(), " ") << "\n";
        t << "    manifest: " << manifest_source_name(l->manifest_source());
        if (!info.sidecar.empty())
            t << " '" << info.sidecar << "'";
        t << ", " << ms.names << " names, " << ms.ids << " ids\n";
        for (const std::string& w : warnings)
            t << "    warning: " << w << "\n";
        if (check) {
            problems.insert(problems.end(), warnings.begin(), warnings.end());
            check_layer(*l, ms, problems);
        }
    }
    j["layers"] = layers;
    j["warnings"] = file.warnings();
    for (const std::string& w : file.warnings())
        t << "  warning: " << w << "\n";
    if (check) {
        problems.insert(problems.begin(), file.warnings().begin(), file.warnings().end());
        j["problems"] = problems;
        for (const std::string& p : problems)
            t << "  problem: " << p << "\n";
        t << "  check: " << (problems.empty() ? "OK" : std::to_string(problems.size()) + " problem(s)")
          << "\n";
    }
    out += as_json ? j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n" : t.str();
    return int(problems.size());
}

}  // namespace idmatte::cli
