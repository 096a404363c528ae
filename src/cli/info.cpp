// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// --info (text and JSON) and --info:check=1, the validation against FORMAT.md (the core's
// validate(), validate.h).
#include "cli.h"

#include <OpenImageIO/strutil.h>

#include <nlohmann/json.hpp>

#include <set>
#include <sstream>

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
};

ManifestSummary summarize_manifest(const Layer& layer)
{
    ManifestSummary s;
    try {
        const Manifest& manifest = layer.manifest();
        s.names = manifest.size();
        std::set<uint32_t> ids;
        for (const Manifest::Entry& e : manifest.entries())
            ids.insert(e.id);
        s.ids = ids.size();
    } catch (const Error&) {
        // The reason is among the layer's warnings.
    }
    return s;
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
            const std::vector<std::string> found = validate(*l);
            problems.insert(problems.end(), found.begin(), found.end());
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
