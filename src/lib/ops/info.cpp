// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The file description model (describe) and its two renderings.
#include <idmatte/error.h>
#include <idmatte/hash.h>
#include <idmatte/info.h>
#include <idmatte/validate.h>

#include <OpenImageIO/strutil.h>

#include <nlohmann/json.hpp>

#include <sstream>

namespace idmatte {

namespace {

using json = nlohmann::ordered_json;

OIIO::ROI data_roi(const OIIO::ImageSpec& s)
{
    return OIIO::ROI(s.x, s.x + s.width, s.y, s.y + s.height);
}
OIIO::ROI full_roi(const OIIO::ImageSpec& s)
{
    return OIIO::ROI(s.full_x, s.full_x + s.full_width, s.full_y, s.full_y + s.full_height);
}

json window_json(const OIIO::ROI& r)
{
    return json { { "x", r.xbegin }, { "y", r.ybegin }, { "width", r.width() },
                  { "height", r.height() } };
}

std::string window_text(const OIIO::ROI& r)
{
    return OIIO::Strutil::fmt::format("{}x{} at ({},{})", r.width(), r.height(), r.xbegin,
                                      r.ybegin);
}

// Appends key -> value to an object whose keys are known to be distinct (a manifest's sorted
// entries, a tree node's children): ordered_json's operator[] looks for the key among those
// before it, one by one, which made the JSON listing of 250,000 names take minutes.
void append_distinct(json& object, std::string key, json value)
{
    object.get_ref<json::object_t&>().emplace_back(std::move(key), std::move(value));
}

json or_null(const std::string& s) { return s.empty() ? json(nullptr) : json(s); }

void tree_text(std::ostringstream& t, const NameTree& node, int level)
{
    for (const NameTree& child : node.children) {
        t << std::string(size_t(6 + 2 * level), ' ') << one_line(child.name) << " ("
          << child.count << ")\n";
        tree_text(t, child, level + 1);
    }
}

json tree_json(const NameTree& node)
{
    json children = json::object();
    for (const NameTree& child : node.children)
        append_distinct(children, child.name, tree_json(child));
    // Not an initializer list: its elements are copied, and so every subtree once per level.
    json out = json::object();
    append_distinct(out, "path", node.path);
    append_distinct(out, "count", node.count);
    append_distinct(out, "is_name", node.is_name);
    append_distinct(out, "has_children", node.has_children);
    append_distinct(out, "entries", node.entries);
    append_distinct(out, "children", std::move(children));
    return out;
}

LayerSummary summarize(const Layer& l, const DescribeOptions& options)
{
    LayerSummary s;
    const LayerInfo& info = l.info();
    s.name = l.name();
    s.key = l.key();
    s.subimage = l.subimage();
    s.hash = info.hash_name;
    s.conversion = info.conversion;
    s.depth = l.depth();
    s.channels = l.channel_names();
    s.id_channel_type = l.id_channel_type();
    s.manifest_source = l.manifest_source();
    s.manifest_path = info.sidecar;
    try {
        const Manifest& manifest = l.manifest();
        s.manifest_names = manifest.size();
        // Distinct ids: names minus the names that share an id with another (collisions).
        size_t shared = 0;
        for (const auto& group : manifest.collisions())
            shared += group.size() - 1;
        s.manifest_ids = manifest.size() - shared;
        if (options.names)
            s.listed = manifest;
        if (options.tree)
            s.tree = name_tree(manifest, options.tree_depth);
    } catch (const Error&) {
        // The reason is among the layer's warnings.
    }
    s.data_window = l.data_window();
    s.display_window = l.display_window();
    s.warnings = l.warnings();
    return s;
}

}  // namespace

FileInfo describe(const File& file, const DescribeOptions& options)
{
    FileInfo info;
    info.path = file.path();
    for (size_t s = 0; s < file.specs().size(); ++s) {
        const OIIO::ImageSpec& spec = file.specs()[s];
        info.parts.push_back({ int(s), spec.get_string_attribute("oiio:subimagename"),
                               spec.nchannels, spec.tile_width > 0, data_roi(spec),
                               full_roi(spec) });
    }
    info.warnings = file.warnings();
    info.checked = options.check;
    info.named = options.names;
    info.treed = options.tree;
    if (options.check)
        info.problems = info.warnings;
    for (const LayerRef& l : file.layers()) {
        info.layers.push_back(summarize(*l, options));
        if (options.check) {
            const std::vector<std::string> found = validate(*l, options.nthreads);
            info.problems.insert(info.problems.end(), found.begin(), found.end());
        }
    }
    return info;
}

std::string to_text(const FileInfo& info)
{
    std::ostringstream t;
    t << info.path << ": " << info.parts.size() << " part(s), " << info.layers.size()
      << " layer(s)\n";
    for (const PartInfo& p : info.parts)
        t << "  part " << p.index << (p.name.empty() ? "" : " '" + p.name + "'") << ": data "
          << window_text(p.data_window) << ", display " << window_text(p.display_window) << ", "
          << p.nchannels << " channels, " << (p.tiled ? "tiled" : "scanline") << "\n";
    for (const LayerSummary& l : info.layers) {
        t << "  layer '" << l.name << "' (key " << l.key << ", part " << l.subimage
          << "): " << (l.hash.empty() ? "no hash" : l.hash) << ", "
          << (l.conversion.empty() ? "no conversion" : l.conversion) << ", depth " << l.depth
          << ", id channels " << l.id_channel_type << "\n";
        t << "    channels: " << OIIO::Strutil::join(l.channels, " ") << "\n";
        t << "    manifest: " << manifest_source_name(l.manifest_source);
        if (!l.manifest_path.empty())
            t << " '" << l.manifest_path << "'";
        t << ", " << l.manifest_names << " names, " << l.manifest_ids << " ids\n";
        for (const Manifest::Entry& e : l.listed.entries())
            t << "      " << id_hex(e.id) << "  " << one_line(e.name) << "\n";
        if (info.treed) {
            t << "    tree: " << l.tree.count << " names\n";
            tree_text(t, l.tree, 0);
        }
        for (const std::string& w : l.warnings)
            t << "    warning: " << w << "\n";
    }
    for (const std::string& w : info.warnings)
        t << "  warning: " << w << "\n";
    if (info.checked) {
        for (const std::string& p : info.problems)
            t << "  problem: " << p << "\n";
        t << "  check: "
          << (info.problems.empty() ? "OK" : std::to_string(info.problems.size()) + " problem(s)")
          << "\n";
    }
    return t.str();
}

std::string to_json(const FileInfo& info, int indent)
{
    json j;
    j["file"] = info.path;
    json parts = json::array();
    for (const PartInfo& p : info.parts)
        parts.push_back({ { "index", p.index }, { "name", p.name }, { "nchannels", p.nchannels },
                          { "tiled", p.tiled }, { "data_window", window_json(p.data_window) },
                          { "display_window", window_json(p.display_window) } });
    j["subimages"] = parts;
    json layers = json::array();
    for (const LayerSummary& l : info.layers) {
        json lj;
        lj["name"] = l.name;
        lj["key"] = l.key;
        lj["subimage"] = l.subimage;
        lj["hash"] = or_null(l.hash);
        lj["conversion"] = or_null(l.conversion);
        lj["depth"] = l.depth;
        lj["channels"] = l.channels;
        lj["id_channel_type"] = l.id_channel_type;
        lj["manifest"] = { { "source", manifest_source_name(l.manifest_source) },
                           { "path", or_null(l.manifest_path) },
                           { "names", l.manifest_names },
                           { "ids", l.manifest_ids } };
        if (info.named) {
            json entries = json::object();
            entries.get_ref<json::object_t&>().reserve(l.listed.size());
            for (const Manifest::Entry& e : l.listed.entries())
                append_distinct(entries, e.name, id_hex(e.id));
            lj["manifest"]["entries"] = std::move(entries);
        }
        if (info.treed)
            lj["manifest"]["tree"] = tree_json(l.tree);
        lj["data_window"] = window_json(l.data_window);
        lj["display_window"] = window_json(l.display_window);
        lj["warnings"] = l.warnings;
        layers.push_back(std::move(lj));
    }
    j["layers"] = layers;
    j["warnings"] = info.warnings;
    if (info.checked)
        j["problems"] = info.problems;
    return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace idmatte
