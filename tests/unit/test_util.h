// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Helpers of the unit tests: fixture paths, a per-test temp folder, an error-message check, and a
// writer of tiny ranked-ID EXRs built in code (ids and coverages chosen by the test, so the
// expected mattes are known analytically, never captured from the code under test).

#include <idmatte/error.h>
#include <idmatte/hash.h>
#include <idmatte/rank_image.h>

#include <OpenImageIO/imageio.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace idtest {

namespace fs = std::filesystem;

inline std::string fixtures()
{
    if (const char* env = std::getenv("IDMATTE_FIXTURES"); env && *env)
        return env;
    return IDMATTE_FIXTURES_DEFAULT;
}
inline std::string psyop(const std::string& file) { return fixtures() + "/psyop/" + file; }

// A fresh, empty folder for the running test: IDMATTE_TEST_TMP/<suite>.<test>.
inline std::string temp_dir()
{
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    fs::path dir = fs::path(IDMATTE_TEST_TMP) / (std::string(info->test_suite_name()) + "." + info->name());
    std::error_code ec;
    fs::remove_all(dir, ec);
    fs::create_directories(dir);
    return dir.string();
}

inline void write_text(const std::string& path, const std::string& text)
{
    std::ofstream out(path, std::ios::binary);
    out << text;
}

// Run `stmt`; expect it to throw idmatte::Error and pass the error to `check`.
template<class F, class Check> void expect_error(F&& stmt, const char* text, Check&& check)
{
    try {
        stmt();
    } catch (const idmatte::Error& e) {
        check(e);
        return;
    }
    ADD_FAILURE() << text << " did not throw idmatte::Error";
}

// Expect `stmt` to throw idmatte::Error whose message contains every one of `parts`.
#define EXPECT_ERROR_WITH(stmt, ...)                                                            \
    do {                                                                                        \
        SCOPED_TRACE(#stmt);                                                                    \
        idtest::expect_error([&] { stmt; }, #stmt, [&](const idmatte::Error& e_) {              \
            for (const std::string& part_ : std::vector<std::string> { __VA_ARGS__ })           \
                EXPECT_NE(std::string(e_.what()).find(part_), std::string::npos)                \
                    << "message: " << e_.what() << "\n  lacks: " << part_;                      \
        });                                                                                     \
    } while (0)

// Expect `stmt` to throw idmatte::Error of `kind_` (an idmatte::ErrorKind) and context `ctx_`.
#define EXPECT_ERROR_KIND(stmt, kind_, ctx_)                                                    \
    do {                                                                                        \
        SCOPED_TRACE(#stmt);                                                                    \
        idtest::expect_error([&] { stmt; }, #stmt, [&](const idmatte::Error& e_) {              \
            EXPECT_EQ(e_.kind(), kind_) << "message: " << e_.what();                            \
            EXPECT_EQ(e_.context(), std::string(ctx_)) << "message: " << e_.what();             \
        });                                                                                     \
    } while (0)

// One rank as the tests write them, pixel by pixel; ranks_from() splits a list of them into
// the RankImage's two planes and ranks_at() gives a pixel's back.
struct Rank {
    uint32_t id = 0;
    float coverage = 0.f;
};

inline idmatte::RankImage ranks_from(OIIO::ROI roi, OIIO::ROI display, int depth,
                                     const std::vector<Rank>& ranks, std::string context = {})
{
    idmatte::Plane<uint32_t> ids;
    idmatte::Plane<float> coverage;
    for (const Rank& r : ranks) {
        ids.push_back(r.id);
        coverage.push_back(r.coverage);
    }
    return idmatte::RankImage(roi, display, depth, std::move(ids), std::move(coverage),
                              std::move(context));
}

inline std::vector<Rank> ranks_at(const idmatte::RankImage& r, int x, int y)
{
    std::vector<Rank> out;
    const uint32_t* ids = r.ids(x, y);
    const float* cov = r.coverage(x, y);
    for (int k = 0; ids && k < r.depth(); ++k)
        out.push_back({ ids[k], cov[k] });
    return out;
}

inline bool operator==(const Rank& a, const Rank& b)
{
    return a.id == b.id && std::memcmp(&a.coverage, &b.coverage, sizeof(float)) == 0;
}

// The same region, depth and planes, bit for bit (coverage compared as bits: NaN too).
inline bool same_planes(const idmatte::RankImage& a, const idmatte::RankImage& b)
{
    const auto& ca = a.coverage_plane();
    const auto& cb = b.coverage_plane();
    return a.roi() == b.roi() && a.depth() == b.depth() && a.id_plane() == b.id_plane()
           && ca.size() == cb.size()
           && std::memcmp(ca.data(), cb.data(), ca.size() * sizeof(float)) == 0;
}

inline bool contains(const std::string& s, const std::string& part)
{
    return s.find(part) != std::string::npos;
}
inline bool any_contains(const std::vector<std::string>& v, const std::string& part)
{
    for (const auto& s : v)
        if (contains(s, part))
            return true;
    return false;
}

// ---------------------------------------------------------------------------------------------
// Tiny EXR writer

// The ranks of a layer over a data window: ids[(y*w + x)*depth + k], same for cov.
struct RankData {
    int width = 0, height = 0, depth = 0;
    std::vector<uint32_t> ids;
    std::vector<float> cov;
    RankData() = default;
    RankData(int w, int h, int d)
        : width(w), height(h), depth(d), ids(size_t(w) * h * d, 0u), cov(size_t(w) * h * d, 0.f)
    {
    }
    size_t at(int x, int y, int k) const { return (size_t(y) * width + x) * depth + k; }
    void set(int x, int y, int k, uint32_t id, float c)
    {
        ids[at(x, y, k)] = id;
        cov[at(x, y, k)] = c;
    }
};

struct TinyLayer {
    std::string name;
    RankData ranks;
    std::string key;  // default: layer_key(name)
    std::string hash = "MurmurHash3_32";
    std::string conversion = "uint32_to_float32";
    std::string manifest;    // inline JSON, written when not empty
    std::string sidecar;     // manif_file, written when not empty
    std::string components = "RGBA";  // the four channel suffixes, e.g. "rgba" or "red"
    std::string prefix;      // attribute prefix, e.g. "exr/"
    bool half_ids = false;
    bool declare = true;     // write the cryptomatte metadata
};

inline std::vector<std::string> component_names(const std::string& spelling)
{
    if (spelling == "red")
        return { "red", "green", "blue", "alpha" };
    return { std::string(1, spelling[0]), std::string(1, spelling[1]), std::string(1, spelling[2]),
             std::string(1, spelling[3]) };
}

struct TinyPart {
    // Data window origin and size; display window.
    int x = 0, y = 0, width = 0, height = 0;
    int full_x = 0, full_y = 0, full_width = 0, full_height = 0;
    std::vector<TinyLayer> layers;
    bool beauty = false;  // an RGBA beauty before the rank channels
    int tile = 0;         // tile size, 0 for scanlines
    std::string part_name = "rgba";
};

inline OIIO::ImageSpec part_spec(const TinyPart& part, std::vector<float>& pixels)
{
    OIIO::ImageSpec spec;
    spec.x = part.x, spec.y = part.y, spec.width = part.width, spec.height = part.height;
    spec.full_x = part.full_x, spec.full_y = part.full_y;
    spec.full_width = part.full_width ? part.full_width : part.width;
    spec.full_height = part.full_height ? part.full_height : part.height;
    spec.format = OIIO::TypeDesc::FLOAT;
    if (part.tile)
        spec.tile_width = spec.tile_height = part.tile;
    std::vector<OIIO::TypeDesc> formats;
    // Channel sources: (layer, rank, is_id) or beauty (layer = -1, constant).
    struct Src { int layer, rank; bool id; float constant; };
    std::vector<Src> src;
    if (part.beauty) {
        for (const char* c : { "R", "G", "B", "A" }) {
            spec.channelnames.push_back(c);
            formats.push_back(OIIO::TypeDesc::HALF);
            src.push_back({ -1, 0, false, 0.5f });
        }
        spec.alpha_channel = 3;
    } else {
        spec.alpha_channel = -1;
    }
    for (int l = 0; l < int(part.layers.size()); ++l) {
        const TinyLayer& L = part.layers[size_t(l)];
        const auto comp = component_names(L.components);
        for (int k = 0; k < L.ranks.depth; ++k) {
            char nn[8];
            std::snprintf(nn, sizeof nn, "%02d", k / 2);
            const int c0 = (k % 2) * 2;
            spec.channelnames.push_back(L.name + nn + "." + comp[size_t(c0)]);
            formats.push_back(L.half_ids ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT);
            src.push_back({ l, k, true, 0.f });
            spec.channelnames.push_back(L.name + nn + "." + comp[size_t(c0 + 1)]);
            formats.push_back(OIIO::TypeDesc::FLOAT);
            src.push_back({ l, k, false, 0.f });
        }
        if (L.declare) {
            const std::string key = L.key.empty() ? idmatte::layer_key(L.name) : L.key;
            const std::string base = L.prefix + "cryptomatte/" + key + "/";
            spec.attribute(base + "name", L.name);
            if (!L.hash.empty())
                spec.attribute(base + "hash", L.hash);
            if (!L.conversion.empty())
                spec.attribute(base + "conversion", L.conversion);
            if (!L.manifest.empty())
                spec.attribute(base + "manifest", L.manifest);
            if (!L.sidecar.empty())
                spec.attribute(base + "manif_file", L.sidecar);
        }
    }
    spec.nchannels = int(spec.channelnames.size());
    spec.channelformats = formats;
    spec.attribute("oiio:subimagename", part.part_name);
    spec.attribute("compression", "zip");

    pixels.assign(size_t(part.width) * part.height * spec.nchannels, 0.f);
    for (int y = 0; y < part.height; ++y)
        for (int x = 0; x < part.width; ++x)
            for (int c = 0; c < spec.nchannels; ++c) {
                const Src& s = src[size_t(c)];
                float v = s.constant;
                if (s.layer >= 0) {
                    const RankData& r = part.layers[size_t(s.layer)].ranks;
                    v = s.id ? idmatte::id_to_float(r.ids[r.at(x, y, s.rank)])
                             : r.cov[r.at(x, y, s.rank)];
                }
                pixels[(size_t(y) * part.width + x) * spec.nchannels + c] = v;
            }
    return spec;
}

// Write one or several parts (a multi-part EXR when several). Fails the test on error.
inline void write_exr(const std::string& path, const std::vector<TinyPart>& parts)
{
    std::vector<std::vector<float>> pixels(parts.size());
    std::vector<OIIO::ImageSpec> specs;
    for (size_t i = 0; i < parts.size(); ++i)
        specs.push_back(part_spec(parts[i], pixels[i]));
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out) << OIIO::geterror();
    if (parts.size() == 1) {
        ASSERT_TRUE(out->open(path, specs[0])) << out->geterror();
    } else {
        ASSERT_TRUE(out->supports("multiimage"));
        ASSERT_TRUE(out->open(path, int(specs.size()), specs.data())) << out->geterror();
    }
    for (size_t i = 0; i < parts.size(); ++i) {
        if (i > 0)
            ASSERT_TRUE(out->open(path, specs[i], OIIO::ImageOutput::AppendSubimage))
                << out->geterror();
        ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, pixels[i].data())) << out->geterror();
    }
    ASSERT_TRUE(out->close()) << out->geterror();
}

inline void write_exr(const std::string& path, const TinyPart& part)
{
    write_exr(path, std::vector<TinyPart> { part });
}

// A part with one layer of w x h pixels; the data window at (x, y).
inline TinyPart one_layer_part(TinyLayer layer, int x = 0, int y = 0)
{
    TinyPart p;
    p.x = x, p.y = y;
    p.width = layer.ranks.width, p.height = layer.ranks.height;
    p.full_width = x + p.width, p.full_height = y + p.height;
    p.layers.push_back(std::move(layer));
    return p;
}

// A small deterministic layer: pixel (x, y) holds ranks k of id ids_pool[(x + y + k) % n] and
// coverage decreasing with k. Distinct ids per pixel as long as depth <= n.
inline RankData pattern_ranks(int w, int h, int depth, const std::vector<uint32_t>& pool)
{
    RankData r(w, h, depth);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int k = 0; k < depth; ++k)
                r.set(x, y, k, pool[size_t(x + 2 * y + k) % pool.size()],
                      float(depth - k) / float(depth * (depth + 1) / 2) * (1.f - 0.01f * float(x)));
    return r;
}

}  // namespace idtest
