// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The pixel kernels over RankImages built in code: matte, keyable, preview, pick, apply_pick.
// Expected values come from FORMAT.md's formulas written out again here (in double precision),
// or are analytic for hand-made pixels.
#include <idmatte/matte.h>

#include <idmatte/decrypt.h>

#include <idmatte/error.h>
#include <idmatte/hash.h>
#include <idmatte/rank_image.h>

#include "test_util.h"

#include <Imath/half.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <random>

using namespace idmatte;
using idtest::Rank;
using idtest::ranks_at;
using Strings = std::vector<std::string>;

namespace {

const uint32_t A = hash_name("bunny"), B = hash_name("cube"), C = hash_name("sphere"),
               D = hash_name("plane"), E = hash_name("torus"), F = hash_name("set");

// Build a RankImage over `roi` (display `display`) from per-pixel rank lists.
RankImage make_ranks(OIIO::ROI roi, OIIO::ROI display, int depth,
                     const std::function<Rank(int x, int y, int k)>& f)
{
    std::vector<Rank> s;
    for (int y = roi.ybegin; y < roi.yend; ++y)
        for (int x = roi.xbegin; x < roi.xend; ++x)
            for (int k = 0; k < depth; ++k)
                s.push_back(f(x, y, k));
    return idtest::ranks_from(roi, display, depth, s);
}

// A random image: per pixel, `depth` distinct ids from a pool (id 0 included), coverages in
// [-0.2, 1), ranks deliberately not sorted by coverage.
RankImage random_ranks(OIIO::ROI roi, OIIO::ROI display, int depth, uint32_t seed,
                       const std::vector<uint32_t>& pool)
{
    std::mt19937 rng(seed);
    std::vector<Rank> s;
    for (int64_t p = 0; p < roi.npixels(); ++p) {
        std::vector<uint32_t> ids = pool;
        std::shuffle(ids.begin(), ids.end(), rng);
        for (int k = 0; k < depth; ++k) {
            const float c = float(int(rng() % 1200) - 200) / 1000.f;
            s.push_back({ ids[size_t(k)], c });
        }
    }
    return idtest::ranks_from(roi, display, depth, s);
}

// FORMAT.md: matte = sum over ranks whose id is in the set, exact 32-bit equality; summed in
// rank order in float (as a float32 sum over ranks is defined).
float ref_matte(const Rank* px, int depth, const std::vector<uint32_t>& set)
{
    float sum = 0.f;
    for (int k = 0; k < depth; ++k)
        for (uint32_t id : set)
            if (px[k].id == id)
                sum += px[k].coverage;
    return sum;
}

// FORMAT.md: c1 = ((u << 8) mod 2^32) / (2^32 - 1), c2 = ((u << 16) mod 2^32) / (2^32 - 1).
void ref_keyable(const Rank* px, int depth, double& r, double& g)
{
    r = g = 0;
    for (int k = 0; k < depth; ++k) {
        const uint64_t u = px[k].id;
        r += px[k].coverage * double((u << 8) % 4294967296ull) / 4294967295.0;
        g += px[k].coverage * double((u << 16) % 4294967296ull) / 4294967295.0;
    }
}

// FORMAT.md: per channel, sum over the first 4 ranks of fmod(mantissa(|id|) * f, 0.25) * cov,
// f = 1, 16, 64; mantissa in [0.5, 1) as frexp's.
void ref_preview(const Rank* px, int depth, double rgb[3])
{
    const double f[3] = { 1, 16, 64 };
    for (int c = 0; c < 3; ++c)
        rgb[c] = 0;
    for (int k = 0; k < std::min(depth, 4); ++k) {
        int e;
        const double m = std::frexp(std::fabs(double(id_to_float(px[k].id))), &e);
        for (int c = 0; c < 3; ++c)
            rgb[c] += std::fmod(m * f[c], 0.25) * px[k].coverage;
    }
}

float at(const OIIO::ImageBuf& buf, int x, int y, int c = 0)
{
    return buf.getchannel(x, y, 0, c);
}

bool bit_identical(const OIIO::ImageBuf& a, const OIIO::ImageBuf& b)
{
    if (a.spec().width != b.spec().width || a.spec().height != b.spec().height
        || a.nchannels() != b.nchannels() || a.spec().x != b.spec().x || a.spec().y != b.spec().y)
        return false;
    const size_t n = size_t(a.spec().width) * a.spec().height * a.nchannels();
    return std::memcmp(a.localpixels(), b.localpixels(), n * sizeof(float)) == 0;
}

const std::vector<uint32_t> kPool = { 0u, A, B, C, D, E, F, hash_name("ground"),
                                      hash_name("равнина") };

}  // namespace

// ---------------------------------------------------------------------------------------------
// RankImage

TEST(RankImage, Construction)
{
    const OIIO::ROI roi(2, 5, 1, 3);
    const RankImage r = make_ranks(roi, OIIO::ROI(0, 10, 0, 10), 3, [](int x, int y, int k) {
        return Rank { uint32_t(100 * x + 10 * y + k), float(k) };
    });
    EXPECT_EQ(r.depth(), 3);
    EXPECT_EQ(r.roi().xbegin, 2);
    EXPECT_EQ(r.roi().yend, 3);
    ASSERT_NE(r.ids(4, 2), nullptr);
    ASSERT_NE(r.coverage(4, 2), nullptr);
    EXPECT_EQ(r.coverage(4, 2)[2], 2.f);
    EXPECT_EQ(r.ids(4, 2)[1], 421u);
    EXPECT_EQ(r.ids(2, 1)[0], 210u);
    EXPECT_EQ(r.ids(1, 1), nullptr);
    EXPECT_EQ(r.ids(5, 1), nullptr);
    EXPECT_EQ(r.ids(2, 3), nullptr);
    EXPECT_ERROR_WITH(idtest::ranks_from(roi, roi, 3, std::vector<Rank>(17)), "sample count");
    EXPECT_ERROR_WITH(RankImage(roi, roi, 3, Plane<uint32_t>(18), Plane<float>(17)),
                      "sample count");
}

TEST(RankImage, LargePlanesAreHugePageAligned)
{
    // 1080p at depth 6: each plane is 48 MiB, allocated on a 2 MiB boundary (so the kernel
    // can back it with transparent huge pages); a tiny plane comes from malloc.
    const size_t n = size_t(1920) * 1080 * 6;
    const Plane<uint32_t> ids(n);
    const Plane<float> cov(n, 0.5f);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(ids.data()) % (size_t(2) << 20), 0u);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(cov.data()) % (size_t(2) << 20), 0u);
    EXPECT_EQ(cov[n - 1], 0.5f);
    const Plane<uint32_t> tiny(3, 7u);
    EXPECT_EQ(tiny[2], 7u);
}

// ---------------------------------------------------------------------------------------------
// matte

TEST(Matte, HandMadePixels)
{
    // 3 x 1, depth 4, display window larger than the data window.
    const OIIO::ROI roi(10, 13, 5, 6);
    std::vector<Rank> s = {
        // x = 10: A first, B second, the null id, C
        { A, 0.5f }, { B, 0.25f }, { 0u, 0.125f }, { C, 0.125f },
        // x = 11: unsorted: B small first, A large later
        { B, 0.0625f }, { 0u, 0.f }, { A, 0.9375f }, { D, 0.f },
        // x = 12: negative lobe on A
        { C, 1.25f }, { A, -0.25f }, { 0u, 0.f }, { 0u, 0.f },
    };
    const RankImage r = idtest::ranks_from(roi, OIIO::ROI(0, 20, 0, 10), 4, s);
    const OIIO::ImageBuf mA = matte(r, Selection({ A }));
    ASSERT_FALSE(mA.has_error()) << mA.geterror();
    EXPECT_EQ(mA.spec().nchannels, 1);
    EXPECT_EQ(mA.spec().channelnames[0], "A");
    EXPECT_EQ(mA.spec().format, OIIO::TypeDesc::FLOAT);
    EXPECT_EQ(mA.spec().x, 10);
    EXPECT_EQ(mA.spec().y, 5);
    EXPECT_EQ(mA.spec().width, 3);
    EXPECT_EQ(mA.spec().height, 1);
    EXPECT_EQ(mA.spec().full_x, 0);
    EXPECT_EQ(mA.spec().full_width, 20);
    EXPECT_EQ(mA.spec().full_height, 10);
    EXPECT_EQ(at(mA, 10, 5), 0.5f);
    EXPECT_EQ(at(mA, 11, 5), 0.9375f);
    EXPECT_EQ(at(mA, 12, 5), -0.25f);

    const OIIO::ImageBuf mAB = matte(r, Selection({ A, B }));
    EXPECT_EQ(at(mAB, 10, 5), 0.75f);
    EXPECT_EQ(at(mAB, 11, 5), 1.0f);
    EXPECT_EQ(at(mAB, 12, 5), -0.25f);

    const OIIO::ImageBuf m0 = matte(r, Selection({ 0u }));
    EXPECT_EQ(at(m0, 10, 5), 0.125f);
    EXPECT_EQ(at(m0, 11, 5), 0.f);
    EXPECT_EQ(at(m0, 12, 5), 0.f);

    const OIIO::ImageBuf none = matte(r, Selection());
    for (int x = 10; x < 13; ++x)
        EXPECT_EQ(at(none, x, 5), 0.f);

    // An id differing in one bit selects nothing.
    const OIIO::ImageBuf near = matte(r, Selection({ A ^ 1u }));
    for (int x = 10; x < 13; ++x)
        EXPECT_EQ(at(near, x, 5), 0.f);

    // Everything present: per pixel the sum of all coverages.
    const OIIO::ImageBuf all = matte(r, Selection({ 0u, A, B, C, D }));
    EXPECT_EQ(at(all, 10, 5), 1.0f);
    EXPECT_EQ(at(all, 11, 5), 1.0f);
    EXPECT_EQ(at(all, 12, 5), 1.0f);
}

TEST(Matte, RandomImagesAgainstReference)
{
    const OIIO::ROI roi(3, 67, 7, 48);
    const OIIO::ROI display(0, 80, 0, 60);
    for (int depth : { 1, 2, 3, 5, 6, 8 }) {
        const RankImage r = random_ranks(roi, display, depth, 11u + uint32_t(depth), kPool);
        for (const std::vector<uint32_t>& set :
             { std::vector<uint32_t> { A }, { 0u }, { B, C }, { A, D, E, F, 0u }, kPool }) {
            const OIIO::ImageBuf m = matte(r, Selection(set));
            ASSERT_EQ(m.spec().width, roi.width());
            for (int y = roi.ybegin; y < roi.yend; ++y)
                for (int x = roi.xbegin; x < roi.xend; ++x) {
                    const float expected = ref_matte(ranks_at(r, x, y).data(), depth, set);
                    ASSERT_NEAR(at(m, x, y), expected, 1e-6f) << x << "," << y << " depth " << depth;
                    if (set.size() == 1)  // one id: at most one rank matches, exact
                        ASSERT_EQ(at(m, x, y), expected);
                }
        }
    }
}

// Depth-6 ranks with every kind of 8-pixel tile the kernels' index tells apart: empty, rank 0
// only, ranks 0 and 1 only (with rank 0 uncovered in places), deeper, rank 0 empty but a later
// rank covered, matching ids with zero or -0 coverage.
RankImage tile_kinds(OIIO::ROI roi)
{
    std::mt19937 rng(7);
    return make_ranks(roi, OIIO::ROI(0, 70, 0, 20), 6, [&](int x, int y, int k) -> Rank {
        const uint32_t id = kPool[rng() % kPool.size()];
        const float c = float(int(rng() % 1200) - 200) / 1000.f;
        switch ((x / 9 + y / 4) % 6) {
        case 0: return { 0u, 0.f };                                      // empty
        case 1: return k == 0 ? Rank{ id, x % 7 == 0 ? -0.f : c } : Rank{ id, 0.f };  // rank 0 only
        case 2: return { id, c };                                        // deeper
        case 3: return k == 2 ? Rank{ id, c } : Rank{ id, 0.f };          // rank 0 not covered
        case 4: return k == 1 || (k == 0 && x % 3 == 0) ? Rank{ id, c } : Rank{ id, 0.f };
        default: return k < 2 ? Rank{ id, c } : Rank{ id, k == 3 ? -0.f : 0.f };  // ranks 0, 1
        }
    });
}

// Kept ranks are matched through an index: tiles of 8 pixels without coverage past rank 0 on
// the rank-0 ids alone. Every kind of tile (empty, rank 0 only, deeper, rank 0 empty but a later
// rank covered, matching ids with zero or -0 coverage), a width that is not a multiple of 8 and
// an offset origin; bit for bit the reference sum, first call (which makes the index) and later.
TEST(Matte, IndexedTilesAreTheFullScan)
{
    const OIIO::ROI roi(5, 66, 2, 15);
    const RankImage r = tile_kinds(roi);
    for (const std::vector<uint32_t>& set :
         { std::vector<uint32_t> { A }, { 0u }, { B, C }, { A, D, E, F, 0u }, kPool }) {
        for (int pass = 0; pass < 2; ++pass) {
            const OIIO::ImageBuf m = matte(r, Selection(set));
            for (int y = roi.ybegin; y < roi.yend; ++y)
                for (int x = roi.xbegin; x < roi.xend; ++x) {
                    const float expected = ref_matte(ranks_at(r, x, y).data(), 6, set);
                    const float got = at(m, x, y);
                    ASSERT_EQ(std::memcmp(&got, &expected, 4), 0)
                        << x << "," << y << ": " << got << " vs " << expected << " pass " << pass;
                }
        }
    }
}

// Decrypt over every kind of tile and over a region: every name's crop is the reference matte
// there, bit for bit, and nothing is outside its box.
TEST(Decrypt, EveryTileKindAndRegionsAreTheReference)
{
    const OIIO::ROI roi(5, 66, 2, 15);
    const RankImage r = tile_kinds(roi);
    std::vector<Manifest::Entry> entries;
    for (size_t i = 1; i < kPool.size(); ++i)
        entries.push_back({ "n" + std::to_string(i), kPool[i] });
    const Manifest manifest(entries);
    for (const OIIO::ROI& region : { roi, OIIO::ROI(12, 47, 4, 13) }) {
        for (const SparseMatte& m : decrypt(r, manifest, region)) {
            for (int y = region.ybegin; y < region.yend; ++y)
                for (int x = region.xbegin; x < region.xend; ++x) {
                    const float expected = ref_matte(ranks_at(r, x, y).data(), 6, { m.id });
                    const float got = m.at(x, y);
                    ASSERT_EQ(std::memcmp(&got, &expected, 4), 0) << m.name << " at " << x << "," << y;
                }
            if (!m.pixels.empty()) {
                ASSERT_GE(m.bbox.xbegin, region.xbegin);
                ASSERT_LE(m.bbox.xend, region.xend);
                ASSERT_GE(m.bbox.ybegin, region.ybegin);
                ASSERT_LE(m.bbox.yend, region.yend);
            }
        }
    }
}

// Decrypt cuts the rows into strips, shares them among tasks and stitches each id's pieces:
// frames of objects (runs of one id, edges where ranks change, uncovered gaps, -0, negative
// coverage, ranks covered only past an uncovered one) over many strips, at depths of the
// unrolled and the general rank scan, on 1 to 3 threads and over regions that cut strips. Each
// crop is the reference matte bit for bit and its box is exactly the covered samples' extent.
TEST(Decrypt, StripsAndThreadsAreTheReference)
{
    const OIIO::ROI roi(3, 64, 5, 78);
    // 200 objects, each in a small part of the frame (so each box is its own), every seventh
    // one not in the manifest, one sharing another's id.
    std::vector<uint32_t> objects;
    std::vector<Manifest::Entry> entries;
    for (int i = 0; i < 200; ++i) {
        objects.push_back(hash_name("object" + std::to_string(i)));
        if (i % 7 != 3)
            entries.push_back({ "object" + std::to_string(i), objects.back() });
    }
    entries.push_back({ "same id as object1", objects[1] });
    const Manifest manifest(entries);
    for (int depth : { 1, 3, 6, 11 }) {
        std::mt19937 rng { uint32_t(depth) };
        const RankImage r = make_ranks(roi, OIIO::ROI(0, 64, 0, 80), depth, [&](int x, int y, int k) -> Rank {
            // Objects of 5 to 9 pixels across and 7 rows high, rank k shifted against rank 0.
            const uint32_t id = objects[size_t((x / (5 + k % 5) + 13 * (y / 7) + k) % 200)];
            const int roll = int(rng() % 10);
            const float c = roll == 0 ? 0.f : roll == 1 ? -0.f : float(int(rng() % 1200) - 200) / 1000.f;
            return { id, (k > 2 && y % 9 == 0) ? 0.f : c };
        });
        for (int threads : { 1, 2, 3 })
            for (const OIIO::ROI& region : { roi, OIIO::ROI(10, 50, 9, 61) }) {
                for (const SparseMatte& m : decrypt(r, manifest, region, threads)) {
                    OIIO::ROI box;  // the covered samples of m.id
                    for (int y = region.ybegin; y < region.yend; ++y)
                        for (int x = region.xbegin; x < region.xend; ++x) {
                            const std::vector<Rank> px = ranks_at(r, x, y);
                            const float expected = ref_matte(px.data(), depth, { m.id });
                            const float got = m.at(x, y);
                            ASSERT_EQ(std::memcmp(&got, &expected, 4), 0)
                                << m.name << " at " << x << "," << y << " depth " << depth
                                << " threads " << threads;
                            for (const Rank& rank : px)
                                if (rank.id == m.id && rank.coverage != 0.f)
                                    box = box.defined() ? OIIO::roi_union(box, OIIO::ROI(x, x + 1, y, y + 1))
                                                        : OIIO::ROI(x, x + 1, y, y + 1);
                        }
                    ASSERT_EQ(m.bbox, box) << m.name << " depth " << depth << " threads " << threads;
                    ASSERT_EQ(m.pixels.size(), box.defined() ? size_t(box.npixels()) : 0u);
                }
            }
    }
}

TEST(Matte, RoiDefaultIntersectedAndRefused)
{
    const OIIO::ROI roi(167, 193, 0, 20);
    const RankImage r = random_ranks(roi, OIIO::ROI(0, 960, 0, 540), 6, 5u, kPool);
    const Selection sel({ A, 0u });
    const OIIO::ImageBuf full = matte(r, sel);
    EXPECT_EQ(full.roi(), OIIO::ROI(167, 193, 0, 20, 0, 1, 0, 1));
    EXPECT_EQ(full.spec().full_width, 960);
    EXPECT_EQ(full.spec().full_height, 540);

    // A sub-ROI: same values there.
    const OIIO::ROI sub(170, 180, 5, 9);
    const OIIO::ImageBuf part = matte(r, sel, sub);
    EXPECT_EQ(part.roi(), OIIO::ROI(170, 180, 5, 9, 0, 1, 0, 1));
    for (int y = 5; y < 9; ++y)
        for (int x = 170; x < 180; ++x)
            ASSERT_EQ(at(part, x, y), at(full, x, y));

    // Partly outside: intersected with the data window.
    const OIIO::ImageBuf clipped = matte(r, sel, OIIO::ROI(0, 170, -5, 3));
    EXPECT_EQ(clipped.roi(), OIIO::ROI(167, 170, 0, 3, 0, 1, 0, 1));
    for (int y = 0; y < 3; ++y)
        for (int x = 167; x < 170; ++x)
            ASSERT_EQ(at(clipped, x, y), at(full, x, y));

    // Entirely outside: an error saying so.
    EXPECT_ERROR_WITH(matte(r, sel, OIIO::ROI(0, 100, 0, 10)), "does not overlap");
    EXPECT_ERROR_WITH(keyable(r, OIIO::ROI(500, 600, 0, 10)), "does not overlap");
}

TEST(Matte, ThreadCountDoesNotChangeResults)
{
    const OIIO::ROI roi(0, 333, 0, 211);
    const RankImage r = random_ranks(roi, roi, 6, 1234u, kPool);
    const Selection sel({ A, C, 0u });
    EXPECT_TRUE(bit_identical(matte(r, sel, {}, 1), matte(r, sel, {}, 2)));
    EXPECT_TRUE(bit_identical(matte(r, sel, {}, 1), matte(r, sel, {}, 0)));
    EXPECT_TRUE(bit_identical(matte(r, Selection({ A }), {}, 1), matte(r, Selection({ A }), {}, 2)));
    EXPECT_TRUE(bit_identical(keyable(r, {}, 1), keyable(r, {}, 2)));
    EXPECT_TRUE(bit_identical(preview(r, PreviewMode::Colors, {}, {}, 1),
                              preview(r, PreviewMode::Colors, {}, {}, 2)));
    EXPECT_TRUE(bit_identical(preview(r, PreviewMode::Edges, sel, {}, 1),
                              preview(r, PreviewMode::Edges, sel, {}, 2)));
    const OIIO::ROI sub(10, 300, 20, 200);
    EXPECT_TRUE(bit_identical(matte(r, sel, sub, 1), matte(r, sel, sub, 2)));
}

// ---------------------------------------------------------------------------------------------
// keyable

TEST(Keyable, FormulaAndBitExactRankZero)
{
    const OIIO::ROI roi(5, 45, 2, 32);
    for (int depth : { 1, 4, 6 }) {
        const RankImage r = random_ranks(roi, OIIO::ROI(0, 50, 0, 40), depth, 77u, kPool);
        const OIIO::ImageBuf k = keyable(r);
        ASSERT_EQ(k.nchannels(), 3);
        EXPECT_EQ(k.spec().channelnames, (std::vector<std::string> { "R", "G", "B" }));
        EXPECT_EQ(k.roi(), OIIO::ROI(5, 45, 2, 32, 0, 1, 0, 3));
        EXPECT_EQ(k.spec().full_width, 50);
        for (int y = roi.ybegin; y < roi.yend; ++y)
            for (int x = roi.xbegin; x < roi.xend; ++x) {
                const std::vector<Rank> pixel = ranks_at(r, x, y);
                const Rank* px = pixel.data();
                double er, eg;
                ref_keyable(px, depth, er, eg);
                ASSERT_NEAR(at(k, x, y, 0), er, 1e-6) << x << "," << y;
                ASSERT_NEAR(at(k, x, y, 1), eg, 1e-6) << x << "," << y;
                ASSERT_EQ(float_to_id(at(k, x, y, 2)), px[0].id) << x << "," << y;
            }
    }
}

TEST(Keyable, KeyableColor)
{
    // Analytic: u = 0x00000001 -> c1 = 256 / (2^32 - 1), c2 = 65536 / (2^32 - 1).
    float r, g;
    keyable_color(1u, r, g);
    EXPECT_FLOAT_EQ(r, float(256.0 / 4294967295.0));
    EXPECT_FLOAT_EQ(g, float(65536.0 / 4294967295.0));
    keyable_color(0x00ffffffu, r, g);  // << 8 = 0xffffff00
    EXPECT_FLOAT_EQ(r, float(double(0xffffff00u) / 4294967295.0));
    EXPECT_FLOAT_EQ(g, float(double(0xffff0000u) / 4294967295.0));
    keyable_color(0xff000000u, r, g);  // the top byte is shifted out
    EXPECT_EQ(r, 0.f);
    EXPECT_EQ(g, 0.f);
    keyable_color(0u, r, g);
    EXPECT_EQ(r, 0.f);
    EXPECT_EQ(g, 0.f);
    // One rank of coverage 1: the pixel is the id's colour.
    const OIIO::ROI roi(0, 1, 0, 1);
    const RankImage one = idtest::ranks_from(roi, roi, 2, { { A, 1.f }, { B, 0.f } });
    keyable_color(A, r, g);
    const OIIO::ImageBuf k = keyable(one);
    EXPECT_EQ(at(k, 0, 0, 0), r);
    EXPECT_EQ(at(k, 0, 0, 1), g);
    EXPECT_EQ(float_to_id(at(k, 0, 0, 2)), A);
}

TEST(Keyable, RankZeroIdKeptEvenForOddBits)
{
    // B carries the id bits whatever they are, even when rank 0's coverage is 0 or the id is 0.
    const OIIO::ROI roi(0, 3, 0, 1);
    const RankImage r = idtest::ranks_from(roi, roi, 1, { { 0x008586a5u, 0.f }, { 0u, 1.f }, { 0x80800000u, 0.5f } });
    const OIIO::ImageBuf k = keyable(r);
    EXPECT_EQ(float_to_id(at(k, 0, 0, 2)), 0x008586a5u);
    EXPECT_EQ(float_to_id(at(k, 1, 0, 2)), 0u);
    EXPECT_EQ(float_to_id(at(k, 2, 0, 2)), 0x80800000u);
}

// ---------------------------------------------------------------------------------------------
// preview

TEST(Preview, ColorsFormula)
{
    const OIIO::ROI roi(0, 40, 0, 30);
    const RankImage r = random_ranks(roi, roi, 6, 99u, kPool);
    const OIIO::ImageBuf p = preview(r, PreviewMode::Colors);
    ASSERT_EQ(p.nchannels(), 3);
    for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x) {
            double e[3];
            ref_preview(ranks_at(r, x, y).data(), 6, e);
            for (int c = 0; c < 3; ++c)
                ASSERT_NEAR(at(p, x, y, c), e[c], 1e-6) << x << "," << y << " c" << c;
        }
}

TEST(Preview, OnlyFirstFourRanksColour)
{
    // Ranks 4 and 5 carry a bright id: it must not show.
    const OIIO::ROI roi(0, 1, 0, 1);
    const RankImage r = idtest::ranks_from(roi, roi, 6, { { A, 0.f }, { 0u, 0.f }, { B, 0.f }, { 0u, 0.f }, { C, 1.f }, { D, 1.f } });
    const OIIO::ImageBuf p = preview(r, PreviewMode::Colors);
    for (int c = 0; c < 3; ++c)
        EXPECT_EQ(at(p, 0, 0, c), 0.f);
}

TEST(Preview, PreviewColor)
{
    // Analytic: id 1.0f -> |id| = 1 = 0.5 * 2^1, mantissa 0.5:
    // R = fmod(0.5, 0.25) = 0, G = fmod(8, .25) = 0, B = 0. id 0.75f -> mantissa 0.75:
    // R = fmod(0.75, .25) = 0, G = fmod(12, .25) = 0 ... so use 0.6f.
    float rgb[3];
    preview_color(0x3f800000u, rgb);
    EXPECT_EQ(rgb[0], 0.f);
    EXPECT_EQ(rgb[1], 0.f);
    EXPECT_EQ(rgb[2], 0.f);
    const float v = 0.5625f + 0.0078125f;  // mantissa 0.5703125 = 73/128
    preview_color(float_to_id(v), rgb);
    EXPECT_FLOAT_EQ(rgb[0], 0.0703125f);                 // 0.5703125 mod .25
    EXPECT_FLOAT_EQ(rgb[1], std::fmod(9.125f, 0.25f));   // 16 * m = 9.125 -> 0.125
    EXPECT_FLOAT_EQ(rgb[1], 0.125f);
    EXPECT_FLOAT_EQ(rgb[2], 0.f);                        // 64 * m = 36.5 -> 0
    // Sign does not matter (|id|), nor the exponent.
    float neg[3];
    preview_color(float_to_id(-v * 1024.f), neg);
    for (int c = 0; c < 3; ++c)
        EXPECT_EQ(neg[c], rgb[c]);
}

TEST(Preview, EdgesAndHighlight)
{
    const OIIO::ROI roi(0, 25, 0, 20);
    const RankImage r = random_ranks(roi, roi, 6, 5150u, kPool);
    const Selection hl({ A, B });
    const OIIO::ImageBuf edges = preview(r, PreviewMode::Edges);
    const OIIO::ImageBuf lit = preview(r, PreviewMode::Colors, hl);
    for (int y = 0; y < 20; ++y)
        for (int x = 0; x < 25; ++x) {
            const std::vector<Rank> pixel = ranks_at(r, x, y);
                const Rank* px = pixel.data();
            double e[3];
            ref_preview(px, 6, e);
            const double m = ref_matte(px, 6, { A, B });
            for (int c = 0; c < 3; ++c) {
                ASSERT_NEAR(at(edges, x, y, c), e[c] * 2.0 * px[1].coverage, 1e-6);
                ASSERT_NEAR(at(lit, x, y, c), e[c] + 0.5 * m * (1.0 - e[c]), 1e-6);
            }
        }
}

TEST(Preview, ParseMode)
{
    EXPECT_EQ(parse_preview_mode("colors"), PreviewMode::Colors);
    EXPECT_EQ(parse_preview_mode("edges"), PreviewMode::Edges);
    EXPECT_ERROR_WITH(parse_preview_mode("rainbow"), "rainbow", "colors", "edges");
}

// ---------------------------------------------------------------------------------------------
// pick

TEST(Pick, AddSemantics)
{
    const OIIO::ROI roi(100, 102, 50, 51);
    const RankImage r = idtest::ranks_from(roi, OIIO::ROI(0, 200, 0, 100), 5,
                      { // (100, 50): null first, then A, then B with no coverage, then C
                        { 0u, 0.4f }, { A, 0.3f }, { B, 0.f }, { C, 0.2f }, { D, -0.1f },
                        // (101, 50): only the null id and negative coverage
                        { 0u, 1.1f }, { E, -0.1f }, { 0u, 0.f }, { 0u, 0.f }, { 0u, 0.f } });
    Pick p = pick(r, 100, 50, PickMode::Add);
    ASSERT_TRUE(p.found);
    EXPECT_EQ(p.id, A);
    EXPECT_EQ(p.rank, 1);
    EXPECT_EQ(p.coverage, 0.3f);
    // A already in the list: B has no coverage, so C.
    p = pick(r, 100, 50, PickMode::Add, Selection({ A }));
    ASSERT_TRUE(p.found);
    EXPECT_EQ(p.id, C);
    EXPECT_EQ(p.rank, 3);
    EXPECT_EQ(p.coverage, 0.2f);
    // A and C in the list: D's coverage is negative: nothing to add.
    EXPECT_FALSE(pick(r, 100, 50, PickMode::Add, Selection({ A, C })).found);
    EXPECT_FALSE(pick(r, 101, 50, PickMode::Add).found);
    // Outside the data window: nothing.
    EXPECT_FALSE(pick(r, 99, 50, PickMode::Add).found);
    EXPECT_FALSE(pick(r, 100, 51, PickMode::Add).found);
    EXPECT_FALSE(pick(r, 0, 0, PickMode::Remove, Selection({ A })).found);
}

TEST(Pick, RemoveSemantics)
{
    const OIIO::ROI roi(0, 1, 0, 1);
    const RankImage r = idtest::ranks_from(roi, roi, 4, { { 0u, 0.4f }, { A, 0.3f }, { B, 0.f }, { C, 0.3f } });
    EXPECT_FALSE(pick(r, 0, 0, PickMode::Remove).found);
    Pick p = pick(r, 0, 0, PickMode::Remove, Selection({ C }));
    ASSERT_TRUE(p.found);
    EXPECT_EQ(p.id, C);
    EXPECT_EQ(p.rank, 3);
    // The highest-ranked id in the list.
    p = pick(r, 0, 0, PickMode::Remove, Selection({ C, A, D }));
    ASSERT_TRUE(p.found);
    EXPECT_EQ(p.id, A);
    EXPECT_EQ(p.rank, 1);
    EXPECT_FALSE(pick(r, 0, 0, PickMode::Remove, Selection({ D, E })).found);
}

TEST(Pick, ParseMode)
{
    EXPECT_EQ(parse_pick_mode("add"), PickMode::Add);
    EXPECT_EQ(parse_pick_mode("remove"), PickMode::Remove);
    EXPECT_ERROR_WITH(parse_pick_mode("toggle"), "toggle", "add", "remove");
}

TEST(Pick, ApplyPick)
{
    const uint32_t P = hash_name("pick me");
    const uint32_t raw = 0x40400000u;  // 3.0f, in no manifest
    const Manifest m(std::vector<Manifest::Entry> { { "a", A }, { "pick me", P }, { "x*y", B } });
    const Strings list = { "a", "x*", "<3>", "bunny" };

    Pick p;
    p.found = true;
    p.id = P;
    EXPECT_EQ(apply_pick(list, p, PickMode::Add, m),
              (Strings { "a", "x*", "<3>", "bunny", "pick me" }));
    // The picked entry goes through the list text unchanged (quoted for its space).
    EXPECT_EQ(parse_list(format_list(apply_pick(list, p, PickMode::Add, m))).back(), "pick me");
    p.id = B;
    EXPECT_EQ(apply_pick(list, p, PickMode::Add, m).back(), R"(x\*y)");
    p.id = raw;
    EXPECT_EQ(apply_pick(list, p, PickMode::Add, m).back(), "<3>");
    p.id = D;  // not in the manifest: raw form, which selects exactly D again
    const std::string e = apply_pick({}, p, PickMode::Add, m).back();
    uint32_t back = 0;
    ASSERT_TRUE(parse_raw_id_entry(e, back)) << e;
    EXPECT_EQ(back, D);

    // Remove drops entries naming exactly that id (by name or raw id), keeps wildcards.
    p.id = A;
    EXPECT_EQ(apply_pick({ "a", "x*", "*", "a", "<3>" }, p, PickMode::Remove, m),
              (Strings { "x*", "*", "<3>" }));
    p.id = raw;
    EXPECT_EQ(apply_pick(list, p, PickMode::Remove, m), (Strings { "a", "x*", "bunny" }));
    // "bunny" is not in the manifest: removed by its hash (A == hash_name("bunny"), and the
    // manifest maps "a" to A as well).
    p.id = A;
    EXPECT_EQ(apply_pick(list, p, PickMode::Remove, m), (Strings { "x*", "<3>" }));
    // The raw form of an id removes it too.
    EXPECT_EQ(apply_pick({ raw_id_entry(A), "z" }, p, PickMode::Remove, m), Strings { "z" });
    // Nothing picked: unchanged.
    p.found = false;
    EXPECT_EQ(apply_pick(list, p, PickMode::Add, m), list);
    EXPECT_EQ(apply_pick(list, p, PickMode::Remove, m), list);
}

TEST(Pick, PickThenMatteSelectsThePixel)
{
    // Picking every pixel of a random image builds a list whose matte is > 0 at each pick.
    const OIIO::ROI roi(0, 12, 0, 9);
    const RankImage r = random_ranks(roi, roi, 6, 31u, kPool);
    const Manifest m(std::vector<Manifest::Entry> { { "bunny", A }, { "cube", B }, { "c*[x]", C } });
    Strings list;
    for (int y = 0; y < 9; ++y)
        for (int x = 0; x < 12; ++x) {
            const Selection cur = Selection::resolve(list, m);
            const Pick p = pick(r, x, y, PickMode::Add, cur);
            if (!p.found)
                continue;
            list = apply_pick(list, p, PickMode::Add, m);
            list = parse_list(format_list(list));
            const Selection now = Selection::resolve(list, m);
            ASSERT_TRUE(now.contains(p.id)) << format_list(list);
            ASSERT_EQ(now.size(), cur.size() + 1);
        }
    EXPECT_FALSE(list.empty());
}

// ---------------------------------------------------------------------------------------------
// Into the caller's buffer (ImageBufAlgo style)

namespace {

// A float destination larger than the ranks' data window, every channel of every pixel set to
// a sentinel whose position is recoverable: value = 1000 + c + 10 * x + 1e4 * y.
OIIO::ImageBuf sentinel_dst(OIIO::ROI window, int nch, OIIO::TypeDesc type = OIIO::TypeDesc::FLOAT)
{
    OIIO::ImageSpec spec(window.width(), window.height(), nch, type);
    spec.x = window.xbegin, spec.y = window.ybegin;
    OIIO::ImageBuf dst(spec);
    std::vector<float> px(static_cast<size_t>(nch), 0.f);
    for (int y = window.ybegin; y < window.yend; ++y)
        for (int x = window.xbegin; x < window.xend; ++x) {
            for (int c = 0; c < nch; ++c)
                px[size_t(c)] = float(1000 + c + 10 * x + 10000 * y);
            dst.setpixel(x, y, 0, px.data(), nch);
        }
    return dst;
}

float sentinel(int x, int y, int c) { return float(1000 + c + 10 * x + 10000 * y); }

bool inside(const OIIO::ROI& r, int x, int y)
{
    return x >= r.xbegin && x < r.xend && y >= r.ybegin && y < r.yend;
}

// dst after a kernel over `roi`: inside roi, channels [first, first + nch) equal `expected`'s
// channels [0, nch) (a returning form's result, 0 outside its window); everything else still
// holds its sentinel.
void expect_written_only(const OIIO::ImageBuf& dst, const OIIO::ImageBuf& expected,
                         const OIIO::ROI& roi, int nch, float tolerance = 0.f, int first = 0)
{
    for (int y = dst.ybegin(); y < dst.yend(); ++y)
        for (int x = dst.xbegin(); x < dst.xend(); ++x)
            for (int c = 0; c < dst.nchannels(); ++c) {
                const float got = dst.getchannel(x, y, 0, c);
                if (inside(roi, x, y) && c >= first && c < first + nch) {
                    const float want = inside(expected.roi(), x, y)
                                           ? expected.getchannel(x, y, 0, c - first)
                                           : 0.f;
                    ASSERT_NEAR(got, want, tolerance) << x << "," << y << " c" << c;
                } else {
                    ASSERT_EQ(got, sentinel(x, y, c)) << "touched outside the ROI: " << x
                                                      << "," << y << " c" << c;
                }
            }
}

}  // namespace

TEST(IntoBuffer, MatteWritesOnlyTheRoi)
{
    const OIIO::ROI data(10, 40, 5, 30);
    const RankImage r = random_ranks(data, OIIO::ROI(0, 64, 0, 48), 6, 808u, kPool);
    const Selection sel({ A, C });
    const OIIO::ImageBuf whole = matte(r, sel);
    // A ROI inside the data window, one across its edge (pixels outside it hold no ids: 0),
    // and one reaching outside the destination (clipped to it).
    for (const OIIO::ROI roi : { OIIO::ROI(12, 20, 7, 19), OIIO::ROI(0, 15, 20, 40),
                                 OIIO::ROI(35, 100, -10, 8) }) {
        OIIO::ImageBuf dst = sentinel_dst(OIIO::ROI(0, 50, 0, 35), 2);
        ASSERT_TRUE(matte(dst, r, sel, roi)) << dst.geterror();
        expect_written_only(dst, whole, OIIO::roi_intersection(roi, dst.roi()), 1);
    }
    // The same into a half destination: converted, still only the ROI.
    OIIO::ImageBuf half = sentinel_dst(OIIO::ROI(0, 50, 0, 35), 1, OIIO::TypeDesc::HALF);
    const OIIO::ImageBuf half_copy(half);
    const OIIO::ROI roi(14, 22, 9, 12);
    ASSERT_TRUE(matte(half, r, sel, roi)) << half.geterror();
    for (int y = 0; y < 35; ++y)
        for (int x = 0; x < 50; ++x)
            ASSERT_EQ(half.getchannel(x, y, 0, 0),
                      inside(roi, x, y) ? float(Imath::half(whole.getchannel(x, y, 0, 0)))
                                        : half_copy.getchannel(x, y, 0, 0));
}

TEST(IntoBuffer, UninitialisedDestinationIsAllocated)
{
    const OIIO::ROI data(3, 21, 2, 17);
    const RankImage r = random_ranks(data, OIIO::ROI(0, 30, 0, 20), 4, 9u, kPool);
    const Selection sel({ B });
    OIIO::ImageBuf dst;
    ASSERT_TRUE(matte(dst, r, sel)) << dst.geterror();
    EXPECT_TRUE(bit_identical(dst, matte(r, sel)));
    EXPECT_EQ(dst.spec().full_width, 30);
    OIIO::ImageBuf part;
    ASSERT_TRUE(keyable(part, r, OIIO::ROI(5, 9, 4, 6))) << part.geterror();
    EXPECT_EQ(part.roi(), OIIO::ROI(5, 9, 4, 6, 0, 1, 0, 3));
    EXPECT_TRUE(bit_identical(part, keyable(r, OIIO::ROI(5, 9, 4, 6))));
}

TEST(IntoBuffer, KeyableAndPreviewWriteOnlyTheRoi)
{
    const OIIO::ROI data(0, 32, 0, 24);
    const RankImage r = random_ranks(data, data, 6, 4242u, kPool);
    const OIIO::ROI roi(5, 27, 3, 11);
    {
        OIIO::ImageBuf dst = sentinel_dst(OIIO::ROI(-4, 36, -2, 26), 4);
        ASSERT_TRUE(keyable(dst, r, roi)) << dst.geterror();
        expect_written_only(dst, keyable(r), roi, 3);
    }
    for (PreviewMode mode : { PreviewMode::Colors, PreviewMode::Edges }) {
        OIIO::ImageBuf dst = sentinel_dst(OIIO::ROI(-4, 36, -2, 26), 5);
        const Selection hl({ A });
        ASSERT_TRUE(preview(dst, r, mode, hl, roi)) << dst.geterror();
        expect_written_only(dst, preview(r, mode, hl), roi, 3);
    }
    // A default ROI on an initialised dst is dst's region: outside the data window it is 0.
    OIIO::ImageBuf dst = sentinel_dst(OIIO::ROI(-4, 36, -2, 26), 3);
    ASSERT_TRUE(keyable(dst, r)) << dst.geterror();
    expect_written_only(dst, keyable(r), dst.roi(), 3);
}

TEST(IntoBuffer, RoiChannelsChooseWhereTheResultGoes)
{
    // As in ImageBufAlgo, the ROI's first channel is where the result is written: a matte
    // straight into the A of an RGBA image, a keyable image into channels 1-3.
    const OIIO::ROI data(0, 32, 0, 24);
    const RankImage r = random_ranks(data, data, 6, 77u, kPool);
    const Selection sel({ A, B });
    OIIO::ROI roi(4, 30, 2, 20);
    roi.chbegin = 3, roi.chend = 4;
    OIIO::ImageBuf rgba = sentinel_dst(OIIO::ROI(-2, 34, -1, 25), 4);
    ASSERT_TRUE(matte(rgba, r, sel, roi)) << rgba.geterror();
    expect_written_only(rgba, matte(r, sel), roi, 1, 0.f, 3);
    roi.chbegin = 1, roi.chend = 4;
    OIIO::ImageBuf five = sentinel_dst(OIIO::ROI(-2, 34, -1, 25), 5);
    ASSERT_TRUE(keyable(five, r, roi)) << five.geterror();
    expect_written_only(five, keyable(r), roi, 3, 0.f, 1);
    // Channels past the destination's last are an error on dst, and nothing is written.
    roi.chbegin = 2;
    OIIO::ImageBuf four = sentinel_dst(OIIO::ROI(-2, 34, -1, 25), 4);
    EXPECT_FALSE(keyable(four, r, roi));
    EXPECT_NE(four.geterror().find("needs 3 from channel 2"), std::string::npos);
    expect_written_only(four, keyable(r), OIIO::ROI(), 0);
}

TEST(IntoBuffer, BadInputIsAnErrorOnDstNamingTheLayer)
{
    const OIIO::ROI data(0, 8, 0, 8);
    const RankImage r = idtest::ranks_from(data, data, 1, std::vector<Rank>(64), "shot.exr: layer 'CryptoObject'");
    OIIO::ImageBuf dst = sentinel_dst(OIIO::ROI(0, 8, 0, 8), 1);
    // Too few channels for keyable's R G B.
    EXPECT_FALSE(keyable(dst, r));
    std::string err = dst.geterror();
    EXPECT_TRUE(idtest::contains(err, "shot.exr: layer 'CryptoObject'")) << err;
    EXPECT_TRUE(idtest::contains(err, "channel")) << err;
    // A ROI that misses the destination.
    EXPECT_FALSE(matte(dst, r, Selection({ A }), OIIO::ROI(20, 30, 20, 30)));
    err = dst.geterror();
    EXPECT_EQ(err.rfind("shot.exr: layer 'CryptoObject': ", 0), 0u) << err;
    EXPECT_TRUE(idtest::contains(err, "does not overlap")) << err;
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x)
            ASSERT_EQ(dst.getchannel(x, y, 0, 0), sentinel(x, y, 0));
    // The returning form names the layer too, never a bare "roi:".
    EXPECT_ERROR_WITH(matte(r, Selection({ A }), OIIO::ROI(20, 30, 20, 30)),
                      "shot.exr: layer 'CryptoObject': the region");
}
