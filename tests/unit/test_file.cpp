// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// File and Layer: the fixtures (layers, keys, windows, channels, manifests, and every manifest
// name's matte against a raw decode written here), and tiny EXRs built in code for every
// header variant and every kind of bad input.
#include <idmatte/file.h>

#include <idmatte/error.h>
#include <idmatte/hash.h>
#include <idmatte/matte.h>

#include "test_util.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/parallel.h>

#include <algorithm>
#include <array>
#include <map>
#include <cctype>
#include <fstream>
#include <set>

using namespace idmatte;
using namespace idtest;
using Strings = std::vector<std::string>;

namespace {

// ---------------------------------------------------------------------------------------------
// An independent decoder: channel lookup by name done here, each channel read on its own as
// float (a bit copy for float data), ids viewed as uint32.
struct Raw {
    int x = 0, y = 0, width = 0, height = 0, depth = 0;
    std::vector<uint32_t> ids;  // (y * width + x) * depth + k
    std::vector<float> cov;
    uint32_t id(int px, int py, int k) const
    {
        return ids[(size_t(py - y) * width + (px - x)) * depth + k];
    }
    float c(int px, int py, int k) const { return cov[(size_t(py - y) * width + (px - x)) * depth + k]; }
};

int comp_of(std::string s)
{
    for (char& ch : s)
        ch = char(std::tolower((unsigned char)ch));
    if (s == "r" || s == "red")
        return 0;
    if (s == "g" || s == "green")
        return 1;
    if (s == "b" || s == "blue")
        return 2;
    if (s == "a" || s == "alpha")
        return 3;
    return -1;
}

Raw raw_decode(const std::string& path, int subimage, const std::string& layer)
{
    Raw raw;
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in) << OIIO::geterror();
    if (!in)
        return raw;
    EXPECT_TRUE(in->seek_subimage(subimage, 0));
    const OIIO::ImageSpec spec = in->spec();
    raw.x = spec.x, raw.y = spec.y, raw.width = spec.width, raw.height = spec.height;
    std::map<int, std::array<int, 4>> groups;
    for (int c = 0; c < spec.nchannels; ++c) {
        const std::string& n = spec.channelnames[size_t(c)];
        if (n.size() < layer.size() + 4 || n.compare(0, layer.size(), layer) != 0)
            continue;
        const std::string rest = n.substr(layer.size());
        if (!std::isdigit((unsigned char)rest[0]) || !std::isdigit((unsigned char)rest[1])
            || rest[2] != '.')
            continue;
        const int comp = comp_of(rest.substr(3));
        if (comp < 0)
            continue;
        auto& g = groups.try_emplace(std::stoi(rest.substr(0, 2)), std::array<int, 4> { -1, -1, -1, -1 })
                      .first->second;
        g[size_t(comp)] = c;
    }
    std::vector<std::pair<int, int>> ranks;
    for (int g = 0; groups.count(g) && groups[g][0] >= 0 && groups[g][1] >= 0; ++g) {
        ranks.push_back({ groups[g][0], groups[g][1] });
        if (groups[g][2] < 0 || groups[g][3] < 0)
            break;
        ranks.push_back({ groups[g][2], groups[g][3] });
    }
    raw.depth = int(ranks.size());
    const size_t n = size_t(spec.width) * spec.height;
    raw.ids.resize(n * raw.depth);
    raw.cov.resize(n * raw.depth);
    std::vector<float> buf(n);
    for (int k = 0; k < raw.depth; ++k) {
        EXPECT_EQ(spec.channelformat(ranks[size_t(k)].first), OIIO::TypeDesc::FLOAT);
        EXPECT_TRUE(in->read_image(subimage, 0, ranks[size_t(k)].first, ranks[size_t(k)].first + 1,
                                   OIIO::TypeDesc::FLOAT, buf.data()))
            << in->geterror();
        for (size_t p = 0; p < n; ++p)
            std::memcpy(&raw.ids[p * raw.depth + k], &buf[p], 4);
        EXPECT_TRUE(in->read_image(subimage, 0, ranks[size_t(k)].second,
                                   ranks[size_t(k)].second + 1, OIIO::TypeDesc::FLOAT, buf.data()))
            << in->geterror();
        for (size_t p = 0; p < n; ++p)
            raw.cov[p * raw.depth + k] = buf[p];
    }
    return raw;
}

// The raw matte of an id set, summed in rank order.
float raw_matte(const Raw& raw, int x, int y, const std::set<uint32_t>& ids)
{
    float s = 0.f;
    for (int k = 0; k < raw.depth; ++k)
        if (ids.count(raw.id(x, y, k)))
            s += raw.c(x, y, k);
    return s;
}

bool same_xy(const OIIO::ROI& a, const OIIO::ROI& b)
{
    return a.xbegin == b.xbegin && a.xend == b.xend && a.ybegin == b.ybegin && a.yend == b.yend;
}

OIIO::ImageBuf layer_matte(const Layer& L, const Strings& entries)
{
    return matte(*L.ranks(), L.select(entries));
}

// Expect the matte of `entries` to equal the raw matte of `ids` exactly, over the data window.
size_t expect_matte_equals(const Layer& L, const Raw& raw, const Strings& entries,
                           const std::set<uint32_t>& ids, bool expect_nonzero)
{
    const OIIO::ImageBuf m = layer_matte(L, entries);
    EXPECT_EQ(m.spec().x, raw.x);
    EXPECT_EQ(m.spec().y, raw.y);
    EXPECT_EQ(m.spec().width, raw.width);
    EXPECT_EQ(m.spec().height, raw.height);
    if (m.spec().width != raw.width || m.spec().height != raw.height)
        return 0;
    const float* px = static_cast<const float*>(m.localpixels());
    size_t nonzero = 0, bad = 0;
    for (int y = raw.y; y < raw.y + raw.height; ++y)
        for (int x = raw.x; x < raw.x + raw.width; ++x) {
            const float got = px[size_t(y - raw.y) * raw.width + (x - raw.x)];
            const float want = raw_matte(raw, x, y, ids);
            if (std::memcmp(&got, &want, 4) != 0 && ++bad < 4)
                ADD_FAILURE() << L.context() << " " << format_list(entries) << " at " << x << ","
                              << y << ": " << got << " != " << want;
            nonzero += want != 0.f;
        }
    EXPECT_EQ(bad, 0u) << format_list(entries);
    if (expect_nonzero)
        EXPECT_GT(nonzero, 0u) << L.context() << ": " << format_list(entries) << " covers nothing";
    return nonzero;
}

// For every layer of a fixture: every manifest name's matte by its escaped name, and the whole
// manifest plus <0>, against the raw decode. Names are hashed here to find their pixel ids
// (independent of the manifest mapping, which the fixtures agree with).
void check_fixture_layers(const std::string& path)
{
    const FileRef f = File::open(path);
    ASSERT_FALSE(f->layers().empty());
    for (const LayerRef& L : f->layers()) {
        const Raw raw = raw_decode(path, L->subimage(), L->name());
        ASSERT_EQ(raw.depth, L->depth()) << L->context();
        // The decoded ranks are the file's ranks, in the file's order.
        const auto ranks = L->ranks();
        ASSERT_TRUE(same_xy(ranks->roi(), OIIO::ROI(raw.x, raw.x + raw.width, raw.y, raw.y + raw.height)));
        for (int y = raw.y; y < raw.y + raw.height; ++y)
            for (int x = raw.x; x < raw.x + raw.width; ++x)
                for (int k = 0; k < raw.depth; ++k) {
                    ASSERT_EQ(ranks->ids(x, y)[k], raw.id(x, y, k));
                    ASSERT_EQ(float_to_id(ranks->coverage(x, y)[k]), float_to_id(raw.c(x, y, k)));
                }
        const Manifest& m = L->manifest();
        ASSERT_FALSE(m.empty()) << L->context();
        std::set<uint32_t> in_pixels(raw.ids.begin(), raw.ids.end());
        std::set<uint32_t> all { 0u };
        Strings everything { "<0>" };
        size_t names_seen = 0;
        for (const auto& e : m.entries()) {
            EXPECT_EQ(e.id, hash_name(e.name)) << L->context() << ": " << e.name;
            names_seen += expect_matte_equals(*L, raw, { escape_name(e.name) },
                                              { hash_name(e.name) }, false) > 0;
            all.insert(e.id);
            everything.push_back(escape_name(e.name));
        }
        EXPECT_GT(names_seen, 0u) << L->context();
        std::printf("[ fixture  ] %s: layer %s: %zu names, %zu with coverage\n", path.c_str(),
                    L->name().c_str(), m.size(), names_seen);
        expect_matte_equals(*L, raw, everything, all, true);
        // And with the list as text.
        const OIIO::ImageBuf via_text = matte(*ranks, L->select(format_list(everything)));
        const OIIO::ImageBuf via_entries = layer_matte(*L, everything);
        EXPECT_EQ(std::memcmp(via_text.localpixels(), via_entries.localpixels(),
                              size_t(raw.width) * raw.height * 4),
                  0);
        // Every id in the pixels is 0 or a manifest id: the whole manifest plus <0> is the sum
        // of all coverage.
        for (uint32_t id : in_pixels)
            EXPECT_TRUE(all.count(id)) << L->context() << ": id " << id_hex(id) << " not in manifest";
    }
}

Strings names_of(const Manifest& m)
{
    Strings out;
    for (const auto& e : m.entries())
        out.push_back(e.name);
    return out;
}

TinyLayer tiny_layer(const std::string& name, int w = 4, int h = 3, int depth = 6)
{
    TinyLayer L;
    L.name = name;
    L.ranks = pattern_ranks(w, h, depth,
                            { hash_name(name + "_a"), hash_name(name + "_b"), 0u,
                              hash_name(name + "_c"), hash_name(name + "_d"), hash_name(name + "_e"),
                              hash_name(name + "_f") });
    L.manifest = Manifest(std::vector<Manifest::Entry> {
                              { name + "_a", hash_name(name + "_a") }, { name + "_b", hash_name(name + "_b") },
                              { name + "_c", hash_name(name + "_c") }, { name + "_d", hash_name(name + "_d") },
                              { name + "_e", hash_name(name + "_e") }, { name + "_f", hash_name(name + "_f") } })
                     .to_json();
    return L;
}

// The matte of `name` from a file's layer equals the analytic sum from the RankData written.
void expect_tiny_matte(const Layer& L, const RankData& r, int x0, int y0, const std::string& name,
                       uint32_t id)
{
    const OIIO::ImageBuf m = layer_matte(L, { escape_name(name) });
    ASSERT_EQ(m.spec().x, x0);
    ASSERT_EQ(m.spec().y, y0);
    ASSERT_EQ(m.spec().width, r.width);
    ASSERT_EQ(m.spec().height, r.height);
    for (int y = 0; y < r.height; ++y)
        for (int x = 0; x < r.width; ++x) {
            float want = 0.f;
            for (int k = 0; k < r.depth; ++k)
                if (r.ids[r.at(x, y, k)] == id)
                    want += r.cov[r.at(x, y, k)];
            ASSERT_EQ(m.getchannel(x0 + x, y0 + y, 0, 0), want) << name << " at " << x << "," << y;
        }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Fixtures

TEST(Fixtures, CornellBoxHeaders)
{
    for (const char* name : { "cornellBox_CryptoWildcard.0001.exr", "cornellBox_CryptoWildcard.0002.exr" }) {
        const FileRef f = File::open(psyop(name));
        EXPECT_EQ(f->layer_names(), Strings { "uCryptoWildcard" });
        const LayerRef L = f->layer("uCryptoWildcard");
        EXPECT_EQ(L->key(), "2ae4678");
        EXPECT_EQ(L->depth(), 6);
        EXPECT_EQ(L->hash(), HashKind::Murmur3);
        EXPECT_EQ(L->id_channel_type(), "float");
        EXPECT_EQ(L->data_window(), OIIO::ROI(167, 793, 0, 540));
        EXPECT_EQ(L->display_window(), OIIO::ROI(0, 960, 0, 540));
        EXPECT_EQ(L->manifest_source(), ManifestSource::Inline);
        EXPECT_EQ(L->channel_names(),
                  (Strings { "uCryptoWildcard00.R", "uCryptoWildcard00.G", "uCryptoWildcard00.B",
                             "uCryptoWildcard00.A", "uCryptoWildcard01.R", "uCryptoWildcard01.G",
                             "uCryptoWildcard01.B", "uCryptoWildcard01.A", "uCryptoWildcard02.R",
                             "uCryptoWildcard02.G", "uCryptoWildcard02.B", "uCryptoWildcard02.A" }));
        EXPECT_EQ(L->manifest().size(), 7u);
        EXPECT_TRUE(L->manifest().find_id("has_*_asterisk").has_value());
        EXPECT_TRUE(L->manifest().find_id("rect_[_top").has_value());
        const auto r = L->ranks();
        EXPECT_TRUE(same_xy(r->roi(), OIIO::ROI(167, 793, 0, 540)));
        EXPECT_TRUE(same_xy(r->display_window(), OIIO::ROI(0, 960, 0, 540)));
        // The matte covers the data window only.
        const OIIO::ImageBuf m = matte(*r, L->select("rect_[_top"));
        EXPECT_EQ(m.roi(), OIIO::ROI(167, 793, 0, 540, 0, 1, 0, 1));
        EXPECT_EQ(m.spec().full_width, 960);
        EXPECT_EQ(m.spec().full_height, 540);
    }
}

TEST(Fixtures, CornellBoxRanksAreUnsorted)
{
    // V-Ray does not sort ranks by coverage: the decoder must keep the file's order anyway.
    const std::string path = psyop("cornellBox_CryptoWildcard.0001.exr");
    const Raw raw = raw_decode(path, 0, "uCryptoWildcard");
    size_t unsorted = 0;
    for (int y = raw.y; y < raw.y + raw.height; ++y)
        for (int x = raw.x; x < raw.x + raw.width; ++x)
            for (int k = 0; k + 1 < raw.depth; ++k)
                unsorted += raw.c(x, y, k + 1) > raw.c(x, y, k);
    EXPECT_GT(unsorted, 0u);
    const auto r = File::open(path)->layer("uCryptoWildcard")->ranks();
    for (int y = raw.y; y < raw.y + raw.height; ++y)
        for (int x = raw.x; x < raw.x + raw.width; ++x)
            for (int k = 0; k < raw.depth; ++k)
                ASSERT_EQ(r->coverage(x, y)[k], raw.c(x, y, k));
}

TEST(Fixtures, CornellBoxWildcardLikeNames)
{
    const std::string path = psyop("cornellBox_CryptoWildcard.0001.exr");
    const LayerRef L = File::open(path)->layer("uCryptoWildcard");
    const Raw raw = raw_decode(path, 0, "uCryptoWildcard");
    // The escaped name selects exactly that name; the unescaped pattern `has_*_asterisk` also
    // matches `has_n_asterisk`.
    expect_matte_equals(*L, raw, { R"(has_\*_asterisk)" }, { hash_name("has_*_asterisk") }, true);
    expect_matte_equals(*L, raw, { "has_*_asterisk" },
                        { hash_name("has_*_asterisk"), hash_name("has_n_asterisk") }, true);
    // `rect_[_top` has an unclosed '[': literal, even unescaped.
    expect_matte_equals(*L, raw, { "rect_[_top" }, { hash_name("rect_[_top") }, true);
    expect_matte_equals(*L, raw, { "Rect_*" },
                        { hash_name("Rect_[]_right"), hash_name("Rect_]_left") }, true);
    expect_matte_equals(*L, raw, { "sphere_?_2" }, { hash_name("sphere_?_2") }, true);
    expect_matte_equals(*L, raw, parse_list(R"(rect_\]\[_bot, "Rect_\\[\\]_right")"),
                        { hash_name("rect_][_bot"), hash_name("Rect_[]_right") }, true);
    std::vector<std::string> unmatched;
    (void)L->select(Strings { "nothing*", "Rect_*" }, &unmatched);
    EXPECT_EQ(unmatched, Strings { "nothing*" });
}

TEST(Fixtures, CornellBoxAllNames) { check_fixture_layers(psyop("cornellBox_CryptoWildcard.0001.exr")); }
TEST(Fixtures, CornellBox2AllNames) { check_fixture_layers(psyop("cornellBox_CryptoWildcard.0002.exr")); }

TEST(Fixtures, MultichannelTiledThreeLayers)
{
    const std::string path = psyop("multichannel.exr");
    const FileRef f = File::open(path);
    EXPECT_EQ(f->layer_names(), (Strings { "crypto_asset", "crypto_material", "crypto_object" }));
    ASSERT_EQ(f->specs().size(), 1u);
    EXPECT_EQ(f->specs()[0].tile_width, 64);
    EXPECT_EQ(f->layer("crypto_asset")->key(), "28322e9");
    EXPECT_EQ(f->layer("crypto_material")->key(), "bda530a");
    EXPECT_EQ(f->layer("crypto_object")->key(), "f834d0a");
    EXPECT_EQ(f->layer("crypto_asset")->manifest().size(), 2u);
    EXPECT_EQ(names_of(f->layer("crypto_material")->manifest()),
              (Strings { "/shop/mat1/standard_surface1", "/shop/mat2/standard_surface1",
                         "/shop/mat3/standard_surface1", "/shop/mat3/standard_surface1_3" }));
    EXPECT_EQ(f->layer("crypto_object")->manifest().size(), 407u);
    for (const LayerRef& L : f->layers()) {
        EXPECT_EQ(L->depth(), 6);
        EXPECT_EQ(L->data_window(), OIIO::ROI(0, 128, 0, 128));
    }
    // With three layers, an empty name is ambiguous.
    EXPECT_ERROR_WITH(f->layer(""), path, "crypto_asset, crypto_material, crypto_object");
    EXPECT_EQ(f->find_layer(""), nullptr);
    check_fixture_layers(path);
}

TEST(Fixtures, SidecarManifest)
{
    const std::string path = psyop("sidecar_manifest.exr");
    const FileRef f = File::open(path);
    const LayerRef L = f->layer("");  // the only layer
    EXPECT_EQ(L->name(), "crypto_asset");
    EXPECT_EQ(L->manifest_source(), ManifestSource::Sidecar);
    EXPECT_EQ(std::string(manifest_source_name(ManifestSource::Sidecar)), "sidecar");
    EXPECT_EQ(L->sidecar_path(), psyop("sidecar_manifest.crypto_asset.json"));
    EXPECT_EQ(names_of(L->manifest()),
              (Strings { "default", "default_111", "default_222", "default_333", "default_444",
                         "default_555", "leftAsset", "rightAsset" }));
    EXPECT_EQ(L->channel_names()[0], "crypto_asset00.red");
    EXPECT_EQ(L->channel_names()[1], "crypto_asset00.green");
    EXPECT_EQ(L->channel_names()[2], "crypto_asset00.blue");
    EXPECT_EQ(L->channel_names()[3], "crypto_asset00.alpha");
    check_fixture_layers(path);
}

TEST(Fixtures, SpecialChars)
{
    const std::string path = psyop("special_chars.exr");
    const LayerRef L = File::open(path)->layer("special_chars");
    EXPECT_EQ(L->key(), "fbb35e3");
    EXPECT_EQ(names_of(L->manifest()),
              (Strings { "name containing a \"quote\"  ", "name, with, comma",
                         "name_containing/slash", "равнина" }));
    const Raw raw = raw_decode(path, 0, "special_chars");
    // As list text, the way a user pastes it.
    expect_matte_equals(*L, raw, parse_list(R"("name containing a \"quote\"  ")"),
                        { hash_name("name containing a \"quote\"  ") }, true);
    expect_matte_equals(*L, raw, parse_list(R"("name, with, comma", равнина)"),
                        { hash_name("name, with, comma"), hash_name("равнина") }, true);
    expect_matte_equals(*L, raw, parse_list("name_containing/slash"),
                        { hash_name("name_containing/slash") }, true);
    expect_matte_equals(*L, raw, { "???????" }, { hash_name("равнина") }, true);
    check_fixture_layers(path);
}

// ---------------------------------------------------------------------------------------------
// Layer lookup

TEST(FileLayers, LookupExactSuffixAmbiguousNone)
{
    const std::string dir = temp_dir();
    const std::string path = dir + "/two.exr";
    TinyPart part = one_layer_part(tiny_layer("a.CryptoObject"));
    part.layers.push_back(tiny_layer("b.CryptoObject"));
    part.layers.push_back(tiny_layer("ViewLayer.CryptoMaterial"));
    write_exr(path, part);
    const FileRef f = File::open(path);
    EXPECT_EQ(f->layer_names(),
              (Strings { "ViewLayer.CryptoMaterial", "a.CryptoObject", "b.CryptoObject" }));
    EXPECT_EQ(f->layer("a.CryptoObject")->name(), "a.CryptoObject");
    EXPECT_EQ(f->layer("b.CryptoObject")->name(), "b.CryptoObject");
    EXPECT_EQ(f->layer("CryptoMaterial")->name(), "ViewLayer.CryptoMaterial");
    EXPECT_EQ(f->find_layer("CryptoMaterial")->name(), "ViewLayer.CryptoMaterial");
    EXPECT_EQ(f->find_layer("CryptoObject"), nullptr);
    EXPECT_EQ(f->find_layer("Nope"), nullptr);
    EXPECT_EQ(f->find_layer("Material"), nullptr);  // a suffix must follow a '.'
    EXPECT_ERROR_WITH(f->layer("CryptoObject"), path, "'CryptoObject'", "ambiguous",
                      "a.CryptoObject", "b.CryptoObject");
    EXPECT_ERROR_WITH(f->layer("Nope"), path, "no layer 'Nope'", "a.CryptoObject",
                      "b.CryptoObject", "ViewLayer.CryptoMaterial");
    EXPECT_ERROR_WITH(f->layer("Material"), path, "no layer 'Material'");
    EXPECT_ERROR_WITH(f->layer(""), path, "several layers");
    // Each layer reads its own channels.
    const RankData& ra = part.layers[0].ranks;
    expect_tiny_matte(*f->layer("a.CryptoObject"), ra, 0, 0, "a.CryptoObject_a",
                      hash_name("a.CryptoObject_a"));
    expect_tiny_matte(*f->layer("b.CryptoObject"), part.layers[1].ranks, 0, 0, "b.CryptoObject_d",
                      hash_name("b.CryptoObject_d"));
    // A name of another layer selects nothing here.
    const OIIO::ImageBuf m = layer_matte(*f->layer("b.CryptoObject"), { "a.CryptoObject_a" });
    for (int y = 0; y < ra.height; ++y)
        for (int x = 0; x < ra.width; ++x)
            EXPECT_EQ(m.getchannel(x, y, 0, 0), 0.f);
}

TEST(FileLayers, ExrPrefixAndOpaqueKey)
{
    const std::string path = temp_dir() + "/prefix.exr";
    TinyLayer L = tiny_layer("CryptoObject");
    L.prefix = "exr/";
    L.key = "zz_not_a_hash";
    write_exr(path, one_layer_part(L));
    // OIIO keeps the attribute name as written.
    {
        auto in = OIIO::ImageInput::open(path);
        ASSERT_TRUE(in);
        ASSERT_NE(in->spec().find_attribute("exr/cryptomatte/zz_not_a_hash/name"), nullptr);
    }
    const FileRef f = File::open(path);
    ASSERT_EQ(f->layer_names(), Strings { "CryptoObject" });
    EXPECT_EQ(f->layer("CryptoObject")->key(), "zz_not_a_hash");
    EXPECT_EQ(f->layer("CryptoObject")->manifest().size(), 6u);
    expect_tiny_matte(*f->layer("CryptoObject"), L.ranks, 0, 0, "CryptoObject_c",
                      hash_name("CryptoObject_c"));
}

TEST(FileLayers, ChannelSpellings)
{
    const std::string dir = temp_dir();
    for (const std::string spelling : { "RGBA", "rgba", "red" }) {
        const std::string path = dir + "/spell_" + spelling + ".exr";
        TinyLayer L = tiny_layer("Crypto");
        L.components = spelling;
        TinyPart p = one_layer_part(L);
        p.beauty = true;
        write_exr(path, p);
        const LayerRef layer = File::open(path)->layer("Crypto");
        EXPECT_EQ(layer->depth(), 6) << spelling;
        for (const char* n : { "Crypto_a", "Crypto_b", "Crypto_f" })
            expect_tiny_matte(*layer, L.ranks, 0, 0, n, hash_name(n));
        const auto r = layer->ranks();
        for (int y = 0; y < L.ranks.height; ++y)
            for (int x = 0; x < L.ranks.width; ++x)
                for (int k = 0; k < 6; ++k) {
                    ASSERT_EQ(r->ids(x, y)[k], L.ranks.ids[L.ranks.at(x, y, k)]) << spelling;
                    ASSERT_EQ(r->coverage(x, y)[k], L.ranks.cov[L.ranks.at(x, y, k)]);
                }
    }
}

TEST(FileLayers, OddDepthLastGroupRG)
{
    const std::string path = temp_dir() + "/odd.exr";
    for (int depth : { 1, 3, 5 }) {
        TinyLayer L = tiny_layer("CryptoAsset", 5, 4, depth);
        write_exr(path, one_layer_part(L));
        const FileRef f = File::open(path);
        const LayerRef layer = f->layer("CryptoAsset");
        ASSERT_EQ(layer->depth(), depth);
        EXPECT_EQ(layer->channel_names().back(),
                  "CryptoAsset0" + std::to_string((depth - 1) / 2) + ".G");
        const auto r = layer->ranks();
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 5; ++x)
                for (int k = 0; k < depth; ++k) {
                    ASSERT_EQ(r->ids(x, y)[k], L.ranks.ids[L.ranks.at(x, y, k)]);
                    ASSERT_EQ(r->coverage(x, y)[k], L.ranks.cov[L.ranks.at(x, y, k)]);
                }
        for (const char* n : { "CryptoAsset_a", "CryptoAsset_e" })
            expect_tiny_matte(*layer, L.ranks, 0, 0, n, hash_name(n));
    }
}

TEST(FileLayers, UnsortedRanksKeptInFileOrder)
{
    const std::string path = temp_dir() + "/unsorted.exr";
    TinyLayer L = tiny_layer("CryptoObject", 2, 1, 4);
    const uint32_t a = hash_name("CryptoObject_a"), b = hash_name("CryptoObject_b");
    L.ranks.set(0, 0, 0, a, 0.1f);
    L.ranks.set(0, 0, 1, 0u, 0.2f);
    L.ranks.set(0, 0, 2, b, 0.7f);
    L.ranks.set(0, 0, 3, 0u, 0.f);
    write_exr(path, one_layer_part(L));
    const LayerRef layer = File::open(path)->layer("CryptoObject");
    const auto r = layer->ranks();
    EXPECT_EQ(r->ids(0, 0)[0], a);
    EXPECT_EQ(r->ids(0, 0)[2], b);
    EXPECT_EQ(r->coverage(0, 0)[2], 0.7f);
    EXPECT_EQ(layer_matte(*layer, { "CryptoObject_b" }).getchannel(0, 0, 0, 0), 0.7f);
    EXPECT_EQ(layer_matte(*layer, { "CryptoObject_a", "<0>" }).getchannel(0, 0, 0, 0), 0.1f + 0.2f);
    // Pick takes the highest rank, not the largest coverage.
    EXPECT_EQ(pick(*r, 0, 0, PickMode::Add).id, a);
}

TEST(FileLayers, DataWindowNotDisplayWindow)
{
    const std::string path = temp_dir() + "/window.exr";
    TinyLayer L = tiny_layer("CryptoObject", 7, 5, 4);
    TinyPart p = one_layer_part(L, 13, 21);
    p.full_x = 0, p.full_y = 0, p.full_width = 40, p.full_height = 30;
    write_exr(path, p);
    const LayerRef layer = File::open(path)->layer("CryptoObject");
    EXPECT_EQ(layer->data_window(), OIIO::ROI(13, 20, 21, 26));
    EXPECT_EQ(layer->display_window(), OIIO::ROI(0, 40, 0, 30));
    expect_tiny_matte(*layer, L.ranks, 13, 21, "CryptoObject_b", hash_name("CryptoObject_b"));
    const OIIO::ImageBuf m = layer_matte(*layer, { "CryptoObject_b" });
    EXPECT_EQ(m.spec().full_width, 40);
    EXPECT_EQ(m.spec().full_height, 30);
    // A data window outside the display window (negative origin) works too.
    TinyPart q = one_layer_part(L, -3, -2);
    q.full_x = 0, q.full_y = 0, q.full_width = 10, q.full_height = 10;
    write_exr(path, q);
    const LayerRef neg = File::open(path)->layer("CryptoObject");
    EXPECT_EQ(neg->data_window(), OIIO::ROI(-3, 4, -2, 3));
    expect_tiny_matte(*neg, L.ranks, -3, -2, "CryptoObject_c", hash_name("CryptoObject_c"));
}

TEST(FileLayers, TiledFile)
{
    const std::string path = temp_dir() + "/tiled.exr";
    TinyLayer L = tiny_layer("CryptoObject", 37, 21, 6);
    TinyPart p = one_layer_part(L, 5, 3);
    p.tile = 16;
    write_exr(path, p);
    const FileRef f = File::open(path);
    EXPECT_EQ(f->specs()[0].tile_width, 16);
    expect_tiny_matte(*f->layer("CryptoObject"), L.ranks, 5, 3, "CryptoObject_e",
                      hash_name("CryptoObject_e"));
}

TEST(FileLayers, MultiPart)
{
    const std::string path = temp_dir() + "/multipart.exr";
    TinyPart p0 = one_layer_part(tiny_layer("CryptoObject", 6, 4, 6));
    p0.part_name = "objects";
    p0.beauty = true;
    TinyPart p1 = one_layer_part(tiny_layer("CryptoMaterial", 3, 5, 3), 2, 1);
    p1.full_width = 6, p1.full_height = 4;  // EXR parts share one display window
    p1.part_name = "materials";
    write_exr(path, { p0, p1 });
    const FileRef f = File::open(path);
    ASSERT_EQ(f->specs().size(), 2u);
    EXPECT_EQ(f->layer_names(), (Strings { "CryptoMaterial", "CryptoObject" }));
    EXPECT_EQ(f->layer("CryptoObject")->subimage(), 0);
    EXPECT_EQ(f->layer("CryptoMaterial")->subimage(), 1);
    EXPECT_EQ(f->layer("CryptoMaterial")->depth(), 3);
    EXPECT_EQ(f->layer("CryptoMaterial")->data_window(), OIIO::ROI(2, 5, 1, 6));
    expect_tiny_matte(*f->layer("CryptoObject"), p0.layers[0].ranks, 0, 0, "CryptoObject_d",
                      hash_name("CryptoObject_d"));
    expect_tiny_matte(*f->layer("CryptoMaterial"), p1.layers[0].ranks, 2, 1, "CryptoMaterial_b",
                      hash_name("CryptoMaterial_b"));
}

TEST(FileLayers, MultiPartMetadataRepeatedInEveryPart)
{
    // Some writers copy every layer's metadata into every part: the layer lives in the part
    // that has its channels.
    const std::string path = temp_dir() + "/repeated.exr";
    TinyLayer obj = tiny_layer("CryptoObject", 4, 4, 4);
    TinyLayer mat = tiny_layer("CryptoMaterial", 4, 4, 4);
    TinyPart p0 = one_layer_part(obj);
    p0.part_name = "a";
    TinyLayer mat_meta_only = mat;
    mat_meta_only.ranks = RankData(4, 4, 0);
    p0.layers.push_back(mat_meta_only);
    TinyPart p1 = one_layer_part(mat);
    p1.part_name = "b";
    TinyLayer obj_meta_only = obj;
    obj_meta_only.ranks = RankData(4, 4, 0);
    p1.layers.insert(p1.layers.begin(), obj_meta_only);
    write_exr(path, { p0, p1 });
    const FileRef f = File::open(path);
    EXPECT_EQ(f->layer_names(), (Strings { "CryptoMaterial", "CryptoObject" }));
    EXPECT_EQ(f->layer("CryptoObject")->subimage(), 0);
    EXPECT_EQ(f->layer("CryptoMaterial")->subimage(), 1);
    expect_tiny_matte(*f->layer("CryptoMaterial"), mat.ranks, 0, 0, "CryptoMaterial_a",
                      hash_name("CryptoMaterial_a"));
    expect_tiny_matte(*f->layer("CryptoObject"), obj.ranks, 0, 0, "CryptoObject_c",
                      hash_name("CryptoObject_c"));
}

// ---------------------------------------------------------------------------------------------
// Refused and broken layers

TEST(FileErrors, HalfIdsRefused)
{
    const std::string path = temp_dir() + "/half.exr";
    TinyLayer L = tiny_layer("CryptoObject");
    L.half_ids = true;
    write_exr(path, one_layer_part(L));
    const FileRef f = File::open(path);
    const LayerRef layer = f->layer("CryptoObject");
    EXPECT_EQ(layer->id_channel_type(), "half");
    EXPECT_ERROR_WITH(layer->ranks(), path, "CryptoObject", "half");
    EXPECT_ERROR_WITH(layer->check_decodable(), path, "half");
    EXPECT_ERROR_WITH((void)layer->select(Strings { "CryptoObject_a" }), "half");
    EXPECT_TRUE(any_contains(layer->warnings(), "half"));
}

TEST(FileErrors, UnknownHashAndConversion)
{
    const std::string dir = temp_dir();
    TinyLayer L = tiny_layer("CryptoObject");
    L.hash = "SHA1";
    write_exr(dir + "/hash.exr", one_layer_part(L));
    EXPECT_ERROR_WITH(File::open(dir + "/hash.exr")->layer("CryptoObject")->ranks(), "hash.exr",
                      "CryptoObject", "SHA1");
    L.hash = "MurmurHash3_32";
    L.conversion = "uint32_to_half";
    write_exr(dir + "/conv.exr", one_layer_part(L));
    EXPECT_ERROR_WITH(File::open(dir + "/conv.exr")->layer("CryptoObject")->ranks(), "conv.exr",
                      "uint32_to_half");
}

TEST(FileErrors, MissingHashAssumesMurmur)
{
    const std::string path = temp_dir() + "/nohash.exr";
    TinyLayer L = tiny_layer("CryptoObject");
    L.hash.clear();
    write_exr(path, one_layer_part(L));
    const LayerRef layer = File::open(path)->layer("CryptoObject");
    EXPECT_EQ(layer->hash(), HashKind::Murmur3);
    EXPECT_TRUE(any_contains(layer->warnings(), "no hash metadata"));
    expect_tiny_matte(*layer, L.ranks, 0, 0, "CryptoObject_a", hash_name("CryptoObject_a"));
}

TEST(FileErrors, Djb2Layer)
{
    const std::string path = temp_dir() + "/djb2.exr";
    TinyLayer L;
    L.name = "CryptoObject";
    L.hash = "DJB2";
    const uint32_t a = hash_name("left", HashKind::DJB2), b = hash_name("right", HashKind::DJB2);
    L.ranks = pattern_ranks(4, 4, 2, { a, b, 0u });
    write_exr(path, one_layer_part(L));  // no manifest at all
    const LayerRef layer = File::open(path)->layer("CryptoObject");
    EXPECT_EQ(layer->hash(), HashKind::DJB2);
    EXPECT_EQ(layer->manifest_source(), ManifestSource::None);
    expect_tiny_matte(*layer, L.ranks, 0, 0, "left", a);
    expect_tiny_matte(*layer, L.ranks, 0, 0, "right", b);
}

TEST(FileErrors, DeclaredWithoutChannels)
{
    const std::string path = temp_dir() + "/nochan.exr";
    TinyLayer L = tiny_layer("CryptoObject");
    TinyLayer ghost = tiny_layer("CryptoGhost");
    ghost.ranks = RankData(4, 3, 0);
    TinyPart p = one_layer_part(L);
    p.layers.push_back(ghost);
    write_exr(path, p);
    const FileRef f = File::open(path);
    const LayerRef g = f->layer("CryptoGhost");
    EXPECT_EQ(g->depth(), 0);
    EXPECT_ERROR_WITH(g->ranks(), path, "CryptoGhost", "no channels");
    // The other layer is unaffected.
    expect_tiny_matte(*f->layer("CryptoObject"), L.ranks, 0, 0, "CryptoObject_a",
                      hash_name("CryptoObject_a"));
}

TEST(FileErrors, NoCryptoMetadata)
{
    const std::string dir = temp_dir();
    // A plain RGBA image.
    {
        OIIO::ImageBuf buf(OIIO::ImageSpec(4, 4, 4, OIIO::TypeDesc::HALF));
        ASSERT_TRUE(buf.write(dir + "/plain.exr"));
    }
    EXPECT_ERROR_WITH(File::open(dir + "/plain.exr"), dir + "/plain.exr", "no Cryptomatte layers");
    // Rank channels without metadata.
    TinyLayer L = tiny_layer("CryptoObject");
    L.declare = false;
    write_exr(dir + "/undeclared.exr", one_layer_part(L));
    EXPECT_ERROR_WITH(File::open(dir + "/undeclared.exr"), dir + "/undeclared.exr",
                      "no Cryptomatte layers", "rank channels");
}

TEST(FileErrors, UnreadableFiles)
{
    const std::string dir = temp_dir();
    EXPECT_ERROR_WITH(File::open(dir + "/missing.exr"), dir + "/missing.exr", "no such file");
    EXPECT_ERROR_WITH(File::open(dir), dir, "directory");
    write_text(dir + "/text.exr", "this is not an image\n");
    EXPECT_ERROR_WITH(File::open(dir + "/text.exr"), dir + "/text.exr");
    write_text(dir + "/empty.exr", "");
    EXPECT_ERROR_WITH(File::open(dir + "/empty.exr"), dir + "/empty.exr");
}

TEST(FileErrors, TruncatedExr)
{
    const std::string dir = temp_dir();
    TinyLayer L = tiny_layer("CryptoObject", 64, 64, 6);
    write_exr(dir + "/full.exr", one_layer_part(L));
    std::ifstream in(dir + "/full.exr", std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_GT(bytes.size(), 2000u);
    for (size_t keep : { size_t(40), bytes.size() / 2, bytes.size() - 16 }) {
        const std::string path = dir + "/cut" + std::to_string(keep) + ".exr";
        write_text(path, bytes.substr(0, keep));
        // Either the header is unreadable, or the pixels are: both name the file.
        EXPECT_ERROR_WITH(
            {
                const FileRef f = File::open(path);
                (void)f->layer("CryptoObject")->ranks();
            },
            path);
    }
}

// ---------------------------------------------------------------------------------------------
// Manifests in files

TEST(FileManifest, MissingManifestStillExtractsByName)
{
    const std::string path = temp_dir() + "/nomanifest.exr";
    TinyLayer L = tiny_layer("CryptoObject");
    L.manifest.clear();
    write_exr(path, one_layer_part(L));
    const LayerRef layer = File::open(path)->layer("CryptoObject");
    EXPECT_EQ(layer->manifest_source(), ManifestSource::None);
    EXPECT_TRUE(layer->manifest().empty());
    expect_tiny_matte(*layer, L.ranks, 0, 0, "CryptoObject_b", hash_name("CryptoObject_b"));
    // Wildcards need names: they match nothing, and say so.
    Strings unmatched;
    EXPECT_TRUE(layer->select(Strings { "CryptoObject_*" }, &unmatched).empty());
    EXPECT_EQ(unmatched, Strings { "CryptoObject_*" });
}

TEST(FileManifest, BlenderInvalidInlineManifest)
{
    const std::string path = temp_dir() + "/blender.exr";
    const std::string q = "say \"hi\"", t = "tab\there";
    TinyLayer L;
    L.name = "ViewLayer.CryptoObject";
    L.ranks = pattern_ranks(5, 5, 4, { hash_name(q), hash_name(t), 0u, hash_name("x") });
    // Raw ids without the exponent fix would look the same here (these need none); names raw.
    L.manifest = "{\"" + q + "\":\"" + id_hex(hash_name(q)) + "\",\"" + t + "\":\""
                 + id_hex(hash_name(t)) + "\",\"x\":\"" + id_hex(hash_name("x")) + "\"}";
    write_exr(path, one_layer_part(L));
    const LayerRef layer = File::open(path)->layer("CryptoObject");
    EXPECT_EQ(names_of(layer->manifest()), (Strings { q, t, "x" }));
    EXPECT_TRUE(any_contains(layer->warnings(), "not valid JSON"));
    EXPECT_TRUE(any_contains(layer->warnings(), path));
    expect_tiny_matte(*layer, L.ranks, 0, 0, q, hash_name(q));
    expect_tiny_matte(*layer, L.ranks, 0, 0, t, hash_name(t));
    // And by wildcard, which needs the recovered names.
    const OIIO::ImageBuf m = layer_matte(*layer, { "say*" });
    const OIIO::ImageBuf e = layer_matte(*layer, { escape_name(q) });
    EXPECT_EQ(std::memcmp(m.localpixels(), e.localpixels(), 25 * 4), 0);
}

TEST(FileManifest, UnfixedManifestIdsGetTheFix)
{
    const std::string path = temp_dir() + "/unfixed.exr";
    const std::string name = "flowerA.flowerA_petal11.:778";  // raw 000586a5, fixed 008586a5
    TinyLayer L;
    L.name = "CryptoObject";
    L.ranks = pattern_ranks(3, 3, 2, { hash_name(name), 0u, hash_name("other") });
    L.manifest = "{\"" + name + "\":\"000586a5\",\"other\":\"" + id_hex(hash_name("other")) + "\"}";
    write_exr(path, one_layer_part(L));
    const LayerRef layer = File::open(path)->layer("CryptoObject");
    EXPECT_EQ(layer->manifest().find_id(name), 0x008586a5u);
    expect_tiny_matte(*layer, L.ranks, 0, 0, name, 0x008586a5u);
    // By wildcard (manifest id) as well as by name (hash): the same pixels.
    const OIIO::ImageBuf w = layer_matte(*layer, { "flowerA*" });
    const OIIO::ImageBuf n = layer_matte(*layer, { name });
    EXPECT_EQ(std::memcmp(w.localpixels(), n.localpixels(), 9 * 4), 0);
    EXPECT_GT(w.getchannel(0, 0, 0, 0) + w.getchannel(1, 0, 0, 0) + w.getchannel(2, 0, 0, 0), 0.f);
}

TEST(FileManifest, ManifestIdWinsOverHash)
{
    // A writer storing ids made another way: the manifest maps the name to the pixel id.
    const std::string path = temp_dir() + "/custom.exr";
    TinyLayer L;
    L.name = "CryptoObject";
    const uint32_t custom = 0x3f812345u;
    L.ranks = pattern_ranks(3, 2, 2, { custom, 0u });
    L.manifest = R"({"custom":"3f812345"})";
    write_exr(path, one_layer_part(L));
    expect_tiny_matte(*File::open(path)->layer("CryptoObject"), L.ranks, 0, 0, "custom", custom);
}

TEST(FileManifest, SidecarRules)
{
    const std::string dir = temp_dir();
    fs::create_directories(dir + "/sub");
    fs::create_directories(dir + "/outside");
    const std::string good = R"({"CryptoObject_a":")" + id_hex(hash_name("CryptoObject_a")) + "\"}";
    write_text(dir + "/m.json", good);
    write_text(dir + "/sub/m.json", good);
    write_text(dir + "/outside/secret.json", R"({"secret":"13851a76"})");
    fs::create_directories(dir + "/in");
    std::error_code ec;
    fs::create_symlink(dir + "/outside/secret.json", dir + "/in/link.json", ec);
    ASSERT_FALSE(ec) << ec.message();
    fs::create_directory_symlink(dir + "/outside", dir + "/in/linkdir", ec);
    ASSERT_FALSE(ec) << ec.message();

    struct Case { std::string folder, sidecar, expect; };
    const std::vector<Case> refused = {
        { "", "../m.json", "'..'" },
        { "sub", "../m.json", "'..'" },
        { "sub", "x/../../m.json", "'..'" },
        { "", "/etc/passwd.json", "absolute" },
        { "", dir + "/m.json", "absolute" },
        { "", "./m.json", "./" },
        { "", "sub/./m.json", "./" },
        { "", "sub\\m.json", "backslash" },
        { "", "m.txt", ".json" },
        { "", "m.json.bak", ".json" },
        { "", "m", ".json" },
        { "in", "link.json", "outside" },
        { "in", "linkdir/secret.json", "outside" },
    };
    int n = 0;
    for (const Case& c : refused) {
        const std::string folder = c.folder.empty() ? dir : dir + "/" + c.folder;
        const std::string path = folder + "/refused" + std::to_string(n++) + ".exr";
        TinyLayer L = tiny_layer("CryptoObject");
        L.manifest.clear();
        L.sidecar = c.sidecar;
        write_exr(path, one_layer_part(L));
        const LayerRef layer = File::open(path)->layer("CryptoObject");
        EXPECT_EQ(layer->manifest_source(), ManifestSource::Sidecar);
        EXPECT_ERROR_WITH((void)layer->manifest(), path, "CryptoObject", "sidecar", c.sidecar,
                          "refused", c.expect);
        EXPECT_TRUE(any_contains(layer->warnings(), "refused")) << c.sidecar;
    }
    // Accepted: a plain name, and a subfolder.
    for (const std::string& ok : { std::string("m.json"), std::string("sub/m.json") }) {
        const std::string path = dir + "/ok" + std::to_string(n++) + ".exr";
        TinyLayer L = tiny_layer("CryptoObject");
        L.manifest.clear();
        L.sidecar = ok;
        write_exr(path, one_layer_part(L));
        const LayerRef layer = File::open(path)->layer("CryptoObject");
        EXPECT_EQ(names_of(layer->manifest()), Strings { "CryptoObject_a" }) << ok;
        EXPECT_EQ(layer->sidecar_path(), dir + "/" + ok);
    }
}

TEST(FileManifest, SidecarWinsOverInline)
{
    const std::string dir = temp_dir();
    write_text(dir + "/side.json", R"({"from_sidecar":"13851a76"})");
    TinyLayer L = tiny_layer("CryptoObject");
    L.manifest = R"({"from_inline":"d9682f08"})";
    L.sidecar = "side.json";
    write_exr(dir + "/both.exr", one_layer_part(L));
    const LayerRef layer = File::open(dir + "/both.exr")->layer("CryptoObject");
    EXPECT_EQ(layer->manifest_source(), ManifestSource::Sidecar);
    EXPECT_EQ(names_of(layer->manifest()), Strings { "from_sidecar" });
}

TEST(FileManifest, MissingSidecarWarnsAndStillExtracts)
{
    const std::string path = temp_dir() + "/nosidecar.exr";
    TinyLayer L = tiny_layer("CryptoObject");
    L.manifest.clear();
    L.sidecar = "absent.json";
    write_exr(path, one_layer_part(L));
    const LayerRef layer = File::open(path)->layer("CryptoObject");
    EXPECT_TRUE(layer->manifest().empty());
    EXPECT_TRUE(any_contains(layer->warnings(), "absent.json"));
    expect_tiny_matte(*layer, L.ranks, 0, 0, "CryptoObject_d", hash_name("CryptoObject_d"));
}

TEST(FileManifest, BrokenManifestWarnsAndStillExtracts)
{
    const std::string path = temp_dir() + "/broken.exr";
    TinyLayer L = tiny_layer("CryptoObject");
    L.manifest = "{{{{ not json";
    write_exr(path, one_layer_part(L));
    const LayerRef layer = File::open(path)->layer("CryptoObject");
    EXPECT_TRUE(layer->manifest().empty());
    EXPECT_TRUE(any_contains(layer->warnings(), "not valid JSON"));
    expect_tiny_matte(*layer, L.ranks, 0, 0, "CryptoObject_d", hash_name("CryptoObject_d"));
}

TEST(FileManifest, CollisionsWarned)
{
    const std::string path = temp_dir() + "/collide.exr";
    TinyLayer L = tiny_layer("CryptoObject");
    L.manifest = R"({"flowerA.flowerA_stem.:2841":"4fda530c","plant.smallLeaf2.:133":"4fda530c"})";
    write_exr(path, one_layer_part(L));
    const LayerRef layer = File::open(path)->layer("CryptoObject");
    EXPECT_TRUE(any_contains(layer->warnings(), "collision"));
    EXPECT_TRUE(any_contains(layer->warnings(), "flowerA.flowerA_stem.:2841"));
}

TEST(FileLayers, SharedAcrossThreads)
{
    // A Layer is shared: concurrent first uses of ranks() and manifest() give one result.
    const std::string path = temp_dir() + "/shared.exr";
    TinyLayer L = tiny_layer("CryptoObject", 40, 30, 6);
    write_exr(path, one_layer_part(L));
    const LayerRef layer = File::open(path)->layer("CryptoObject");
    std::vector<std::shared_ptr<const RankImage>> got(8);
    std::vector<size_t> sizes(8);
    OIIO::parallel_for(int64_t(0), int64_t(8), [&](int64_t i) {
        got[size_t(i)] = layer->ranks();
        sizes[size_t(i)] = layer->manifest().size();
    });
    for (size_t i = 0; i < 8; ++i) {
        EXPECT_EQ(got[i], got[0]);
        EXPECT_EQ(sizes[i], 6u);
    }
}
