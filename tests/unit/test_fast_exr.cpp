// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The rank decoder (built against its private static OpenEXR 3.3 when IDMATTE_FAST_EXR is on)
// and OpenImageIO (Debian's shared OpenEXR 3.1) read the same files in ONE process, and agree
// bit for bit. Under the sanitizer build (make sanitize) this is the check that the two
// OpenEXR copies do not interpose each other's symbols: a call bound to the wrong copy would
// read the other's structures and fail here, or in ASan.
#include <idmatte/file.h>
#include <idmatte/hash.h>
#include <idmatte/rank_image.h>

#include "test_util.h"

#include <OpenImageIO/imageio.h>

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

using namespace idmatte;

namespace {

// Every layer of `path`: Layer::ranks against OpenImageIO's read of the same channels,
// interleaved in turn (decoder, OIIO, decoder...) so both OpenEXR copies are live together.
void expect_same_as_oiio(const std::string& path)
{
    const FileRef f = File::open(path);
    ASSERT_FALSE(f->layers().empty()) << path;
    for (const LayerRef& L : f->layers()) {
        SCOPED_TRACE(path + ": " + L->name());
        auto in = OIIO::ImageInput::open(path);
        ASSERT_TRUE(in) << OIIO::geterror();
        const OIIO::ImageSpec spec = in->spec(L->subimage(), 0);
        std::vector<float> all(size_t(spec.image_pixels()) * size_t(spec.nchannels));
        ASSERT_TRUE(in->read_image(L->subimage(), 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT,
                                   all.data()))
            << in->geterror();
        in->close();
        for (int nthreads : { 1, 2 }) {
            const auto ranks = L->ranks(nthreads);
            ASSERT_EQ(ranks->depth(), L->depth());
            ASSERT_EQ(ranks->roi().width(), spec.width);
            ASSERT_EQ(ranks->roi().height(), spec.height);
            for (int y = 0; y < spec.height; ++y)
                for (int x = 0; x < spec.width; ++x) {
                    const uint32_t* ids = ranks->ids(spec.x + x, spec.y + y);
                    const float* cov = ranks->coverage(spec.x + x, spec.y + y);
                    const float* raw = all.data()
                                       + (size_t(y) * size_t(spec.width) + size_t(x))
                                             * size_t(spec.nchannels);
                    for (int k = 0; k < L->depth(); ++k) {
                        const RankChannels& rc = L->info().ranks[size_t(k)];
                        uint32_t id_bits, cov_bits, got_cov;
                        std::memcpy(&id_bits, raw + rc.id, 4);
                        std::memcpy(&cov_bits, raw + rc.coverage, 4);
                        std::memcpy(&got_cov, &cov[k], 4);
                        ASSERT_EQ(ids[k], id_bits) << "id at " << x << "," << y << " rank " << k;
                        ASSERT_EQ(got_cov, cov_bits) << "coverage at " << x << "," << y << " rank " << k;
                    }
                }
        }
    }
}

idtest::TinyLayer layer(const std::string& name, int w, int h, int depth)
{
    std::vector<uint32_t> pool;
    for (int i = 0; i < 37; ++i)
        pool.push_back(hash_name("n" + std::to_string(i)));
    idtest::TinyLayer L;
    L.name = name;
    L.ranks = idtest::pattern_ranks(w, h, depth, pool);
    return L;
}

}  // namespace

TEST(FastDecode, FixturesSameAsOpenImageIO)
{
    for (const char* name : { "cornellBox_CryptoWildcard.0001.exr", "multichannel.exr",
                              "special_chars.exr", "sidecar_manifest.exr" })
        expect_same_as_oiio(idtest::psyop(name));
}

TEST(FastDecode, ScanlineTiledMultipartWindowSameAsOpenImageIO)
{
    const std::string dir = idtest::temp_dir();
    // Scanlines, a data window off the origin inside a larger display window, odd depth.
    idtest::TinyPart scan = idtest::one_layer_part(layer("CryptoObject", 67, 41, 5), -9, 13);
    scan.full_width = 120, scan.full_height = 90, scan.beauty = true;
    idtest::write_exr(dir + "/scan.exr", scan);
    expect_same_as_oiio(dir + "/scan.exr");
    // Tiles that do not divide the window, two layers in one part.
    idtest::TinyPart tiled = idtest::one_layer_part(layer("CryptoObject", 70, 45, 6));
    tiled.layers.push_back(layer("CryptoMaterial", 70, 45, 3));
    tiled.tile = 16;
    idtest::write_exr(dir + "/tiled.exr", tiled);
    expect_same_as_oiio(dir + "/tiled.exr");
    // Two parts: the decoder reads the second part's channels, not the first's.
    idtest::TinyPart a = idtest::one_layer_part(layer("A.CryptoObject", 33, 20, 2));
    a.part_name = "a";
    idtest::TinyPart b = idtest::one_layer_part(layer("B.CryptoObject", 50, 31, 8), 4, 2);
    b.part_name = "b";
    a.full_width = b.full_width = 60, a.full_height = b.full_height = 40;  // one display window
    idtest::write_exr(dir + "/parts.exr", std::vector<idtest::TinyPart> { a, b });
    expect_same_as_oiio(dir + "/parts.exr");
}
