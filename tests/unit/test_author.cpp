// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Authoring (author.h) against truth it does not compute: the full render of a scene against
// the merge of its holdout-split renders (the sampler's samples do not depend on holdouts), and
// the over / under / drop formulas evaluated here pixel by pixel from the inputs' ranks.

#include "holdout_scene.h"
#include "test_util.h"

#include <idmatte/author.h>
#include <idmatte/beauty.h>
#include <idmatte/file.h>
#include <idmatte/matte.h>
#include <idmatte/sampler.h>

#include <OpenImageIO/imagebufalgo.h>

#include <cmath>
#include <map>

using namespace idmatte;

namespace {

// id -> coverage of one pixel, the null id left out.
std::map<uint32_t, double> pairs_at(const Layer& layer, int x, int y)
{
    std::map<uint32_t, double> m;
    for (const idtest::Rank& r : idtest::ranks_at(*layer.ranks(), x, y))
        if (r.id != 0)
            m[r.id] += r.coverage;
    return m;
}

double coverage_of(const std::map<uint32_t, double>& m, uint32_t id)
{
    const auto it = m.find(id);
    return it == m.end() ? 0.0 : it->second;
}

double sum_of(const std::map<uint32_t, double>& m)
{
    double s = 0.0;
    for (const auto& [id, c] : m)
        s += c;
    return s;
}

// The largest |difference| between the mattes of every name of `scene` in two layers.
double largest_matte_difference(const Scene& scene, const Layer& a, const Layer& b)
{
    double largest = 0.0;
    for (const SceneObject& o : scene.objects) {
        const Selection one(std::vector<uint32_t> { hash_name(o.name) });
        const OIIO::ImageBuf ma = matte(a, one), mb = matte(b, one);
        const OIIO::ImageBuf diff = OIIO::ImageBufAlgo::absdiff(ma, mb);
        largest = std::max(largest, double(OIIO::ImageBufAlgo::computePixelStats(diff).max[0]));
    }
    return largest;
}

double largest_difference(const OIIO::ImageBuf& a, const OIIO::ImageBuf& b)
{
    const auto stats = OIIO::ImageBufAlgo::computePixelStats(OIIO::ImageBufAlgo::absdiff(a, b));
    return *std::max_element(stats.max.begin(), stats.max.end());
}

// The ranks must be sorted by |coverage| and sum (null included) to 1 where there is coverage.
void expect_well_formed(const Layer& layer)
{
    const RankImage& r = *layer.ranks();
    for (int y = r.roi().ybegin; y < r.roi().yend; ++y)
        for (int x = r.roi().xbegin; x < r.roi().xend; ++x) {
            const auto p = idtest::ranks_at(r, x, y);
            double sum = 0.0;
            for (size_t k = 0; k < p.size(); ++k) {
                sum += p[k].coverage;
                if (k)
                    ASSERT_GE(std::fabs(p[k - 1].coverage), std::fabs(p[k].coverage));
            }
            if (sum != 0.0)
                ASSERT_NEAR(sum, 1.0, 1e-5) << x << "," << y;
        }
}

struct SplitRenders {
    Scene scene;
    RenderResult full, no_fg, no_bg;
};

const SplitRenders& split_renders()
{
    static const SplitRenders r = [] {
        SplitRenders s;
        s.scene = idtest::holdout_scene();
        Scene no_fg = s.scene, no_bg = s.scene;
        set_holdouts(no_fg, "fg*", "test");
        set_holdouts(no_bg, "bg*", "test");
        s.full = render(s.scene);
        s.no_fg = render(no_fg);
        s.no_bg = render(no_bg);
        return s;
    }();
    return r;
}

// A layer in a tiny file of w x h pixels (display window as large unless given).
LayerRef tiny_layer(const std::string& path, idtest::RankData ranks, const std::string& manifest,
                    int full_w = 0, bool half_ids = false)
{
    idtest::TinyLayer l;
    l.name = "CryptoObject";
    l.ranks = std::move(ranks);
    l.manifest = manifest;
    l.half_ids = half_ids;
    idtest::TinyPart part = idtest::one_layer_part(l);
    if (full_w)
        part.full_width = full_w;
    idtest::write_exr(path, part);
    return File::open(path)->layer("CryptoObject");
}

const uint32_t k_red = hash_name("red"), k_blue = hash_name("blue"), k_green = hash_name("green");
const std::string k_manifest_a = R"({"red": ")" + id_hex(k_red) + R"(", "blue": ")"
                                 + id_hex(k_blue) + R"("})";
const std::string k_manifest_b = R"({"blue": ")" + id_hex(k_blue) + R"(", "green": ")"
                                 + id_hex(k_green) + R"("})";

// A: red and blue with coverages varying per pixel, B: blue and green.
idtest::RankData ranks_a()
{
    idtest::RankData r(4, 3, 3);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 4; ++x) {
            r.set(x, y, 0, k_red, 0.1f + 0.2f * x);
            r.set(x, y, 1, k_blue, 0.05f * (y + 1));
            r.set(x, y, 2, 0u, 1.f - (0.1f + 0.2f * x) - 0.05f * (y + 1));
        }
    return r;
}
idtest::RankData ranks_b()
{
    idtest::RankData r(4, 3, 2);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 4; ++x) {
            r.set(x, y, 0, k_green, 0.6f - 0.1f * y);
            r.set(x, y, 1, k_blue, 0.4f + 0.1f * y - 0.05f * x);
        }
    return r;
}

}  // namespace

TEST(AuthorMerge, PlusOfHoldoutSplitRendersIsTheFullRender)
{
    const SplitRenders& r = split_renders();
    for (const char* name : { "CryptoObject", "CryptoMaterial", "CryptoAsset" }) {
        SCOPED_TRACE(name);
        MergeOptions plus;
        plus.mode = MergeMode::Plus;
        const LayerRef merged = merge_layers(*r.no_fg.find_layer(name), *r.no_bg.find_layer(name),
                                             plus);
        EXPECT_LE(largest_matte_difference(r.scene, *merged, *r.full.find_layer(name)), 1e-6);
        expect_well_formed(*merged);
        EXPECT_EQ(merged->spec().get_float_attribute("idmatte/merge/max_dropped_coverage", -1.f),
                  0.f);
        EXPECT_EQ(merged->manifest(), r.full.find_layer(name)->manifest());
    }
    const OIIO::ImageBuf beauty = merge_beauty(r.no_fg.beauty, r.no_bg.beauty, MergeMode::Plus);
    EXPECT_LE(largest_difference(beauty, r.full.beauty), 1e-6);
    // The split renders really are different from the full one (the test can fail).
    EXPECT_GT(largest_matte_difference(r.scene, *r.no_fg.layers[0], *r.full.layers[0]), 0.3);
}

TEST(AuthorMerge, OverIsItsFormula)
{
    const std::string dir = idtest::temp_dir();
    const LayerRef a = tiny_layer(dir + "/a.exr", ranks_a(), k_manifest_a);
    const LayerRef b = tiny_layer(dir + "/b.exr", ranks_b(), k_manifest_b);
    const LayerRef m = merge_layers(*a, *b);
    EXPECT_EQ(m->depth(), 3);  // the larger input depth
    MergeOptions deep;
    deep.depth = 5;
    const LayerRef md = merge_layers(*a, *b, deep);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 4; ++x) {
            const auto pa = pairs_at(*a, x, y), pb = pairs_at(*b, x, y), pm = pairs_at(*md, x, y);
            const double alpha = std::clamp(sum_of(pa), 0.0, 1.0);
            for (uint32_t id : { k_red, k_blue, k_green })
                EXPECT_NEAR(coverage_of(pm, id),
                            coverage_of(pa, id) + (1.0 - alpha) * coverage_of(pb, id), 1e-6);
        }
    expect_well_formed(*md);
    EXPECT_EQ(md->manifest().size(), 3u);
    EXPECT_EQ(md->manifest().find_id("green"), k_green);
}

TEST(AuthorMerge, TruncationKeepsTheLargestAndRecordsTheLoss)
{
    const std::string dir = idtest::temp_dir();
    const LayerRef a = tiny_layer(dir + "/a.exr", ranks_a(), k_manifest_a);
    const LayerRef b = tiny_layer(dir + "/b.exr", ranks_b(), k_manifest_b);
    MergeOptions one;
    one.depth = 1;
    one.mode = MergeMode::Plus;
    std::vector<std::string> warnings;
    one.warnings = &warnings;
    const LayerRef m = merge_layers(*a, *b, one);
    double largest_dropped = 0.0;
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 4; ++x) {
            std::map<uint32_t, double> sum = pairs_at(*a, x, y);
            for (const auto& [id, c] : pairs_at(*b, x, y))
                sum[id] += c;
            std::vector<std::pair<double, uint32_t>> sorted;
            for (const auto& [id, c] : sum)
                sorted.emplace_back(c, id);
            std::sort(sorted.rbegin(), sorted.rend());
            EXPECT_EQ(m->ranks()->ids(x, y)[0], sorted[0].second);
            largest_dropped = std::max(largest_dropped, sorted[1].first);
        }
    EXPECT_NEAR(m->spec().get_float_attribute("idmatte/merge/max_dropped_coverage"),
                largest_dropped, 1e-6);
    EXPECT_GT(largest_dropped, 0.4);
    EXPECT_TRUE(idtest::any_contains(warnings, "depth 1 drops coverage up to"));
}

TEST(AuthorMerge, DropRemovesExactlyTheListedIds)
{
    const std::string dir = idtest::temp_dir();
    const LayerRef a = tiny_layer(dir + "/a.exr", ranks_a(), k_manifest_a);
    const LayerRef b = tiny_layer(dir + "/b.exr", ranks_b(), k_manifest_b);
    MergeOptions drop;
    drop.drop_a = "re*";
    drop.depth = 4;
    const LayerRef m = merge_layers(*a, *b, drop);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 4; ++x) {
            auto pa = pairs_at(*a, x, y);
            pa.erase(k_red);
            const auto pb = pairs_at(*b, x, y), pm = pairs_at(*m, x, y);
            const double alpha = sum_of(pa);
            EXPECT_EQ(coverage_of(pm, k_red), 0.0);
            EXPECT_NEAR(coverage_of(pm, k_blue), coverage_of(pa, k_blue)
                                                     + (1 - alpha) * coverage_of(pb, k_blue), 1e-6);
            EXPECT_NEAR(coverage_of(pm, k_green), (1 - alpha) * coverage_of(pb, k_green), 1e-6);
        }
    expect_well_formed(*m);
}

TEST(AuthorEncrypt, PlusOfAHeldOutObjectsMatteIsTheFullRender)
{
    const SplitRenders& r = split_renders();
    Scene without = r.scene;
    set_holdouts(without, "fg3", "test");
    const RenderResult held = render(without);
    const Layer& full = *r.full.find_layer("CryptoObject");
    const OIIO::ImageBuf fg3 = matte(full, full.select("fg3"));
    EncryptOptions plus;
    plus.mode = EncryptMode::Plus;
    const LayerRef e = encrypt(*held.find_layer("CryptoObject"), "fg3", fg3, plus);
    EXPECT_LE(largest_matte_difference(r.scene, *e, full), 1e-6);
    EXPECT_EQ(e->manifest(), full.manifest());
    expect_well_formed(*e);
}

TEST(AuthorEncrypt, OverAndUnderAreTheirFormulas)
{
    const std::string dir = idtest::temp_dir();
    const LayerRef a = tiny_layer(dir + "/a.exr", ranks_a(), k_manifest_a);
    OIIO::ImageBuf roto(OIIO::ImageSpec(4, 3, 1, OIIO::TypeDesc::FLOAT));
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 4; ++x) {
            const float v = 0.25f * x + 0.1f * y;
            roto.setpixel(x, y, &v);
        }
    const uint32_t id = hash_name("roto");
    for (EncryptMode mode : { EncryptMode::Over, EncryptMode::Under }) {
        SCOPED_TRACE(encrypt_mode_name(mode));
        EncryptOptions options;
        options.mode = mode;
        options.depth = 4;
        const LayerRef e = encrypt(*a, "roto", roto, options);
        for (int y = 0; y < 3; ++y)
            for (int x = 0; x < 4; ++x) {
                const auto pa = pairs_at(*a, x, y), pe = pairs_at(*e, x, y);
                const double m = roto.getchannel(x, y, 0, 0);
                const double scale = mode == EncryptMode::Over ? 1.0 - m : 1.0;
                const double mine = mode == EncryptMode::Over ? m : std::max(0.0, m * (1 - sum_of(pa)));
                EXPECT_NEAR(coverage_of(pe, id), mine, 1e-6);
                for (uint32_t other : { k_red, k_blue })
                    EXPECT_NEAR(coverage_of(pe, other), scale * coverage_of(pa, other), 1e-6);
            }
        expect_well_formed(*e);
        EXPECT_EQ(e->manifest().find_id("roto"), id);
        // Every kernel works on it: the matte by name through the new manifest.
        EXPECT_NEAR(matte(*e, e->select("roto")).getchannel(3, 2, 0, 0),
                    coverage_of(pairs_at(*e, 3, 2), id), 1e-7);
    }
}

TEST(AuthorWrite, WrittenLayersReadBackExactly)
{
    const std::string dir = idtest::temp_dir();
    const SplitRenders& r = split_renders();
    MergeOptions plus;
    plus.mode = MergeMode::Plus;
    std::vector<LayerRef> merged;
    for (size_t i = 0; i < 3; ++i)
        merged.push_back(merge_layers(*r.no_fg.layers[i], *r.no_bg.layers[i], plus));
    const OIIO::ImageBuf beauty = merge_beauty(r.no_fg.beauty, r.no_bg.beauty, MergeMode::Plus);
    write_layers(dir + "/m.exr", merged, beauty);
    const FileRef f = File::open(dir + "/m.exr");
    ASSERT_EQ(f->layers().size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
        const LayerRef back = f->layer(merged[i]->name());
        EXPECT_TRUE(idtest::same_planes(*back->ranks(), *merged[i]->ranks()));
        EXPECT_EQ(back->manifest(), merged[i]->manifest());
        EXPECT_EQ(back->id_channel_type(), "float");
    }
    EXPECT_EQ(f->specs()[0].get_float_attribute("idmatte/merge/max_dropped_coverage", -1.f), 0.f);
    EXPECT_EQ(largest_difference(read_beauty(*f), beauty), 0.0);

    // pack: the layers of two files in one; the same name twice is refused, naming both files.
    write_layers(dir + "/object.exr", { merged[0] }, beauty);
    write_layers(dir + "/material.exr", { merged[1] });
    pack({ dir + "/object.exr", dir + "/material.exr" }, dir + "/packed.exr");
    const FileRef p = File::open(dir + "/packed.exr");
    std::vector<std::string> names = p->layer_names();
    std::sort(names.begin(), names.end());
    EXPECT_EQ(names, (std::vector<std::string> { "CryptoMaterial", "CryptoObject" }));
    EXPECT_TRUE(idtest::same_planes(*p->layer("CryptoMaterial")->ranks(), *merged[1]->ranks()));
    EXPECT_EQ(largest_difference(read_beauty(*p), beauty), 0.0);
    EXPECT_ERROR_WITH(pack({ dir + "/object.exr", dir + "/m.exr" }, dir + "/twice.exr"),
                      "two layers are named 'CryptoObject': in " + dir + "/object.exr and in "
                          + dir + "/m.exr");
    EXPECT_FALSE(std::filesystem::exists(dir + "/twice.exr"));
    EXPECT_ERROR_KIND(pack({ dir + "/object.exr" }, dir + "/object.exr"), ErrorKind::Output,
                      dir + "/object.exr");

    // Renamed, the second file's CryptoObject fits: its channels and metadata key follow the
    // new name, its pixels and manifest are the layer's.
    pack({ dir + "/object.exr", PackInput(dir + "/m.exr", { { "CryptoObject", "MergedObject" } }) },
         dir + "/renamed.exr");
    const FileRef rn = File::open(dir + "/renamed.exr");
    const LayerRef renamed = rn->layer("MergedObject");
    EXPECT_EQ(renamed->key(), layer_key("MergedObject"));
    EXPECT_EQ(renamed->channel_names().front(), "MergedObject00.R");
    EXPECT_TRUE(idtest::same_planes(*renamed->ranks(), *merged[0]->ranks()));
    EXPECT_EQ(renamed->manifest(), merged[0]->manifest());
    EXPECT_EQ(rn->layer("CryptoObject")->key(), layer_key("CryptoObject"));
    EXPECT_ERROR_WITH(pack({ PackInput(dir + "/m.exr", { { "Nothing", "X" } }) },
                           dir + "/nothing.exr"),
                      "Nothing");
}

TEST(AuthorErrors, BadInputsAreRefusedWithTheirReason)
{
    const std::string dir = idtest::temp_dir();
    const LayerRef a = tiny_layer(dir + "/a.exr", ranks_a(), k_manifest_a);
    const LayerRef wide = tiny_layer(dir + "/wide.exr", ranks_b(), k_manifest_b, 9);
    const LayerRef half = tiny_layer(dir + "/half.exr", ranks_b(), k_manifest_b, 0, true);
    EXPECT_ERROR_WITH(merge_layers(*a, *wide), dir + "/a.exr", dir + "/wide.exr",
                      "the display windows differ");
    EXPECT_ERROR_KIND(merge_layers(*a, *half), ErrorKind::Format,
                      dir + "/half.exr: layer 'CryptoObject'");
    MergeOptions zero;
    zero.depth = 0;
    EXPECT_ERROR_WITH(merge_layers(*a, *a, zero), "depth 0 must be >= 1");

    OIIO::ImageBuf small(OIIO::ImageSpec(3, 3, 1, OIIO::TypeDesc::FLOAT));
    EXPECT_ERROR_WITH(encrypt(*a, "roto", small), "the matte is 3x3",
                      "the layer's data window is 4x3");
    OIIO::ImageBuf fits(OIIO::ImageSpec(4, 3, 1, OIIO::TypeDesc::FLOAT));
    // "red" is taken: a manifest that gives red's id to another name collides with "red".
    const LayerRef taken = tiny_layer(dir + "/taken.exr", ranks_a(),
                                      R"({"rouge": ")" + id_hex(k_red) + R"("})");
    EXPECT_ERROR_WITH(encrypt(*taken, "red", fits), "name collision: 'red'", "'rouge'");
    EXPECT_ERROR_WITH(encrypt(*a, "roto", fits, { EncryptMode::Over, "Z" }), "no channel 'Z'");
    EXPECT_ERROR_WITH(parse_encrypt_mode("sideways", "--encrypt:mode"),
                      "expected over, under or plus");
    EXPECT_ERROR_WITH(write_layers(dir + "/two.exr", { a, a }), "two layers are named");
    EXPECT_FALSE(std::filesystem::exists(dir + "/two.exr"));
    EXPECT_ERROR_WITH(write_layers(dir + "/x.png", { a }), "written as EXR");
}
