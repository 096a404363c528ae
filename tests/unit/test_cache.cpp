// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The shared cache (cache.h): file identity, re-rendered files, eviction by bytes, one decode
// for concurrent requests. Mattes are checked against the sampler's in-memory ranks (the truth
// the file was written from), never against a decode captured once.
#include <idmatte/cache.h>

#include <idmatte/file.h>
#include <idmatte/hash.h>
#include <idmatte/matte.h>
#include <idmatte/sampler.h>
#include <idmatte/scene.h>

#include "test_util.h"

#include <OpenImageIO/parallel.h>

#include <atomic>
#include <thread>

using namespace idmatte;
using namespace idtest;

namespace {

SceneObject rect(const std::string& name, double x0, double y0, double x1, double y1)
{
    SceneObject o;
    o.name = name;
    o.shape.type = ShapeType::Rect;
    o.shape.min = { x0, y0 };
    o.shape.max = { x1, y1 };
    return o;
}

Scene scene(int w, int h, std::vector<SceneObject> objects)
{
    Scene s;
    s.width = w;
    s.height = h;
    s.samples = 4;
    s.objects = std::move(objects);
    return s;
}

// The matte of `name` in the CryptoObject layer must equal the truth's, pixel for pixel.
void expect_matte_is(const Layer& layer, const RenderResult& truth, const std::string& name)
{
    const OIIO::ImageBuf got = matte(*layer.ranks(), layer.select(name));
    const LayerRef t = truth.find_layer("CryptoObject");
    const OIIO::ImageBuf want = matte(*t->ranks(), Selection({ hash_name(name) }));
    ASSERT_EQ(got.roi(), want.roi());
    for (int y = got.ybegin(); y < got.yend(); ++y)
        for (int x = got.xbegin(); x < got.xend(); ++x)
            ASSERT_EQ(got.getchannel(x, y, 0, 0), want.getchannel(x, y, 0, 0)) << x << "," << y;
}

// Restores the shared cache's limit when a test ends.
struct SharedLimit {
    size_t saved = Cache::shared()->max_bytes();
    ~SharedLimit() { Cache::shared()->set_max_bytes(saved); }
};

}  // namespace

TEST(Cache, SameIdentitySameFile)
{
    const std::string dir = temp_dir();
    const std::string path = dir + "/a.exr";
    render_to_file(scene(16, 8, { rect("left", 0, 0, 8, 8) }), path);
    const auto cache = Cache::create(size_t(64) << 20);
    const FileRef a = cache->open(path);
    const FileRef b = cache->open(path);
    EXPECT_EQ(a, b);
    EXPECT_EQ(a->identity(), FileIdentity::of(path));
    EXPECT_EQ(cache->stats().decodes, 1u);
    EXPECT_EQ(cache->stats().hits, 1u);
    EXPECT_GT(cache->bytes(), 0u);
    EXPECT_ERROR_WITH(cache->open(dir + "/missing.exr"), "missing.exr", "no such file");
    cache->clear();
    EXPECT_EQ(cache->bytes(), 0u);
    EXPECT_NE(cache->open(path), a);  // cleared: opened again
}

TEST(Cache, ReRenderedInPlaceGivesTheNewMatte)
{
    const std::string path = temp_dir() + "/shot.exr";
    const Scene first = scene(24, 12, { rect("thing", 0, 0, 12, 12) });
    const Scene second = scene(24, 12, { rect("thing", 12, 0, 24, 12) });  // moved right
    const RenderResult truth1 = render(first), truth2 = render(second);
    write_render(truth1, first, path);

    const auto& cache = Cache::shared();
    const FileRef f1 = cache->open(path);
    expect_matte_is(*f1->layer("CryptoObject"), truth1, "thing");
    const auto ranks1 = f1->layer("CryptoObject")->ranks();
    EXPECT_EQ(f1->layer("CryptoObject")->ranks(), ranks1);  // cached

    write_render(truth2, second, path);  // the same path: a new file
    const FileRef f2 = cache->open(path);
    EXPECT_NE(f2, f1);
    EXPECT_NE(f2->identity(), f1->identity());
    expect_matte_is(*f2->layer("CryptoObject"), truth2, "thing");
    EXPECT_NE(f2->layer("CryptoObject")->ranks(), ranks1);
    // The old File's layer never decodes the new pixels as if they were its own.
    EXPECT_ERROR_WITH((void)f1->layer("CryptoObject")->ranks(), path, "changed on disk");
    // A File opened directly (not through the cache) shares the cached ranks of its identity.
    EXPECT_EQ(File::open(path)->layer("CryptoObject")->ranks(),
              f2->layer("CryptoObject")->ranks());
}

TEST(Cache, EvictsLeastRecentlyUsedUnderTheLimit)
{
    SharedLimit restore;
    const std::string dir = temp_dir();
    std::vector<LayerRef> layers;
    for (int i = 0; i < 3; ++i) {
        const std::string path = dir + "/f" + std::to_string(i) + ".exr";
        render_to_file(scene(64, 32, { rect("o" + std::to_string(i), 0, 0, 10.0 + i, 20) }), path);
        layers.push_back(File::open(path)->layer("CryptoObject"));
    }
    const size_t one = size_t(64) * 32 * 6 * (sizeof(uint32_t) + sizeof(float));
    const auto& cache = Cache::shared();
    cache->clear();
    cache->set_max_bytes(2 * one + one / 2);  // room for two layers' ranks
    const auto r0 = layers[0]->ranks();
    layers[1]->ranks();
    EXPECT_EQ(cache->stats().decodes, 2u);
    EXPECT_EQ(cache->stats().evictions, 0u);
    EXPECT_EQ(layers[0]->ranks(), r0);  // a hit: layer 0 is now the most recent
    layers[2]->ranks();                 // evicts layer 1, the least recently used
    EXPECT_EQ(cache->stats().evictions, 1u);
    EXPECT_LE(cache->bytes(), cache->max_bytes());
    EXPECT_EQ(layers[0]->ranks(), r0);
    EXPECT_EQ(cache->stats().decodes, 3u);
    layers[1]->ranks();  // decoded again
    EXPECT_EQ(cache->stats().decodes, 4u);
    EXPECT_EQ(cache->stats().evictions, 2u);
    // Lowering the limit evicts at once; values in use stay valid.
    cache->set_max_bytes(0);
    EXPECT_EQ(cache->bytes(), 0u);
    EXPECT_EQ(r0->id_plane().size(), size_t(64) * 32 * 6);
}

TEST(Cache, ConcurrentRequestsDecodeOnce)
{
    const std::string path = temp_dir() + "/big.exr";
    Scene s = scene(512, 384, { rect("a", 0, 0, 300, 200), rect("b", 200, 100, 512, 384) });
    s.samples = 1;
    render_to_file(s, path);
    const LayerRef layer = File::open(path)->layer("CryptoObject");
    const auto& cache = Cache::shared();
    cache->clear();
    constexpr int n = 6;
    std::vector<std::shared_ptr<const RankImage>> got(n);
    std::atomic<int> ready { 0 };
    std::vector<std::thread> threads;
    for (int i = 0; i < n; ++i)
        threads.emplace_back([&, i] {
            ++ready;
            while (ready < n) {
            }
            got[size_t(i)] = layer->ranks();
        });
    for (auto& t : threads)
        t.join();
    EXPECT_EQ(cache->stats().decodes, 1u);
    EXPECT_EQ(cache->stats().hits, uint64_t(n - 1));
    for (int i = 0; i < n; ++i)
        EXPECT_EQ(got[size_t(i)], got[0]);
}

TEST(Cache, ErrorsAreNotCached)
{
    const std::string dir = temp_dir();
    const std::string path = dir + "/later.exr";
    const auto cache = Cache::create(size_t(1) << 30);
    EXPECT_ERROR_WITH(cache->open(path), path);
    write_text(path, "not an exr");
    EXPECT_ERROR_WITH(cache->open(path), path);
    render_to_file(scene(8, 8, { rect("x", 0, 0, 4, 4) }), path);
    EXPECT_EQ(cache->open(path)->layer_names().size(), 3u);
}

TEST(Cache, RoiRequestsShareTheWholeDecode)
{
    const std::string path = temp_dir() + "/roi.exr";
    render_to_file(scene(40, 30, { rect("x", 5, 5, 30, 20) }), path);
    const LayerRef layer = File::open(path)->layer("CryptoObject");
    const auto& cache = Cache::shared();
    cache->clear();
    const auto part = layer->ranks(OIIO::ROI(3, 17, 4, 9));  // decodes only the region
    EXPECT_EQ(part->roi(), OIIO::ROI(3, 17, 4, 9, 0, 1, 0, 1));
    EXPECT_EQ(cache->stats().decodes, 1u);
    EXPECT_EQ(cache->bytes(), part->bytes());
    const auto all = layer->ranks();
    EXPECT_EQ(cache->stats().decodes, 2u);
    const auto again = layer->ranks(OIIO::ROI(10, 12, 0, 30));  // cropped from the whole
    EXPECT_EQ(cache->stats().decodes, 2u);
    for (int y = 0; y < 30; ++y)
        for (int x = 10; x < 12; ++x)
            for (int k = 0; k < 6; ++k) {
                ASSERT_EQ(again->ids(x, y)[k], all->ids(x, y)[k]);
                ASSERT_EQ(again->coverage(x, y)[k], all->coverage(x, y)[k]);
            }
    EXPECT_ERROR_WITH(layer->ranks(OIIO::ROI(100, 110, 0, 5)), path, "CryptoObject",
                      "does not overlap");
}

TEST(Cache, ManifestsAreSharedByContentNeverByPath)
{
    const std::string dir = temp_dir();
    const Scene shot = scene(16, 8, { rect("shared_hero", 0, 0, 8, 8), rect("shared_prop", 8, 0, 16, 8) });
    const RenderResult truth = render(shot);
    write_render(truth, shot, dir + "/f1.exr");
    write_render(truth, shot, dir + "/f2.exr");  // the next frame: the same manifest
    const auto& cache = Cache::shared();
    const auto before = cache->stats();
    const FileRef f1 = File::open(dir + "/f1.exr"), f2 = File::open(dir + "/f2.exr");
    const Manifest& m1 = f1->layer("CryptoObject")->manifest();
    const Manifest& m2 = f2->layer("CryptoObject")->manifest();
    // (write_render may have read its file back: the parse can predate `before`.)
    EXPECT_LE(cache->stats().manifest_parses, before.manifest_parses + 1);
    EXPECT_GE(cache->stats().manifest_hits, before.manifest_hits + 1);
    EXPECT_EQ(&m1.entries(), &m2.entries());  // one parse, shared
    EXPECT_TRUE(m1 == m2);
    EXPECT_EQ(m2.find_id("shared_hero"), std::optional<uint32_t>(hash_name("shared_hero")));

    // f1 re-rendered with an object renamed: its manifest is parsed again, and says so.
    const Scene renamed = scene(16, 8, { rect("shared_hero", 0, 0, 8, 8), rect("shared_prop_v2", 8, 0, 16, 8) });
    write_render(render(renamed), renamed, dir + "/f1.exr");
    const FileRef again = File::open(dir + "/f1.exr");
    const Manifest& m3 = again->layer("CryptoObject")->manifest();
    EXPECT_NE(&m3.entries(), &m1.entries());
    EXPECT_TRUE(m3.find_id("shared_prop_v2").has_value());
    EXPECT_FALSE(m3.find_id("shared_prop").has_value());
    EXPECT_TRUE(m2.find_id("shared_prop").has_value());  // what f2 said is unchanged
}

TEST(Cache, ManifestOfAnotherTextIsNeverServed)
{
    const auto cache = Cache::create(size_t(64) << 20);
    const auto a = cache->manifest(R"({"a":"13851a76"})");
    const auto b = cache->manifest(R"({"a":"13851a76"})");
    const auto c = cache->manifest(R"({"b":"13851a76"})");
    EXPECT_EQ(a, b);
    EXPECT_NE(a, c);
    EXPECT_TRUE(c->manifest.find_id("b").has_value());
    EXPECT_EQ(cache->stats().manifest_parses, 2u);
    EXPECT_EQ(cache->stats().manifest_hits, 1u);
    // Counted apart: a manifest is neither a rank decode nor a file open.
    EXPECT_EQ(cache->stats().decodes, 0u);
    EXPECT_EQ(cache->stats().hits, 0u);
    EXPECT_ERROR_WITH((void)cache->manifest("[1]"), "manifest", "array");
    cache->set_max_bytes(0);  // bounded: evicted like everything else
    EXPECT_EQ(cache->bytes(), 0u);
}
