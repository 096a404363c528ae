// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Fuzz target: the header / metadata interpreter, fed whole EXR files through OpenImageIO.
// Each input is written to a private temporary folder as in.exr, then:
//   File::open; for each layer: warnings(), manifest(), ranks(), a matte of one id, pick,
//   keyable; plus find_layer/layer on names that exist and do not.
// The folder also holds sidecar manifests a fuzzed header can name (valid, Blender-invalid,
// empty) and link.json, a symlink to ../outside.json, whose manifest holds a sentinel name: if
// that name ever shows up in a layer's manifest, a sidecar escaped the file's folder.
// Properties: only idmatte::Error escapes (with context, one line); mattes have the data window
// and agree with an independent sum over the ranks at a probe pixel; the input file is not
// modified.
#include "fuzz_common.h"

#include <idmatte/file.h>
#include <idmatte/matte.h>

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sys/stat.h>
#include <unistd.h>

using namespace idmatte;

namespace {

std::string g_dir;   // <tmp>/idmatte-fuzz-XXXXXX/d
std::string g_path;  // g_dir/in.exr
const char* const k_sentinel = "IDMATTE_FUZZ_OUTSIDE_SENTINEL";

// Refuse to decode headers that describe more than this many pixel values: the fuzzer's
// malloc limit would report them as crashes. Files this large are covered by the corpus tests.
constexpr size_t k_max_values = size_t(1) << 22;

void write_file(const std::string& path, std::string_view text)
{
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(text.data(), std::streamsize(text.size()));
}

void setup()
{
    const char* tmp = std::getenv("TMPDIR");
    std::string base = std::string(tmp && *tmp ? tmp : "/tmp") + "/idmatte-fuzz-XXXXXX";
    if (!mkdtemp(base.data()))
        std::abort();
    g_dir = base + "/d";
    if (mkdir(g_dir.c_str(), 0700) != 0)
        std::abort();
    g_path = g_dir + "/in.exr";
    static const std::string root = base;
    std::atexit([] {
        std::error_code ec;
        std::filesystem::remove_all(root, ec);
    });
    write_file(base + "/outside.json", std::string("{\"") + k_sentinel + "\":\"3f800000\"}");
    if (symlink("../outside.json", (g_dir + "/link.json").c_str()) != 0)
        std::abort();
    write_file(g_dir + "/manifest.json", R"({"bunny":"13851a76","cube":"d9682f08","set":"5ecc6fe8"})");
    write_file(g_dir + "/sidecar_manifest.crypto_asset.json",
               R"({"set":"5ecc6fe8","default":"42c9679f"})");
    write_file(g_dir + "/blender.json", "{\"a\"b\":\"13851a76\",\"tab\there\":\"d9682f08\"}");
    write_file(g_dir + "/empty.json", "");
    // Keep the process lean and deterministic: the fuzzer is single-threaded.
    OIIO::attribute("threads", 1);
    OIIO::attribute("exr_threads", 1);
    // Only the reader the extension names (in.exr: OpenEXR). By default OIIO hands a file its
    // EXR reader rejects to every other format plugin (DICOM, FFmpeg, RAW, ...): slow, memory
    // hungry, and not what idmatte means to parse. The core should open with the EXR reader
    // only; until it does, this keeps the fuzzer on idmatte's code.
    OIIO::attribute("try_all_readers", 0);
}

void exercise_layer(const File& file, const Layer& layer)
{
    const Manifest* manifest = nullptr;
    std::vector<std::string> warnings;
    fuzz::expect_ok_or_error("Layer::warnings", [&] { warnings = layer.warnings(); });
    fuzz::expect_ok_or_error("Layer::manifest", [&] { manifest = &layer.manifest(); });
    if (manifest)
        FUZZ_CHECK(!manifest->find_id(k_sentinel),
                   "a sidecar outside the file's folder was read: " + layer.info().sidecar);
    // Selection by list text must work with or without a manifest.
    Selection sel;
    fuzz::expect_ok_or_error("Layer::select", [&] { sel = layer.select("bunny, set*, <0.5>"); });

    // Pixels: only when the header's size is something the fuzzer may allocate.
    const OIIO::ROI dw = layer.data_window();
    const size_t values = size_t(std::max(dw.width(), 0)) * size_t(std::max(dw.height(), 0))
                          * size_t(std::max(layer.spec().nchannels, 1));
    if (values == 0 || values > k_max_values)
        return;
    std::shared_ptr<const RankImage> ranks;
    if (!fuzz::expect_ok_or_error("Layer::ranks", [&] { ranks = layer.ranks(1); }))
        return;
    FUZZ_CHECK(ranks->depth() == layer.depth(), "RankImage depth != layer depth");
    FUZZ_CHECK(ranks->roi().xbegin == dw.xbegin && ranks->roi().ybegin == dw.ybegin
                   && ranks->roi().width() == dw.width() && ranks->roi().height() == dw.height(),
               "RankImage region is not the data window");
    // Probe the centre pixel: matte of its rank-0 id against an independent sum.
    const int px = dw.xbegin + dw.width() / 2, py = dw.ybegin + dw.height() / 2;
    const uint32_t* ids = ranks->ids(px, py);
    const float* cov = ranks->coverage(px, py);
    FUZZ_CHECK(ids != nullptr && cov != nullptr, "centre pixel outside the RankImage");
    if (ranks->depth() > 0) {
        const uint32_t id = ids[0];
        float expected = 0.f;
        for (int k = 0; k < ranks->depth(); ++k)
            if (ids[k] == id)
                expected += cov[k];
        OIIO::ImageBuf m;
        if (fuzz::expect_ok_or_error("matte", [&] { m = matte(*ranks, Selection({ id }), {}, 1); })) {
            FUZZ_CHECK(m.spec().x == dw.xbegin && m.spec().y == dw.ybegin
                           && m.spec().width == dw.width() && m.spec().height == dw.height()
                           && m.nchannels() == 1,
                       "matte window differs from the data window");
            float got = 0.f;
            m.getpixel(px, py, &got, 1);
            FUZZ_CHECK((std::isnan(expected) && std::isnan(got)) || got == expected,
                       "matte at the centre is " + std::to_string(got) + ", expected "
                           + std::to_string(expected));
        }
        Pick p;
        fuzz::expect_ok_or_error("pick", [&] { p = pick(*ranks, px, py, PickMode::Add); });
        if (p.found && manifest)
            fuzz::expect_ok_or_error("apply_pick", [&] {
                auto list = apply_pick({}, p, PickMode::Add, *manifest, layer.hash());
                auto back = apply_pick(list, p, PickMode::Remove, *manifest, layer.hash());
                (void)back;
            });
        fuzz::expect_ok_or_error("keyable", [&] { (void)keyable(*ranks, {}, 1); });
    }
    (void)file;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
    setup();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    write_file(g_path, std::string_view(reinterpret_cast<const char*>(data), size));
    FileRef file;
    if (!fuzz::expect_ok_or_error("File::open", [&] { file = File::open(g_path); }))
        return 0;
    FUZZ_CHECK(!file->layers().empty(), "File::open returned a file without layers");
    for (const LayerRef& layer : file->layers()) {
        FUZZ_CHECK(file->find_layer(layer->name()) == layer, "find_layer(exact name) failed");
        exercise_layer(*file, *layer);
    }
    fuzz::expect_ok_or_error("File::layer(missing)", [&] { (void)file->layer("NoSuchLayer"); });
    fuzz::expect_ok_or_error("File::layer(\"\")", [&] { (void)file->layer(""); });
    // Clear OIIO's per-thread error so one input's message never leaks into the next.
    (void)OIIO::geterror();
    return 0;
}
