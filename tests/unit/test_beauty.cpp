// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// read_beauty and premultiply: the pixels of files written here with known values (scanline
// and tiled, with and without alpha, multi-part), ROIs that cut tiles, the part chosen, errors.
#include <idmatte/beauty.h>
#include <idmatte/file.h>
#include <idmatte/hash.h>

#include "test_util.h"

#include <OpenImageIO/imagebufalgo.h>

#include <filesystem>

using namespace idmatte;
using namespace idtest;

namespace {

// The beauty value of channel c at image pixel (x, y) of a part tagged `tag`.
float value(int x, int y, int c, float tag) { return tag + 0.25f * float(c) + 0.01f * float(x) + 0.001f * float(y); }

struct BeautyPart {
    TinyPart part;
    bool alpha = true;
    bool rgb = true;
    float tag = 0.f;
};

// A part: the rank channels of `part` (one layer) behind R, G, B (and A) of value().
OIIO::ImageSpec beauty_spec(const BeautyPart& bp, std::vector<float>& pixels)
{
    std::vector<float> ranks;
    const OIIO::ImageSpec rspec = part_spec(bp.part, ranks);
    OIIO::ImageSpec spec = rspec;
    std::vector<std::string> names;
    if (bp.rgb)
        names = { "R", "G", "B" };
    if (bp.rgb && bp.alpha)
        names.push_back("A");
    const int nb = int(names.size());
    names.insert(names.end(), rspec.channelnames.begin(), rspec.channelnames.end());
    spec.channelnames = names;
    spec.nchannels = int(names.size());
    spec.channelformats.assign(size_t(spec.nchannels), OIIO::TypeDesc::FLOAT);
    spec.alpha_channel = bp.alpha && bp.rgb ? 3 : -1;
    pixels.assign(size_t(spec.width) * spec.height * spec.nchannels, 0.f);
    for (int y = 0; y < spec.height; ++y)
        for (int x = 0; x < spec.width; ++x) {
            float* px = pixels.data() + (size_t(y) * spec.width + x) * spec.nchannels;
            for (int c = 0; c < nb; ++c)
                px[c] = value(spec.x + x, spec.y + y, c, bp.tag);
            const float* r = ranks.data() + (size_t(y) * spec.width + x) * rspec.nchannels;
            std::copy(r, r + rspec.nchannels, px + nb);
        }
    return spec;
}

void write_parts(const std::string& path, const std::vector<BeautyPart>& parts)
{
    std::vector<std::vector<float>> pixels(parts.size());
    std::vector<OIIO::ImageSpec> specs;
    for (size_t i = 0; i < parts.size(); ++i)
        specs.push_back(beauty_spec(parts[i], pixels[i]));
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out->open(path, int(specs.size()), specs.data())) << out->geterror();
    for (size_t i = 0; i < parts.size(); ++i) {
        if (i > 0)
            ASSERT_TRUE(out->open(path, specs[i], OIIO::ImageOutput::AppendSubimage));
        ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, pixels[i].data())) << out->geterror();
    }
    ASSERT_TRUE(out->close());
}

BeautyPart part_of(const std::string& layer, int w, int h, int x0, int y0, float tag, int tile = 0)
{
    TinyLayer L { layer, pattern_ranks(w, h, 2, { hash_name("a"), hash_name("b") }) };
    BeautyPart bp;
    bp.part = one_layer_part(L, x0, y0);
    bp.part.full_width = x0 + w + 5, bp.part.full_height = y0 + h + 3;
    bp.part.tile = tile;
    bp.part.part_name = layer;
    bp.tag = tag;
    return bp;
}

// Every pixel of `buf` against value() (A = 1 when `alpha` is false).
void expect_values(const OIIO::ImageBuf& buf, float tag, bool alpha)
{
    ASSERT_EQ(buf.nchannels(), 4);
    EXPECT_EQ(buf.spec().format, OIIO::TypeDesc::FLOAT);
    EXPECT_EQ(buf.spec().alpha_channel, 3);
    EXPECT_EQ(buf.spec().channelnames, (std::vector<std::string> { "R", "G", "B", "A" }));
    int bad = 0;
    for (OIIO::ImageBuf::ConstIterator<float> it(buf); !it.done(); ++it)
        for (int c = 0; c < 4; ++c) {
            const float want = (c == 3 && !alpha) ? 1.f : value(it.x(), it.y(), c, tag);
            bad += it[c] != want;
        }
    EXPECT_EQ(bad, 0);
}

}  // namespace

TEST(ReadBeauty, ScanlineWholeAndRoi)
{
    const std::string path = temp_dir() + "/b.exr";
    write_parts(path, { part_of("Obj", 13, 9, 3, 2, 0.f) });
    const FileRef f = File::open(path);
    const OIIO::ImageBuf all = read_beauty(*f);
    EXPECT_EQ(all.roi(), OIIO::ROI(3, 16, 2, 11, 0, 1, 0, 4));
    EXPECT_EQ(all.roi_full(), OIIO::ROI(0, 21, 0, 14, 0, 1, 0, 4));
    expect_values(all, 0.f, true);
    // A region partly outside the data window is clipped to it.
    const OIIO::ImageBuf part = read_beauty(*f, OIIO::ROI(5, 40, 4, 7), 1);
    EXPECT_EQ(part.roi(), OIIO::ROI(5, 16, 4, 7, 0, 1, 0, 4));
    expect_values(part, 0.f, true);
}

TEST(ReadBeauty, TiledRoiCuttingTiles)
{
    const std::string path = temp_dir() + "/t.exr";
    write_parts(path, { part_of("Obj", 37, 21, 1, 2, 0.f, 16) });
    const FileRef f = File::open(path);
    expect_values(read_beauty(*f), 0.f, true);
    const OIIO::ImageBuf r = read_beauty(*f, OIIO::ROI(10, 30, 9, 20));
    EXPECT_EQ(r.roi(), OIIO::ROI(10, 30, 9, 20, 0, 1, 0, 4));
    expect_values(r, 0.f, true);
}

TEST(ReadBeauty, NoAlphaIsOpaque)
{
    const std::string path = temp_dir() + "/rgb.exr";
    BeautyPart bp = part_of("Obj", 5, 4, 0, 0, 0.f);
    bp.alpha = false;
    write_parts(path, { bp });
    expect_values(read_beauty(*File::open(path)), 0.f, false);
}

TEST(ReadBeauty, PartChoice)
{
    // Part 0 has no beauty, parts 1 and 2 each have their own.
    const std::string path = temp_dir() + "/mp.exr";
    BeautyPart p0 = part_of("L0", 6, 5, 0, 0, 0.f);
    p0.rgb = false;
    write_parts(path, { p0, part_of("L1", 6, 5, 0, 0, 10.f), part_of("L2", 6, 5, 0, 0, 20.f) });
    const FileRef f = File::open(path);
    expect_values(read_beauty(*f), 10.f, true);                 // the first part with R, G, B
    expect_values(read_beauty(*f, *f->layer("L2")), 20.f, true);  // the layer's own part
    expect_values(read_beauty(*f, *f->layer("L0")), 10.f, true);  // its part has none
}

TEST(ReadBeauty, Errors)
{
    const std::string dir = temp_dir();
    BeautyPart none = part_of("Obj", 4, 4, 0, 0, 0.f);
    none.rgb = false;
    write_parts(dir + "/none.exr", { none });
    EXPECT_ERROR_WITH(read_beauty(*File::open(dir + "/none.exr")), dir + "/none.exr",
                      "no beauty channels R, G, B");
    write_parts(dir + "/b.exr", { part_of("Obj", 8, 8, 0, 0, 0.f) });
    const FileRef f = File::open(dir + "/b.exr");
    EXPECT_ERROR_WITH(read_beauty(*f, OIIO::ROI(100, 110, 0, 4)), dir + "/b.exr",
                      "outside the beauty's data window");
    // The pixels go away after the headers were read: a one-line error naming the file.
    std::filesystem::resize_file(dir + "/b.exr", std::filesystem::file_size(dir + "/b.exr") / 2);
    EXPECT_ERROR_WITH(read_beauty(*f), dir + "/b.exr");
    std::filesystem::remove(dir + "/b.exr");
    EXPECT_ERROR_WITH(read_beauty(*f), dir + "/b.exr", "cannot open");
}

TEST(Premultiply, BeautyTimesMatte)
{
    const std::string path = temp_dir() + "/b.exr";
    write_parts(path, { part_of("Obj", 7, 5, 2, 1, 0.f) });
    const OIIO::ImageBuf rgba = read_beauty(*File::open(path));
    OIIO::ImageSpec ms(7, 5, 1, OIIO::TypeDesc::FLOAT);
    ms.x = 2, ms.y = 1;
    OIIO::ImageBuf matte(ms);
    for (OIIO::ImageBuf::Iterator<float> it(matte); !it.done(); ++it)
        it[0] = float((it.x() + it.y()) % 3) * 0.5f;
    const OIIO::ImageBuf out = premultiply(rgba, matte);
    EXPECT_EQ(out.spec().alpha_channel, 3);
    EXPECT_EQ(out.roi_full(), rgba.roi_full());
    int bad = 0;
    for (OIIO::ImageBuf::ConstIterator<float> it(out); !it.done(); ++it)
        for (int c = 0; c < 4; ++c)
            bad += it[c] != value(it.x(), it.y(), c, 0.f) * float((it.x() + it.y()) % 3) * 0.5f;
    EXPECT_EQ(bad, 0);
    EXPECT_ERROR_WITH(premultiply(matte, matte), "premultiply", "RGBA");
}
