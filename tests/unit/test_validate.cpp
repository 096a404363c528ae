// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// validate and validate_pixels: one tiny file or RankImage per rule of FORMAT.md, each
// breaking exactly that rule, and the whole message asserted (count and first example).
#include <idmatte/validate.h>

#include <idmatte/file.h>
#include <idmatte/hash.h>

#include "test_util.h"

#include <cmath>
#include <filesystem>
#include <limits>

using namespace idmatte;
using namespace idtest;
using Strings = std::vector<std::string>;

namespace {

const uint32_t kA = hash_name("a");
const uint32_t kB = hash_name("b");

std::string manifest_json(const std::vector<std::pair<std::string, uint32_t>>& entries)
{
    std::string j = "{";
    for (const auto& [name, id] : entries)
        j += (j.size() > 1 ? "," : "") + ("\"" + name + "\":\"" + id_hex(id) + "\"");
    return j + "}";
}

// A sound 3x2 layer of depth 2: a over b everywhere, with a manifest naming both.
TinyLayer sound_layer()
{
    TinyLayer L;
    L.name = "CryptoObject";
    L.ranks = RankData(3, 2, 2);
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 3; ++x) {
            L.ranks.set(x, y, 0, kA, 0.75f);
            L.ranks.set(x, y, 1, kB, 0.25f);
        }
    L.manifest = manifest_json({ { "a", kA }, { "b", kB } });
    return L;
}

// Write `layer` to a file of the running test and validate its only layer.
Strings validate_file(const TinyLayer& layer, std::string* context = nullptr, int nthreads = 0)
{
    const std::string path = temp_dir() + "/v.exr";
    write_exr(path, one_layer_part(layer));
    FileRef file = File::open(path);
    LayerRef l = file->layer("");
    if (context)
        *context = l->context();
    return validate(*l, nthreads);
}

// The samples of w x h pixels of depth 2, every pixel a over b.
std::vector<idtest::Rank> sound_samples(int w, int h)
{
    std::vector<idtest::Rank> s;
    for (int i = 0; i < w * h; ++i) {
        s.push_back({ kA, 0.75f });
        s.push_back({ kB, 0.25f });
    }
    return s;
}

const Manifest kManifest({ { "a", kA }, { "b", kB } });

}  // namespace

TEST(Validate, SoundLayerHasNoProblems)
{
    EXPECT_EQ(validate_file(sound_layer()), Strings {});
}

TEST(Validate, HeaderRules)
{
    std::string ctx;
    Strings got;
    TinyLayer L = sound_layer();
    L.conversion.clear();
    got = validate_file(L, &ctx);  // sets ctx
    EXPECT_EQ(got,
              Strings { ctx + ": no conversion metadata (expected uint32_to_float32)" });

    L = sound_layer();
    L.manifest.clear();
    got = validate_file(L, &ctx);  // sets ctx
    EXPECT_EQ(got, Strings { ctx + ": no manifest (ids cannot be shown as names)" });
}

TEST(Validate, InlineAndSidecarManifests)
{
    TinyLayer L = sound_layer();
    L.sidecar = "v.json";
    const std::string dir = temp_dir();
    write_text(dir + "/v.json", L.manifest);
    write_exr(dir + "/v.exr", one_layer_part(L));
    LayerRef l = File::open(dir + "/v.exr")->layer("");
    EXPECT_EQ(validate(*l), Strings { l->context()
                                      + ": both an inline manifest and a sidecar (the sidecar wins)" });
}

TEST(Validate, ManifestIdsThatAreNotTheHashOfTheirName)
{
    std::string ctx;
    Strings got;
    TinyLayer L = sound_layer();
    // "b" is listed with x's id, and "c" with b's: two wrong entries, "b" first in name order.
    const uint32_t kX = hash_name("x");
    L.manifest = manifest_json({ { "a", kA }, { "b", kX }, { "c", kB } });
    got = validate_file(L, &ctx);  // sets ctx
    EXPECT_EQ(got,
              Strings { ctx + ": 2 manifest ids are not the hash of their name (e.g. 'b' is "
                        + id_hex(kX) + " but hashes to " + id_hex(kB) + ")" });
}

TEST(Validate, HeaderWarningsComeFirst)
{
    // A half id channel cannot be decoded: File::open warns, and validate reports the warning
    // (and nothing about the pixels, which it cannot read).
    TinyLayer L = sound_layer();
    L.half_ids = true;
    const std::string path = temp_dir() + "/v.exr";
    write_exr(path, one_layer_part(L));
    LayerRef l = File::open(path)->layer("");
    ASSERT_FALSE(l->warnings().empty());
    EXPECT_EQ(validate(*l), l->warnings());
}

TEST(Validate, UnreadablePixels)
{
    // A file cut short after its header: the layer is declared and decodable, its pixels are not.
    TinyLayer L = sound_layer();
    L.ranks = RankData(64, 64, 2);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)
            L.ranks.set(x, y, 0, kA, 1.f);
    const std::string path = temp_dir() + "/v.exr";
    write_exr(path, one_layer_part(L));
    std::filesystem::resize_file(path, std::filesystem::file_size(path) / 2);
    LayerRef l = File::open(path)->layer("");
    const Strings problems = validate(*l);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_TRUE(contains(problems[0], "cannot read")) << problems[0];
    EXPECT_TRUE(contains(problems[0], path)) << problems[0];
}

TEST(Validate, InvalidIds)
{
    std::string ctx;
    Strings got;
    TinyLayer L = sound_layer();
    L.ranks.set(1, 0, 1, 0x00000005u, 0.25f);  // exponent 0: a denormal, never a hash
    L.ranks.set(2, 1, 0, 0x7f800000u, 0.75f);  // exponent 255: infinity
    L.manifest.clear();                        // so that only this rule (and "no manifest") fires
    got = validate_file(L, &ctx);  // sets ctx
    EXPECT_EQ(got,
              (Strings { ctx + ": no manifest (ids cannot be shown as names)",
                         ctx + ": 2 id samples are not valid ids (float exponent 0 or 255) (e.g. "
                             "00000005 at (1,0))" }));
}

TEST(Validate, DuplicateIdsInAPixel)
{
    std::string ctx;
    Strings got;
    TinyLayer L = sound_layer();
    L.ranks.set(2, 0, 1, kA, 0.25f);
    L.ranks.set(0, 1, 1, kA, 0.25f);
    got = validate_file(L, &ctx);  // sets ctx
    EXPECT_EQ(got,
              Strings { ctx + ": 2 pixels hold the same id in two ranks (e.g. " + id_hex(kA)
                        + " at (2,0))" });
}

TEST(Validate, NonFiniteCoverage)
{
    std::string ctx;
    Strings got;
    TinyLayer L = sound_layer();
    L.ranks.set(1, 1, 0, kA, std::numeric_limits<float>::quiet_NaN());
    L.ranks.set(2, 1, 1, kB, std::numeric_limits<float>::infinity());
    got = validate_file(L, &ctx);  // sets ctx
    EXPECT_EQ(got,
              Strings { ctx + ": 2 coverage samples are NaN or infinite (e.g. (1,1))" });
}

TEST(Validate, IdsMissingFromTheManifest)
{
    std::string ctx;
    Strings got;
    const uint32_t kC = hash_name("c"), kD = hash_name("d");
    TinyLayer L = sound_layer();
    L.ranks.set(1, 0, 1, kC, 0.25f);
    L.ranks.set(2, 0, 1, kC, 0.25f);  // the same id again: counted once
    L.ranks.set(0, 1, 1, kD, 0.25f);
    L.ranks.set(1, 1, 1, hash_name("e"), 0.f);  // no coverage: not a problem
    got = validate_file(L, &ctx);  // sets ctx
    EXPECT_EQ(got,
              Strings { ctx + ": 2 ids in the pixels have no manifest name (e.g. " + id_hex(kC)
                        + " at (1,0))" });
}

TEST(ValidatePixels, CountsAndFirstExamplesDoNotDependOnThreads)
{
    // Tall enough for many bands, with problems in all of them: the counts must add up over
    // the bands and the examples be the first in scanline order.
    const int w = 7, h = 300;
    std::vector<idtest::Rank> s = sound_samples(w, h);
    auto at = [&](int x, int y, int k) -> idtest::Rank& { return s[(size_t(y) * w + x) * 2 + k]; };
    for (int y = 3; y < h; y += 11) {
        at(6, y, 1) = { kA, 0.25f };                                         // duplicate
        at(5, y, 0).coverage = std::nanf("");                                // NaN
        at(4, y, 1) = { hash_name("n" + std::to_string(y % 13)), 0.5f };     // 13 unlisted ids
    }
    const RankImage ranks = idtest::ranks_from(OIIO::ROI(10, 10 + w, 20, 20 + h), OIIO::ROI(0, 40, 0, 400), 2, s);
    const Strings one = validate_pixels(ranks, kManifest, "ctx", {}, 1);
    EXPECT_EQ(one, validate_pixels(ranks, kManifest, "ctx", {}, 4));
    EXPECT_EQ(one, validate_pixels(ranks, kManifest, "ctx", {}, 0));
    ASSERT_EQ(one.size(), 3u);
    const int n = (h - 3 + 10) / 11;
    EXPECT_EQ(one[0], "ctx: " + std::to_string(n) + " pixels hold the same id in two ranks (e.g. "
                          + id_hex(kA) + " at (16,23))");
    EXPECT_EQ(one[1], "ctx: " + std::to_string(n)
                          + " coverage samples are NaN or infinite (e.g. (15,23))");
    EXPECT_EQ(one[2], "ctx: 13 ids in the pixels have no manifest name (e.g. "
                          + id_hex(hash_name("n3")) + " at (14,23))");
}

TEST(ValidatePixels, RoiAndEmptyManifest)
{
    std::vector<idtest::Rank> s = sound_samples(4, 4);
    s[(size_t(3) * 4 + 3) * 2].coverage = std::nanf("");  // pixel (3,3)
    const RankImage ranks = idtest::ranks_from(OIIO::ROI(0, 4, 0, 4), OIIO::ROI(0, 4, 0, 4), 2, s);
    // An empty manifest names nothing, so no id counts as missing from it.
    EXPECT_EQ(validate_pixels(ranks, Manifest(), "c"),
              Strings { "c: 1 coverage samples are NaN or infinite (e.g. (3,3))" });
    EXPECT_EQ(validate_pixels(ranks, Manifest(), "c", OIIO::ROI(0, 3, 0, 4)), Strings {});
    EXPECT_ERROR_WITH(validate_pixels(ranks, kManifest, "c", OIIO::ROI(10, 12, 10, 12)), "does not overlap", "[10,12)");
}
