// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Header interpretation: layer discovery from cryptomatte/<key>/* metadata, rank channel
// resolution, and lookup by name. Used by File::open and Layer::from_imagebuf alike.
#include "discovery_pvt.h"
#include "exr_input_pvt.h"

#include <idmatte/error.h>
#include <idmatte/suggest.h>

#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdio>
#include <map>

namespace idmatte::pvt {

namespace {

// "cryptomatte/<key>/<field>", optionally behind the "exr/" prefix some writers add.
bool split_crypto_attribute(std::string_view attr, std::string& key, std::string& field)
{
    if (OIIO::Strutil::starts_with(attr, "exr/"))
        attr.remove_prefix(4);
    constexpr std::string_view prefix = "cryptomatte/";
    if (!OIIO::Strutil::starts_with(attr, prefix))
        return false;
    attr.remove_prefix(prefix.size());
    const size_t slash = attr.find('/');
    if (slash == std::string_view::npos || slash == 0 || slash + 1 == attr.size())
        return false;
    key = std::string(attr.substr(0, slash));
    field = std::string(attr.substr(slash + 1));
    return true;
}

// The component a channel suffix names: r/red 0, g/green 1, b/blue 2, a/alpha 3; else -1.
int component_index(std::string_view suffix)
{
    static constexpr std::string_view short_names[] = { "r", "g", "b", "a" };
    static constexpr std::string_view long_names[] = { "red", "green", "blue", "alpha" };
    for (int i = 0; i < 4; ++i)
        if (OIIO::Strutil::iequals(suffix, short_names[i])
            || OIIO::Strutil::iequals(suffix, long_names[i]))
            return i;
    return -1;
}

// If `channel` is "<layer>NN.<c>", its group NN and component; the NN is two digits exactly,
// as every writer pads it, so "CryptoObject200.R" is not rank group 00 of "CryptoObject2"'s
// neighbour "CryptoObject".
bool parse_rank_channel(std::string_view channel, std::string_view layer, int& group,
                        int& component)
{
    if (!OIIO::Strutil::starts_with(channel, layer))
        return false;
    channel.remove_prefix(layer.size());
    if (channel.size() < 4 || !isdigit((unsigned char)channel[0])
        || !isdigit((unsigned char)channel[1]) || channel[2] != '.')
        return false;
    group = (channel[0] - '0') * 10 + (channel[1] - '0');
    component = component_index(channel.substr(3));
    return component >= 0;
}

// Sets the field of a cryptomatte/<key>/<field> attribute; other fields are ignored.
void set_layer_field(LayerInfo& info, const std::string& field, std::string value)
{
    if (field == "name")
        info.name = std::move(value);
    else if (field == "hash")
        info.hash_name = std::move(value);
    else if (field == "conversion")
        info.conversion = std::move(value);
    else if (field == "manifest")
        info.inline_manifest = std::make_shared<const std::string>(std::move(value));
    else if (field == "manif_file")
        info.sidecar = std::move(value);
}

// The layers one part's cryptomatte/<key>/<field> attributes declare, by key (their rank
// channels not yet resolved). The part's attributes in `bulk` (read past OIIO: the manifests,
// which OIIO's spec does not hold) are taken as if they were in the spec; they are moved from.
std::map<std::string, LayerInfo> declared_layers(const std::string& path,
                                                 const OIIO::ImageSpec& spec, int subimage,
                                                 std::vector<BulkString>& bulk,
                                                 std::vector<std::string>& warnings)
{
    std::map<std::string, LayerInfo> by_key;
    const auto take = [&](std::string_view attr, std::string value) {
        std::string key, field;
        if (!split_crypto_attribute(attr, key, field))
            return;
        LayerInfo& info = by_key[key];
        info.key = key;
        info.subimage = subimage;
        set_layer_field(info, field, std::move(value));
    };
    for (const OIIO::ParamValue& p : spec.extra_attribs) {
        std::string key, field;
        if (!split_crypto_attribute(p.name().string(), key, field))
            continue;
        if (p.type() != OIIO::TypeString) {
            warnings.push_back(path + ": metadata " + in_quotes(p.name().string())
                               + " is not a string; ignored");
            continue;
        }
        take(p.name().string(), p.get_string());
    }
    for (BulkString& b : bulk)
        if (b.part == subimage)
            take(b.name, std::move(b.value));
    return by_key;
}

// Finds the rank channels of `info` in the part: groups NN with components r g b a hold
// ranks 2NN (r, g) and 2NN+1 (b, a), used while they are consecutive.
void resolve_rank_channels(const std::string& path, const OIIO::ImageSpec& spec, LayerInfo& info,
                           std::vector<std::string>& warnings)
{
    std::map<int, std::array<int, 4>> groups;
    for (int c = 0; c < spec.nchannels; ++c) {
        int group, component;
        if (parse_rank_channel(spec.channelnames[size_t(c)], info.name, group, component)) {
            auto it = groups.try_emplace(group, std::array<int, 4>{ -1, -1, -1, -1 }).first;
            it->second[size_t(component)] = c;
        }
    }
    for (int g = 0;; ++g) {
        auto it = groups.find(g);
        if (it == groups.end() || it->second[0] < 0 || it->second[1] < 0)
            break;
        info.ranks.push_back({ it->second[0], it->second[1] });
        if (it->second[2] >= 0 && it->second[3] >= 0)
            info.ranks.push_back({ it->second[2], it->second[3] });
        else
            break;  // an RG-only group can only be the last one
    }
    size_t available = 0;
    for (const auto& [g, c] : groups)
        available += (c[0] >= 0 && c[1] >= 0) + (c[2] >= 0 && c[3] >= 0);
    if (info.ranks.size() < available)
        warnings.push_back(path + ": layer " + in_quotes(info.name)
                           + ": rank channels are not consecutive; only the first "
                           + std::to_string(info.ranks.size()) + " ranks are used");
}

// Whether a channel is named like a rank channel (<anything>NN.<c>): for the error of a file
// whose metadata declares no layer.
bool has_rank_like_channels(const OIIO::ImageSpec& spec)
{
    for (const std::string& ch : spec.channelnames) {
        const size_t dot = ch.rfind('.');
        if (dot != std::string::npos && dot >= 2 && isdigit((unsigned char)ch[dot - 1])
            && isdigit((unsigned char)ch[dot - 2]))
            return true;
    }
    return false;
}

}  // namespace

std::vector<LayerRef> discover_layers(const std::string& path,
                                      const std::vector<OIIO::ImageSpec>& specs,
                                      const FileIdentity& identity,
                                      std::vector<std::string>& warnings,
                                      std::vector<BulkString> bulk)
{
    std::vector<LayerInfo> infos;
    bool rank_like_channels = false;
    for (int s = 0; s < int(specs.size()); ++s) {
        const OIIO::ImageSpec& spec = specs[size_t(s)];
        for (auto& [key, info] : declared_layers(path, spec, s, bulk, warnings)) {
            if (info.name.empty()) {
                warnings.push_back(path + ": metadata cryptomatte/" + key
                                   + " has no name; ignored");
                continue;
            }
            resolve_rank_channels(path, spec, info, warnings);
            infos.push_back(std::move(info));
        }
        rank_like_channels = rank_like_channels || has_rank_like_channels(spec);
    }

    // A multi-part file may repeat a layer's metadata in every part: keep the part that holds
    // its channels (the first one, if several do).
    std::vector<LayerRef> layers;
    for (LayerInfo& info : infos) {
        auto same = std::find_if(layers.begin(), layers.end(),
                                 [&](const LayerRef& l) { return l->name() == info.name; });
        if (same != layers.end()) {
            if ((*same)->depth() == 0 && !info.ranks.empty())
                *same = std::make_shared<const Layer>(path, specs[size_t(info.subimage)],
                                                      std::move(info), identity);
            continue;
        }
        layers.push_back(
            std::make_shared<const Layer>(path, specs[size_t(info.subimage)], std::move(info),
                                          identity));
    }
    if (layers.empty())
        throw Error(ErrorKind::Format, path, rank_like_channels
                              ? "no Cryptomatte layers: channels look like rank channels but no "
                                "cryptomatte/<key>/name metadata declares them"
                              : "no Cryptomatte layers (no cryptomatte/<key>/name metadata)");
    std::sort(layers.begin(), layers.end(),
              [](const LayerRef& a, const LayerRef& b) { return a->name() < b->name(); });
    return layers;
}

std::vector<LayerRef> matching_layers(const std::vector<LayerRef>& layers, std::string_view name)
{
    if (name.empty())
        return layers;
    for (const LayerRef& l : layers)
        if (l->name() == name)
            return { l };
    std::vector<LayerRef> found;
    for (const LayerRef& l : layers) {
        const std::string& n = l->name();
        if (n.size() > name.size() && OIIO::Strutil::ends_with(n, name)
            && n[n.size() - name.size() - 1] == '.')
            found.push_back(l);
    }
    return found;
}

LayerRef find_one_layer(const std::vector<LayerRef>& layers, std::string_view name,
                        const std::string& context)
{
    auto found = matching_layers(layers, name);
    if (found.size() == 1)
        return found.front();
    std::vector<std::string> all_names;
    for (const LayerRef& l : layers)
        all_names.push_back(l->name());
    const std::string all = OIIO::Strutil::join(all_names, ", ");
    if (found.empty()) {
        // A typo is likelier than a missing layer: offer the closest name (or the short
        // suffix form, which is what users type).
        std::vector<std::string> candidates = all_names;
        for (const std::string& n : all_names)
            if (const size_t dot = n.rfind('.'); dot != std::string::npos)
                candidates.push_back(n.substr(dot + 1));
        throw Error(ErrorKind::Usage, context, "no layer " + in_quotes(name) + did_you_mean(name, candidates)
                                 + " (layers: " + all + ")");
    }
    std::vector<std::string> names;
    for (const LayerRef& l : found)
        names.push_back(l->name());
    if (name.empty())
        throw Error(ErrorKind::Usage, context, "several layers; name one of: " + all);
    throw Error(ErrorKind::Usage, context, "layer " + in_quotes(name) + " is ambiguous: matches "
                            + OIIO::Strutil::join(names, ", "));
}

}  // namespace idmatte::pvt

namespace idmatte {

std::vector<std::string> rank_channel_names(std::string_view layer, int depth)
{
    static const char* const comps[4] = { "R", "G", "B", "A" };
    std::vector<std::string> out;
    for (int rank = 0; rank < depth; ++rank) {
        char group[16];
        std::snprintf(group, sizeof group, "%02d", rank / 2);
        for (int c = 0; c < 2; ++c)
            out.push_back(std::string(layer) + group + "." + comps[(rank % 2) * 2 + c]);
    }
    return out;
}

}  // namespace idmatte
