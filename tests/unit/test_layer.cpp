// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Layers from memory (Layer::from_imagebuf): the same discovery rules and the same mattes as a
// layer opened from the file the pixels came from, and ranks over a ROI.
#include <idmatte/file.h>

#include <idmatte/hash.h>
#include <idmatte/matte.h>

#include "test_util.h"

#include <OpenImageIO/imagebuf.h>

using namespace idmatte;
using namespace idtest;

namespace {

void expect_same_ranks(const RankImage& a, const RankImage& b)
{
    ASSERT_EQ(a.roi(), b.roi());
    ASSERT_EQ(a.depth(), b.depth());
    ASSERT_EQ(a.display_window(), b.display_window());
    ASSERT_TRUE(idtest::same_planes(a, b));
}

void expect_same_mattes(const Layer& from_file, const Layer& from_memory)
{
    EXPECT_EQ(from_memory.name(), from_file.name());
    EXPECT_EQ(from_memory.depth(), from_file.depth());
    EXPECT_EQ(from_memory.hash(), from_file.hash());
    EXPECT_EQ(from_memory.manifest(), from_file.manifest());
    expect_same_ranks(*from_file.ranks(), *from_memory.ranks());
    size_t n = 0;
    for (const Manifest::Entry& e : from_file.manifest().entries()) {
        if (n++ == 20)
            break;
        const std::string entry = escape_name(e.name);
        const OIIO::ImageBuf a = matte(*from_file.ranks(), from_file.select(entry));
        const OIIO::ImageBuf b = matte(*from_memory.ranks(), from_memory.select(entry));
        ASSERT_EQ(a.roi(), b.roi());
        ASSERT_EQ(std::memcmp(a.localpixels(), b.localpixels(),
                              size_t(a.spec().image_bytes())), 0) << e.name;
    }
}

TinyLayer layer_of(const std::string& name, int w, int h, int depth)
{
    TinyLayer L;
    L.name = name;
    L.ranks = pattern_ranks(w, h, depth, { hash_name("a"), hash_name("b"), 0u, hash_name("c"),
                                           hash_name("d"), hash_name("e"), hash_name("f") });
    L.manifest = Manifest(std::vector<Manifest::Entry> {
                              { "a", hash_name("a") }, { "b", hash_name("b") },
                              { "c", hash_name("c") }, { "d", hash_name("d") } })
                     .to_json();
    return L;
}

}  // namespace

TEST(FromImageBuf, FixturesGiveTheMattesOfTheFile)
{
    for (const char* name : { "cornellBox_CryptoWildcard.0001.exr", "multichannel.exr",
                              "special_chars.exr", "sidecar_manifest.exr" }) {
        SCOPED_TRACE(name);
        const std::string path = psyop(name);
        const FileRef file = File::open(path);
        for (const LayerRef& L : file->layers()) {
            SCOPED_TRACE(L->name());
            OIIO::ImageBuf buf(path, L->subimage(), 0);
            ASSERT_TRUE(buf.read(L->subimage(), 0, true)) << buf.geterror();
            const LayerRef M = Layer::from_imagebuf(buf, L->name());
            expect_same_mattes(*L, *M);
        }
    }
}

TEST(FromImageBuf, DataWindowAndOddDepthInMemory)
{
    // A buffer built in code: no file behind it at all.
    const std::string dir = temp_dir();
    TinyLayer L = layer_of("CryptoObject", 13, 9, 5);
    TinyPart part = one_layer_part(L, 4, 3);
    part.full_width = 30, part.full_height = 20;
    std::vector<float> pixels;
    const OIIO::ImageSpec spec = part_spec(part, pixels);
    OIIO::ImageSpec mem = spec;
    mem.channelformats.clear();
    OIIO::ImageBuf buf(mem, pixels.data());
    const LayerRef M = Layer::from_imagebuf(buf, "CryptoObject");
    EXPECT_EQ(M->depth(), 5);
    EXPECT_EQ(M->data_window(), OIIO::ROI(4, 17, 3, 12));
    EXPECT_EQ(M->display_window(), OIIO::ROI(0, 30, 0, 20));
    const auto r = M->ranks();
    for (int y = 0; y < 9; ++y)
        for (int x = 0; x < 13; ++x)
            for (int k = 0; k < 5; ++k) {
                ASSERT_EQ(r->ids(4 + x, 3 + y)[k], L.ranks.ids[L.ranks.at(x, y, k)]);
                ASSERT_EQ(r->coverage(4 + x, 3 + y)[k], L.ranks.cov[L.ranks.at(x, y, k)]);
            }
    // The same file on disk gives the same layer.
    write_exr(dir + "/same.exr", part);
    expect_same_mattes(*File::open(dir + "/same.exr")->layer("CryptoObject"), *M);
    // A ROI of a memory layer is its crop.
    const auto sub = M->ranks(OIIO::ROI(6, 9, 5, 12));
    EXPECT_EQ(sub->roi(), OIIO::ROI(6, 9, 5, 12, 0, 1, 0, 1));
    for (int y = 5; y < 12; ++y)
        for (int x = 6; x < 9; ++x)
            for (int k = 0; k < 5; ++k)
                ASSERT_EQ(sub->ids(x, y)[k], r->ids(x, y)[k]);
    EXPECT_EQ(M->ranks(), r);  // the whole window is the layer's own ranks
}

TEST(FromImageBuf, SameRulesAsFiles)
{
    const std::string dir = temp_dir();
    TinyPart part = one_layer_part(layer_of("view.CryptoObject", 4, 3, 6));
    part.layers.push_back(layer_of("view.CryptoMaterial", 4, 3, 2));
    write_exr(dir + "/two.exr", part);
    OIIO::ImageBuf buf(dir + "/two.exr");
    EXPECT_EQ(Layer::from_imagebuf(buf, "CryptoMaterial")->name(), "view.CryptoMaterial");
    EXPECT_ERROR_WITH(Layer::from_imagebuf(buf, "CryptoAsset"), "two.exr", "no layer",
                      "view.CryptoMaterial, view.CryptoObject");
    EXPECT_ERROR_WITH(Layer::from_imagebuf(buf), "two.exr", "several layers");

    // Half ids are refused as in a file: whether stored so in the file the buffer was read
    // from, or held so in memory.
    TinyLayer half = layer_of("CryptoObject", 4, 3, 2);
    half.half_ids = true;
    write_exr(dir + "/half.exr", one_layer_part(half));
    OIIO::ImageBuf hb(dir + "/half.exr");
    ASSERT_TRUE(hb.read(0, 0, true, OIIO::TypeDesc::FLOAT));
    const LayerRef H = Layer::from_imagebuf(hb, "CryptoObject");
    EXPECT_ERROR_WITH(H->ranks(), "CryptoObject", "half");
    OIIO::ImageBuf in_half(hb.spec());
    OIIO::ImageSpec hs = hb.spec();
    hs.set_format(OIIO::TypeDesc::HALF);
    hs.channelformats.clear();
    in_half.reset(hs);
    EXPECT_ERROR_WITH(Layer::from_imagebuf(in_half, "CryptoObject")->ranks(), "half");

    // No metadata: the same message as File::open.
    OIIO::ImageBuf plain(OIIO::ImageSpec(4, 4, 4, OIIO::TypeDesc::FLOAT));
    EXPECT_ERROR_WITH(Layer::from_imagebuf(plain, "CryptoObject"), "ImageBuf",
                      "no Cryptomatte layers");
    EXPECT_ERROR_WITH(Layer::from_imagebuf(OIIO::ImageBuf(), "CryptoObject"), "holds no image");
}
