// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The rank decoder (rank_decode.cpp): the whole-window decode equals the straightforward
// reference path (OpenImageIO reading each channel as float, bit for bit), and a ROI decode
// equals the matching crop of the whole one, on every kind of file: scanline and tiled,
// multi-part, offset data windows, odd depths, half coverage, every lossless compression.
#include <idmatte/cache.h>
#include <idmatte/file.h>
#include <idmatte/matte.h>

#include <idmatte/sampler.h>
#include <idmatte/scene.h>

#include "test_util.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstring>

using namespace idmatte;
using namespace idtest;

namespace {

// The reference: OpenImageIO's reader, one channel at a time, as float (a bit copy for float
// channels, a conversion for half coverage).
std::vector<float> reference_channel(const std::string& path, int subimage, int channel,
                                     const OIIO::ROI& dw)
{
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in) << OIIO::geterror();
    std::vector<float> out(size_t(dw.npixels()));
    EXPECT_TRUE(in->read_image(subimage, 0, channel, channel + 1, OIIO::TypeDesc::FLOAT,
                               out.data()))
        << in->geterror();
    return out;
}

void expect_matches_reference(const Layer& L, const RankImage& r)
{
    const OIIO::ROI dw = L.data_window();
    ASSERT_EQ(r.roi(), OIIO::ROI(dw.xbegin, dw.xend, dw.ybegin, dw.yend, 0, 1, 0, 1));
    for (int k = 0; k < L.depth(); ++k) {
        const RankChannels& ch = L.info().ranks[size_t(k)];
        const auto ids = reference_channel(L.file_path(), L.subimage(), ch.id, dw);
        const auto cov = reference_channel(L.file_path(), L.subimage(), ch.coverage, dw);
        for (size_t p = 0; p < ids.size(); ++p) {
            uint32_t bits;
            std::memcpy(&bits, &ids[p], 4);
            ASSERT_EQ(r.id_plane()[p * size_t(L.depth()) + size_t(k)], bits) << "rank " << k;
            ASSERT_EQ(std::memcmp(&r.coverage_plane()[p * size_t(L.depth()) + size_t(k)],
                                  &cov[p], 4), 0) << "rank " << k;
        }
    }
}

// Regions of a data window worth decoding alone: corners, single rows and columns, bands
// across the decoder's 64-row blocks, full rows, the interior.
std::vector<OIIO::ROI> regions(const OIIO::ROI& dw)
{
    const int x0 = dw.xbegin, x1 = dw.xend, y0 = dw.ybegin, y1 = dw.yend;
    const int w = dw.width(), h = dw.height();
    std::vector<OIIO::ROI> out = {
        OIIO::ROI(x0, x0 + 1, y0, y0 + 1),             // top-left pixel
        OIIO::ROI(x1 - 1, x1, y1 - 1, y1),             // bottom-right pixel
        OIIO::ROI(x0, x1, y0 + h / 2, y0 + h / 2 + 1),  // one full row
        OIIO::ROI(x0 + w / 3, x0 + w / 3 + 1, y0, y1),  // one column
        OIIO::ROI(x0, x1, y0 + h / 4, y1 - h / 5),     // full rows, a band
        OIIO::ROI(x0 + w / 5, x1 - w / 7, y0 + h / 6, y1 - 1),  // the interior
        OIIO::ROI(x0 - 50, x0 + w / 2, y0 - 50, y0 + h / 2),  // reaching outside: clipped
    };
    if (h > 70)
        out.push_back(OIIO::ROI(x0 + 3, x1 - 2, y0 + 60, y0 + 70));  // across a 64-row block
    return out;
}

void expect_streams_are_the_whole(const Layer& L, const RankImage& whole);

void expect_roi_decodes_are_crops(const Layer& L)
{
    SCOPED_TRACE(L.context());
    Cache::shared()->clear();
    const auto whole = L.ranks();
    expect_matches_reference(L, *whole);
    expect_streams_are_the_whole(L, *whole);
    for (const OIIO::ROI& roi : regions(L.data_window())) {
        Cache::shared()->clear();  // so the ROI is decoded, not cropped from the cached whole
        const auto stats0 = Cache::shared()->stats();
        const auto part = L.ranks(roi);
        ASSERT_EQ(Cache::shared()->stats().decodes, stats0.decodes + 1);
        const OIIO::ROI want = OIIO::roi_intersection(roi, L.data_window());
        ASSERT_EQ(part->roi().xbegin, want.xbegin);
        ASSERT_EQ(part->roi().xend, want.xend);
        ASSERT_EQ(part->roi().ybegin, want.ybegin);
        ASSERT_EQ(part->roi().yend, want.yend);
        for (int y = want.ybegin; y < want.yend; ++y)
            for (const auto& [a, b] :
                 { std::pair<const void*, const void*>(part->ids(want.xbegin, y),
                                                       whole->ids(want.xbegin, y)),
                   std::pair<const void*, const void*>(part->coverage(want.xbegin, y),
                                                       whole->coverage(want.xbegin, y)) })
                ASSERT_EQ(std::memcmp(a, b, size_t(want.width()) * size_t(L.depth()) * 4), 0)
                    << "row " << y << " of " << want.xbegin << ".." << want.xend;
    }
}

// The same layer, opened afresh (a Layer that has streamed once caches from then on).
LayerRef reopened(const Layer& L)
{
    const FileRef file = File::open(L.file_path());
    for (const LayerRef& other : file->layers())
        if (other->name() == L.name() && other->subimage() == L.subimage())
            return other;
    ADD_FAILURE() << "no layer " << L.name() << " (part " << L.subimage() << ") on reopening " << L.file_path();
    return nullptr;
}

// Layer::stream_ranks gives the whole layer's rows, band after band from the top, for any band
// height (aligned to the file's blocks), and the streamed mattes are the cached ranks' mattes
// bit for bit.
void expect_streams_are_the_whole(const Layer& L, const RankImage& whole)
{
    const OIIO::ROI dw = L.data_window();
    const size_t row = size_t(dw.width()) * size_t(L.depth());
    for (int rows : { 1, 5, 16, 40, 128, 100000 }) {
        SCOPED_TRACE("rows " + std::to_string(rows));
        Cache::shared()->clear();
        const LayerRef fresh = reopened(L);
        ASSERT_TRUE(fresh);
        EXPECT_FALSE(fresh->was_streamed());
        int next = dw.ybegin;
        fresh->stream_ranks(
            [&](const RankImage& band) {
                ASSERT_EQ(band.roi().ybegin, next);
                ASSERT_GT(band.roi().yend, band.roi().ybegin);
                ASSERT_EQ(band.roi().xbegin, dw.xbegin);
                ASSERT_EQ(band.roi().xend, dw.xend);
                ASSERT_EQ(band.id_plane().size(), size_t(band.roi().height()) * row);
                ASSERT_EQ(band.display_window(), whole.display_window());
                for (int y = band.roi().ybegin; y < band.roi().yend; ++y) {
                    ASSERT_EQ(std::memcmp(band.ids(dw.xbegin, y), whole.ids(dw.xbegin, y), row * 4), 0) << "row " << y;
                    ASSERT_EQ(std::memcmp(band.coverage(dw.xbegin, y), whole.coverage(dw.xbegin, y), row * 4), 0)
                        << "row " << y;
                }
                next = band.roi().yend;
            },
            rows, rows % 2 + 1);
        EXPECT_EQ(next, dw.yend) << "the bands stop short";
        EXPECT_TRUE(fresh->was_streamed());
        EXPECT_FALSE(fresh->cached_ranks()) << "streaming kept the ranks";
    }
    // mattes(): streamed the first time (nothing cached), from the cache the second.
    std::vector<Selection> selections;
    std::vector<uint32_t> present(whole.id_plane().begin(), whole.id_plane().end());
    std::sort(present.begin(), present.end());
    present.erase(std::unique(present.begin(), present.end()), present.end());
    selections.push_back(Selection(std::vector<uint32_t>{ present.front() }));
    selections.push_back(Selection(std::vector<uint32_t>{ present.back() }));
    selections.push_back(Selection(present));
    Cache::shared()->clear();
    const LayerRef fresh = reopened(L);
    for (int pass = 0; pass < 3; ++pass) {
        SCOPED_TRACE("mattes() pass " + std::to_string(pass));
        const auto got = mattes(*fresh, selections, 2);
        ASSERT_EQ(got.size(), selections.size());
        EXPECT_EQ(bool(fresh->cached_ranks()), pass > 0) << "cached after the second pass only";
        for (size_t i = 0; i < selections.size(); ++i) {
            const OIIO::ImageBuf want = matte(whole, selections[i]);
            ASSERT_EQ(got[i].spec().format, want.spec().format);
            ASSERT_EQ(got[i].roi(), want.roi());
            ASSERT_EQ(got[i].roi_full(), want.roi_full());
            ASSERT_EQ(got[i].spec().channelnames, want.spec().channelnames);
            ASSERT_EQ(std::memcmp(got[i].localpixels(), want.localpixels(),
                                  size_t(want.spec().image_bytes())), 0) << "selection " << i;
        }
    }
}

TinyLayer big_layer(const std::string& name, int w, int h, int depth)
{
    TinyLayer L;
    L.name = name;
    std::vector<uint32_t> pool;
    for (int i = 0; i < 11; ++i)
        pool.push_back(i == 3 ? 0u : hash_name(name + std::to_string(i)));
    L.ranks = pattern_ranks(w, h, depth, pool);
    return L;
}

// Write `part` with the coverage channels stored as half.
void write_half_coverage(const std::string& path, const TinyPart& part)
{
    std::vector<float> pixels;
    OIIO::ImageSpec spec = part_spec(part, pixels);
    for (int c = 0; c < spec.nchannels; ++c) {
        const std::string& n = spec.channelnames[size_t(c)];
        if (n.size() > 2 && n[n.size() - 3] >= '0' && (n.back() == 'G' || n.back() == 'A'))
            spec.channelformats[size_t(c)] = OIIO::TypeDesc::HALF;
    }
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out && out->open(path, spec)) << OIIO::geterror();
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) << out->geterror();
    ASSERT_TRUE(out->close());
}

}  // namespace

TEST(RankDecode, PsyopFixtures)
{
    for (const char* name : { "cornellBox_CryptoWildcard.0001.exr", "cornellBox_CryptoWildcard.0002.exr",
                              "multichannel.exr", "special_chars.exr", "sidecar_manifest.exr" }) {
        const FileRef f = File::open(psyop(name));
        for (const LayerRef& L : f->layers())
            expect_roi_decodes_are_crops(*L);
    }
}

TEST(RankDecode, ScanlinesWithDataWindowAndOddDepth)
{
    const std::string dir = temp_dir();
    for (int depth : { 1, 3, 5, 6 }) {
        TinyPart part = one_layer_part(big_layer("CryptoObject", 70, 150, depth), -7, 11);
        part.full_width = 100, part.full_height = 200;
        part.beauty = true;
        const std::string path = dir + "/d" + std::to_string(depth) + ".exr";
        write_exr(path, part);
        expect_roi_decodes_are_crops(*File::open(path)->layer("CryptoObject"));
    }
}

TEST(RankDecode, TiledWithDataWindow)
{
    const std::string dir = temp_dir();
    for (int tile : { 16, 64 }) {
        TinyPart part = one_layer_part(big_layer("CryptoObject", 70, 45, 6), 5, -3);
        part.tile = tile;
        const std::string path = dir + "/t" + std::to_string(tile) + ".exr";
        write_exr(path, part);
        const LayerRef L = File::open(path)->layer("CryptoObject");
        ASSERT_EQ(L->spec().tile_width, tile);
        expect_roi_decodes_are_crops(*L);
    }
}

TEST(RankDecode, MultiPartAndHalfCoverage)
{
    const std::string dir = temp_dir();
    TinyPart p0 = one_layer_part(big_layer("CryptoMaterial", 33, 90, 4));
    TinyPart p1 = one_layer_part(big_layer("CryptoObject", 40, 20, 3), 2, 2);
    p1.part_name = "second";
    p0.full_width = p1.full_width = 50;  // parts share one display window
    p0.full_height = p1.full_height = 100;
    p0.tile = p1.tile = 16;  // OpenImageIO writes a multi-part file's parts all alike
    write_exr(dir + "/multi.exr", { p0, p1 });
    const FileRef f = File::open(dir + "/multi.exr");
    ASSERT_EQ(f->layer("CryptoObject")->subimage(), 1);
    for (const LayerRef& L : f->layers())
        expect_roi_decodes_are_crops(*L);

    write_half_coverage(dir + "/half.exr", one_layer_part(big_layer("CryptoObject", 50, 80, 6)));
    const LayerRef H = File::open(dir + "/half.exr")->layer("CryptoObject");
    ASSERT_EQ(H->spec().channelformat(H->info().ranks[0].coverage), OIIO::TypeDesc::HALF);
    expect_roi_decodes_are_crops(*H);
}

TEST(RankDecode, RenderedCompressionsAndRois)
{
    const std::string dir = temp_dir();
    Scene s;
    s.width = 90, s.height = 140, s.samples = 4, s.depth = 5;
    for (int i = 0; i < 12; ++i) {
        SceneObject o;
        o.name = "disc" + std::to_string(i);
        o.shape.type = ShapeType::Disc;
        o.shape.center = { 7.0 * i + 3, 11.0 * i + 5 };
        o.shape.radius = 9 + i;
        o.opacity = 0.7;
        s.objects.push_back(o);
    }
    const RenderResult full = render(s);
    const RenderResult window = render(s, OIIO::ROI(10, 81, 3, 137));
    for (const char* compression : { "zip", "zips", "piz", "rle", "none" }) {
        WriteOptions options;
        options.compression = compression;
        const std::string a = dir + "/" + compression + ".exr";
        const std::string b = dir + "/" + compression + "_window.exr";
        write_render(full, s, a, options);
        write_render(window, s, b, options);
        for (const std::string& path : { a, b }) {
            const FileRef f = File::open(path);
            for (const LayerRef& L : f->layers())
                expect_roi_decodes_are_crops(*L);
        }
    }
}
