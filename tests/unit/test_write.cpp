// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// write_output / write_matte / write_colour / write_premultiplied / write_decrypt: headers,
// layouts and pixel values of the files, read back with OpenImageIO and compared with values
// the test computes itself (the sRGB formula, 16-bit quantisation, the decrypt's mattes).
#include <idmatte/decrypt.h>
#include <idmatte/file.h>
#include <idmatte/file_names.h>
#include <idmatte/hash.h>
#include <idmatte/manifest.h>
#include <idmatte/matte.h>
#include <idmatte/matte_list.h>
#include <idmatte/write.h>

#include "test_util.h"

#include <OpenImageIO/imagebufalgo.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

using namespace idmatte;
using namespace idtest;
namespace fs = std::filesystem;

namespace {

std::string read_bytes(const std::string& path)
{
    std::ifstream f(path, std::ios::binary);
    return { std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>() };
}

double srgb(double v) { return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055; }

struct Source {
    std::string dir;
    FileRef file;
    LayerRef layer;
};

// A 4x3 layer at (2, 1) in a 8x6 display window, names a, b and "c\xff" (not UTF-8).
Source source()
{
    ::unsetenv("OCIO");
    Source s;
    s.dir = temp_dir();
    const uint32_t a = hash_name("a"), b = hash_name("b"), c = hash_name("c\xff");
    TinyLayer L { "Obj", pattern_ranks(4, 3, 2, { a, b }) };
    L.ranks.set(3, 2, 0, c, 0.75f);
    L.manifest = "{\"a\":\"" + id_hex(a) + "\",\"b\":\"" + id_hex(b) + "\",\"c\xff\":\"" + id_hex(c) + "\"}";
    TinyPart p = one_layer_part(L, 2, 1);
    p.full_width = 8, p.full_height = 6;
    write_exr(s.dir + "/in.exr", p);
    s.file = File::open(s.dir + "/in.exr");
    s.layer = s.file->layer("Obj");
    return s;
}

struct Read {
    OIIO::ImageSpec spec;
    std::vector<float> pixels;
    float at(int x, int y, int c) const
    {
        return pixels[(size_t(y - spec.y) * spec.width + size_t(x - spec.x)) * spec.nchannels + c];
    }
};

Read read(const std::string& path)
{
    Read r;
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in) << OIIO::geterror();
    if (!in)
        return r;
    r.spec = in->spec();
    r.pixels.resize(r.spec.image_pixels() * size_t(r.spec.nchannels));
    EXPECT_TRUE(in->read_image(0, 0, 0, r.spec.nchannels, OIIO::TypeDesc::FLOAT, r.pixels.data()));
    return r;
}

// A one-row RGBA image in the layer's data window.
OIIO::ImageBuf rgba_image(const Layer& layer, float r, float g, float b, float a)
{
    OIIO::ImageSpec spec(4, 3, 4, OIIO::TypeDesc::FLOAT);
    spec.x = 2, spec.y = 1, spec.full_width = 8, spec.full_height = 6;
    spec.channelnames = { "R", "G", "B", "A" };
    spec.alpha_channel = 3;
    OIIO::ImageBuf buf(spec);
    const float px[4] = { r, g, b, a };
    for (int y = 1; y < 4; ++y)
        for (int x = 2; x < 6; ++x)
            buf.setpixel(x, y, px, 4);
    (void)layer;
    return buf;
}

}  // namespace

// The compression every front end checks (CLI -o:compression=, Python's outputs, the sampler).
TEST(ExrCompression, NamesLevelsAndLossyCodecs)
{
    const ExrCompression zip = parse_exr_compression("ZIP:1", "ctx");
    EXPECT_EQ(zip.name, "zip");
    EXPECT_EQ(zip.level, "1");
    EXPECT_FALSE(zip.lossy);
    EXPECT_TRUE(parse_exr_compression("zips", "ctx").level.empty());
    EXPECT_TRUE(parse_exr_compression("dwaa:45", "ctx").lossy);
    EXPECT_TRUE(parse_exr_compression("pxr24", "ctx").lossy);
    for (const char* ok : { "none", "rle", "zips:9", "piz", "b44a", "dwab:2.5" })
        EXPECT_NO_THROW(parse_exr_compression(ok, "ctx")) << ok;
    EXPECT_ERROR_WITH(parse_exr_compression("pizz", "ctx"), "ctx: unknown EXR compression 'pizz'",
                      "did you mean 'piz'?");
    for (const char* bad : { "zip:0", "zip:10", "zip:", "zips:fast" })
        EXPECT_ERROR_WITH(parse_exr_compression(bad, "ctx"), "ctx: the zip level is 1 to 9");
    EXPECT_ERROR_WITH(parse_exr_compression("dwaa:0", "ctx"), "positive number");
    EXPECT_ERROR_WITH(parse_exr_compression("rle:2", "ctx"), "'rle' takes no level");
    EXPECT_EQ(exact_exr_compression("zip:4", "ctx").level, "4");
    EXPECT_ERROR_WITH(exact_exr_compression("DWAA:45", "out.exr"),
                      "out.exr: compression 'DWAA:45' is lossy");
}

TEST(WriteMatte, ExrHeaderAndPixels)
{
    const Source s = source();
    const std::string text = format_list({ "a", "b*" });
    const OIIO::ImageBuf m = matte(*s.layer->ranks(), s.layer->select(text));
    OutputOptions o;
    o.attributes.attribute("idmatte/inverted", 1);
    ASSERT_TRUE(write_matte(m, *s.layer, text, s.dir + "/m.exr", o));
    const Read r = read(s.dir + "/m.exr");
    EXPECT_EQ(r.spec.get_string_attribute("idmatte/matte_list"), text);
    EXPECT_EQ(r.spec.get_string_attribute("idmatte/layer"), "Obj");
    EXPECT_EQ(r.spec.get_string_attribute("idmatte/source"), s.dir + "/in.exr");
    EXPECT_EQ(r.spec.get_int_attribute("idmatte/inverted"), 1);
    EXPECT_EQ(r.spec.format, OIIO::TypeDesc::FLOAT);
    EXPECT_EQ(r.spec.x, 2);
    EXPECT_EQ(r.spec.full_width, 8);
    EXPECT_EQ(r.spec.find_attribute("cryptomatte/" + layer_key("Obj") + "/name"), nullptr);
    for (int y = 1; y < 4; ++y)
        for (int x = 2; x < 6; ++x)
            EXPECT_EQ(r.at(x, y, 0), m.getchannel(x, y, 0, 0));
    // keep_metadata declares the layer again; an existing file is kept when asked.
    o.keep_metadata = true;
    ASSERT_TRUE(write_matte(m, *s.layer, text, s.dir + "/k.exr", o));
    const Read k = read(s.dir + "/k.exr");
    EXPECT_EQ(k.spec.get_string_attribute("cryptomatte/" + layer_key("Obj") + "/manifest"),
              s.layer->manifest().to_json());
    std::vector<std::string> kept;
    o.kept = &kept;
    EXPECT_FALSE(write_matte(m, *s.layer, "other", s.dir + "/k.exr", o));
    EXPECT_EQ(kept, std::vector<std::string> { s.dir + "/k.exr" });
    EXPECT_EQ(read(s.dir + "/k.exr").spec.get_string_attribute("idmatte/matte_list"), text);
}

// Data must come back as written: write_output refuses a lossy codec for it, whoever calls;
// a colour image may use one.
TEST(WriteMatte, LossyCompressionIsRefusedForDataOnly)
{
    const Source s = source();
    const OIIO::ImageBuf m = matte(*s.layer->ranks(), s.layer->select("a"));
    OutputOptions lossy;
    lossy.compression = "dwaa:45";
    EXPECT_ERROR_WITH(write_matte(m, *s.layer, "a", s.dir + "/m.exr", lossy),
                      s.dir + "/m.exr: compression 'dwaa:45' is lossy");
    EXPECT_FALSE(fs::exists(s.dir + "/m.exr"));
    OIIO::ImageBuf rgb = rgba_image(*s.layer, 0.2f, 0.05f, 0.8f, 1.f);
    const int first3[3] = { 0, 1, 2 };
    rgb = OIIO::ImageBufAlgo::channels(rgb, 3, first3);
    ASSERT_TRUE(write_colour(rgb, *s.layer, s.dir + "/c.exr", lossy));
    EXPECT_EQ(read(s.dir + "/c.exr").spec.get_string_attribute("compression").substr(0, 4), "dwaa");
}

TEST(WriteMatte, PngIsDataInTheDisplayWindow)
{
    const Source s = source();
    const OIIO::ImageBuf m = matte(*s.layer->ranks(), s.layer->select("a"));
    write_matte(m, *s.layer, "a", s.dir + "/m.png");
    const Read r = read(s.dir + "/m.png");
    EXPECT_EQ(r.spec.format, OIIO::TypeDesc::UINT16);
    EXPECT_EQ(r.spec.width, 8);
    EXPECT_EQ(r.spec.height, 6);
    for (int y = 0; y < 6; ++y)
        for (int x = 0; x < 8; ++x) {
            const bool inside = x >= 2 && x < 6 && y >= 1 && y < 4;
            const float want = inside ? m.getchannel(x, y, 0, 0) : 0.f;
            EXPECT_NEAR(r.at(x, y, 0), std::round(want * 65535.0) / 65535.0, 1e-6);  // no transform
        }
}

TEST(WriteColour, PngThroughTheDefaultView)
{
    const Source s = source();
    OIIO::ImageBuf rgb = rgba_image(*s.layer, 0.2f, 0.05f, 0.8f, 1.f);
    const int first3[3] = { 0, 1, 2 };
    rgb = OIIO::ImageBufAlgo::channels(rgb, 3, first3);
    write_colour(rgb, *s.layer, s.dir + "/c.png");
    const Read r = read(s.dir + "/c.png");
    EXPECT_EQ(r.spec.get_string_attribute("idmatte/layer"), "Obj");
    EXPECT_EQ(r.spec.find_attribute("idmatte/matte_list"), nullptr);
    const double v[3] = { 0.2, 0.05, 0.8 };
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(r.at(3, 2, c), srgb(v[c]), 3.0 / 65535);
        EXPECT_EQ(r.at(0, 0, c), 0.f);
    }
    // Float EXR holds scene-linear colour; colorspace "none" writes the values as they are.
    write_colour(rgb, *s.layer, s.dir + "/c.exr");
    EXPECT_EQ(read(s.dir + "/c.exr").at(3, 2, 0), 0.2f);
    OutputOptions none;
    none.colorspace = "none";
    write_colour(rgb, *s.layer, s.dir + "/n.png", none);
    EXPECT_NEAR(read(s.dir + "/n.png").at(3, 2, 0), 0.2, 1.0 / 65535);
    OutputOptions bad;
    bad.colorspace = "Nowhere";
    EXPECT_ERROR_WITH(write_colour(rgb, *s.layer, s.dir + "/b.png", bad), s.dir + "/b.png",
                      "Nowhere");
}

TEST(WritePremultiplied, PngUnpremultipliesAroundTheView)
{
    const Source s = source();
    // Straight colour (0.4, 0.2, 0.1) at alpha 0.5, stored premultiplied.
    const OIIO::ImageBuf rgba = rgba_image(*s.layer, 0.2f, 0.1f, 0.05f, 0.5f);
    write_premultiplied(rgba, *s.layer, "a", s.dir + "/p.png");
    const Read r = read(s.dir + "/p.png");
    EXPECT_EQ(r.spec.get_string_attribute("idmatte/image"), "premult");
    EXPECT_EQ(r.spec.get_string_attribute("idmatte/matte_list"), "a");
    const double straight[3] = { 0.4, 0.2, 0.1 };
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(r.at(3, 2, c), 0.5 * srgb(straight[c]), 3.0 / 65535);
    EXPECT_NEAR(r.at(3, 2, 3), 0.5, 1.0 / 65535);
}

TEST(WriteDecrypt, OneFile)
{
    const Source s = source();
    const auto ranks = s.layer->ranks();
    const std::vector<SparseMatte> mattes = decrypt(*ranks, s.layer->manifest());
    const std::string path = s.dir + "/d.exr";
    EXPECT_EQ(write_decrypt(mattes, ranks->roi(), ranks->display_window(), *s.layer, path, false),
              std::vector<std::string> { path });
    const Read r = read(path);
    // The manifest byte for byte: the non-UTF-8 name survives.
    const std::string a = id_hex(hash_name("a")), b = id_hex(hash_name("b")),
                      c = id_hex(hash_name("c\xff"));
    EXPECT_EQ(r.spec.get_string_attribute("idmatte/manifest"),
              "{\"a\":\"" + a + "\",\"b\":\"" + b + "\",\"c\xff\":\"" + c + "\"}");
    EXPECT_EQ(r.spec.get_string_attribute("idmatte/layer"), "Obj");
    const nlohmann::json channels = nlohmann::json::parse(r.spec.get_string_attribute("idmatte/channel_names"));
    EXPECT_EQ(channels["a"], "a");
    EXPECT_EQ(channels["b"], "b");
    EXPECT_TRUE(channels.contains("c_"));
    ASSERT_EQ(r.spec.nchannels, 3);
    for (int ch = 0; ch < 3; ++ch) {
        const std::string name = r.spec.channelnames[size_t(ch)];
        const std::string real = name == "c_" ? "c\xff" : name;
        const OIIO::ImageBuf want = matte(*ranks, s.layer->select(std::vector<std::string> { escape_name(real) }));
        for (int y = 1; y < 4; ++y)
            for (int x = 2; x < 6; ++x)
                EXPECT_EQ(r.at(x, y, ch), want.getchannel(x, y, 0, 0)) << name;
    }
    EXPECT_ERROR_WITH(write_decrypt(mattes, ranks->roi(), ranks->display_window(), *s.layer,
                                    s.dir + "/d.png", false),
                      s.dir + "/d.png", "split");
}

TEST(WriteDecrypt, Split)
{
    const Source s = source();
    const auto ranks = s.layer->ranks();
    const std::vector<SparseMatte> mattes = decrypt(*ranks, s.layer->manifest());
    const auto written = write_decrypt(mattes, ranks->roi(), ranks->display_window(), *s.layer,
                                       s.dir + "/{name}.m.exr", true);
    EXPECT_EQ(written, (std::vector<std::string> { s.dir + "/a.m.exr", s.dir + "/b.m.exr",
                                                   s.dir + "/c_.m.exr" }));
    const Read r = read(s.dir + "/c_.m.exr");
    EXPECT_EQ(r.spec.get_string_attribute("idmatte/matte_list"), format_list({ escape_name("c\xff") }));
    EXPECT_EQ(r.spec.nchannels, 1);
    EXPECT_EQ(r.at(5, 3, 0), 0.75f);
}

TEST(WriteNames, ChannelNamesAndSplitPaths)
{
    using Strings = std::vector<std::string>;
    const std::vector<uint32_t> seven = { 1, 2, 3, 0x00800000u, 5, 6, 7 };
    EXPECT_EQ(channel_names({ "a b", "a_b", "a b", "", "1x", "-y", "ok-_9" }, seven),
              (Strings { "a_b", "a_b_2", "a_b_3", "id_00800000", "_1x", "_-y", "ok-_9" }));
    EXPECT_EQ(channel_names({ "x_2", "x", "x" }, { 1, 2, 3 }), (Strings { "x_2", "x", "x_3" }));
    // No ASCII letter: the id names the channel, not a row of '_'.
    EXPECT_EQ(channel_names({ "равнина", "12345", "++", "равнина" },
                            { 0x9623511eu, 0x11u, 0x22u, 0x9623511eu }),
              (Strings { "id_9623511e", "id_00000011", "id_00000022", "id_9623511e_2" }));
    EXPECT_THROW(channel_names({ "a" }, {}), Error);
    EXPECT_EQ(split_path("out/{name}.exr", "n"), "out/n.exr");
    EXPECT_EQ(split_path("out/all.exr", "n"), "out/all.n.exr");
    EXPECT_EQ(split_path("all.png", "n"), "all.n.png");
}

TEST(WriteOutput, UnknownFormat)
{
    const Source s = source();
    EXPECT_EQ(output_format(s.dir + "/x.exr"), "openexr");
    EXPECT_EQ(output_format(s.dir + "/x.tif"), "tiff");
    EXPECT_EQ(output_format(s.dir + "/x.nope"), "");
    const OIIO::ImageBuf m = matte(*s.layer->ranks(), s.layer->select("a"));
    EXPECT_ERROR_WITH(write_output(m, ImageRole::Data, s.dir + "/x.nope"), s.dir + "/x.nope",
                      "cannot write '.nope' files");
}

// Issue 19, 0: the writers of a layer's results never replace the layer's own file, under any
// spelling, unless the caller opts out by name (overwrite_input).
TEST(WriteOutput, ResultsNeverReplaceTheirLayersFile)
{
    const Source s = source();
    const std::string input = s.layer->file_path();
    const std::string before = read_bytes(input);
    const OIIO::ImageBuf m = matte(*s.layer->ranks(), s.layer->select("a"));
    fs::create_symlink(input, s.dir + "/alias.exr");
    for (const std::string& path : { input, s.dir + "/./in.exr", s.dir + "/alias.exr" }) {
        EXPECT_ERROR_KIND(write_matte(m, *s.layer, "a", path), ErrorKind::Output, path);
        EXPECT_ERROR_WITH(write_matte(m, *s.layer, "a", path),
                          "is also an input: refusing to overwrite the input file");
        EXPECT_ERROR_WITH(write_colour(keyable(*s.layer->ranks()), *s.layer, path), path,
                          "is also an input");
        EXPECT_ERROR_WITH(write_keyable(keyable(*s.layer->ranks()), *s.layer, path), path,
                          "is also an input");
        EXPECT_ERROR_WITH(write_decrypt(decrypt(*s.layer->ranks(), s.layer->manifest()),
                                        s.layer->data_window(), s.layer->display_window(),
                                        *s.layer, path, false),
                          path, "is also an input");
    }
    EXPECT_EQ(read_bytes(input), before);
    OutputOptions overwrite;
    overwrite.overwrite_input = true;
    EXPECT_TRUE(write_matte(m, *s.layer, "a", input, overwrite));
    EXPECT_NE(read_bytes(input), before);
    EXPECT_EQ(read(input).spec.nchannels, 1);
}

// The one rule of output legality, as the CLI plans with it and the writers apply it.
TEST(CheckOutput, RolesFormatsAndFolders)
{
    const Source s = source();
    const std::string dir = s.dir;
    EXPECT_NO_THROW(check_output(dir + "/m.exr", ImageRole::Data));
    EXPECT_NO_THROW(check_output(dir + "/p.png", ImageRole::Colour));
    EXPECT_ERROR_KIND(check_output(dir, ImageRole::Data), ErrorKind::Output, dir);
    EXPECT_ERROR_WITH(check_output(dir, ImageRole::Data), "is a directory");
    EXPECT_ERROR_WITH(check_output(dir + "/noext", ImageRole::Data), "has no extension");
    EXPECT_ERROR_WITH(check_output(dir + "/x.xyz", ImageRole::Data), "cannot write '.xyz' files");
    EXPECT_ERROR_WITH(check_output(dir + "/none/m.exr", ImageRole::Data),
                      "folder '" + dir + "/none' does not exist");
    EXPECT_ERROR_WITH(check_output(dir + "/in.exr/m.exr", ImageRole::Data), "is not a folder");
    // A folder that changes per frame or per name is checked by the write of each file.
    EXPECT_NO_THROW(check_output(dir + "/f.####/m.exr", ImageRole::Data));
    EXPECT_NO_THROW(check_output(dir + "/{name}/m.exr", ImageRole::Data));
    WriteImageOptions o;
    o.type = OIIO::TypeDesc::UINT8;
    EXPECT_ERROR_WITH(check_output(dir + "/m.exr", ImageRole::Data, o), "EXR holds no uint8");
    EXPECT_NO_THROW(check_output(dir + "/m.png", ImageRole::Data, o));
    // Ids: a float EXR with a lossless codec only.
    EXPECT_ERROR_WITH(check_output(dir + "/k.png", ImageRole::Ids), "channel B", "float .exr");
    o.type = OIIO::TypeDesc::HALF;
    EXPECT_ERROR_WITH(check_output(dir + "/k.exr", ImageRole::Ids, o), "half cannot hold");
    EXPECT_NO_THROW(check_output(dir + "/k.exr", ImageRole::Colour, o));
    WriteImageOptions lossy;
    lossy.compression = "dwaa";
    EXPECT_ERROR_WITH(check_output(dir + "/k.exr", ImageRole::Ids, lossy), "is lossy");
    EXPECT_ERROR_WITH(check_output(dir + "/m.exr", ImageRole::Data, lossy), "is lossy");
    EXPECT_NO_THROW(check_output(dir + "/p.exr", ImageRole::Colour, lossy));
    lossy.compression = "dwaz";
    EXPECT_ERROR_WITH(check_output(dir + "/p.exr", ImageRole::Colour, lossy), "did you mean");
    // Inputs by file identity: a hard link is the same file; a pattern is compared as a path.
    WriteImageOptions protect;
    protect.protect = { dir + "/in.exr", dir + "/shot.####.exr" };
    fs::create_hard_link(dir + "/in.exr", dir + "/hard.exr");
    EXPECT_ERROR_WITH(check_output(dir + "/hard.exr", ImageRole::Data, protect), "is also an input");
    EXPECT_ERROR_WITH(check_output(dir + "/../" + fs::path(dir).filename().string() + "/shot.####.exr",
                                   ImageRole::Data, protect),
                      "is also an input");
    EXPECT_NO_THROW(check_output(dir + "/other.exr", ImageRole::Data, protect));
}
