// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The EXR writer of the reference sampler: channels, metadata, sidecars, atomic commit.
#include <idmatte/error.h>
#include <idmatte/metadata.h>
#include <idmatte/output.h>
#include <idmatte/sampler.h>

#include <OpenImageIO/imageio.h>
#include <OpenImageIO/parallel.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <memory>

namespace idmatte {

namespace fs = std::filesystem;

namespace {

    std::string exr_stem(const std::string& path)
    {
        const std::string ext = fs::path(path).extension().string();
        std::string lower = ext;
        std::transform(lower.begin(), lower.end(), lower.begin(),
                       [](unsigned char c) { return char(std::tolower(c)); });
        if (lower != ".exr")
            throw Error(ErrorKind::Usage, path, "the output must be an .exr file (ids need float32 EXR channels)");
        return path.substr(0, path.size() - ext.size());
    }

    // One output file: the final path and what it holds.
    struct Planned {
        std::string path;
        std::vector<const Layer*> layers;  // EXR: the layers it carries
        const Layer* sidecar_of = nullptr;  // sidecar: the layer whose manifest it is
    };

    std::vector<Planned> plan(const RenderResult* result, const Scene& scene,
                              const std::string& path)
    {
        static const char* const names[3] = { "CryptoObject", "CryptoMaterial", "CryptoAsset" };
        const std::string stem = exr_stem(path);
        auto layer = [&](int i) -> const Layer* {
            return result ? result->find_layer(names[i]).get() : nullptr;
        };
        std::vector<Planned> files;
        if (scene.split) {
            for (int i = 0; i < 3; ++i)
                files.push_back({ stem + "." + names[i] + ".exr", { layer(i) }, nullptr });
        } else {
            files.push_back({ path, { layer(0), layer(1), layer(2) }, nullptr });
        }
        if (scene.manifest == ManifestMode::Sidecar)
            for (int i = 0; i < 3; ++i)
                files.push_back({ stem + "." + names[i] + ".json", {}, layer(i) });
        return files;
    }

    std::string sidecar_name(const std::string& stem, const std::string& layer)
    {
        return fs::path(stem + "." + layer + ".json").filename().string();
    }

    void write_exr(const std::string& tmp, const std::string& final_path,
                   const RenderResult& result, const std::vector<const Layer*>& layers,
                   const Scene& scene, const std::string& stem, const WriteOptions& options)
    {
        const OIIO::ImageSpec& bspec = result.beauty.spec();
        OIIO::ImageSpec spec(bspec.width, bspec.height, 0, OIIO::TypeDesc::FLOAT);
        spec.x = bspec.x;
        spec.y = bspec.y;
        spec.full_x = bspec.full_x;
        spec.full_y = bspec.full_y;
        spec.full_width = bspec.full_width;
        spec.full_height = bspec.full_height;
        spec.channelnames = { "R", "G", "B", "A" };
        std::vector<std::shared_ptr<const RankImage>> ranks_of;
        for (const Layer* layer : layers) {
            ranks_of.push_back(layer->ranks());
            const RankImage& ranks = *ranks_of.back();
            if (ranks.roi().xbegin != bspec.x || ranks.roi().ybegin != bspec.y
                || ranks.roi().width() != bspec.width || ranks.roi().height() != bspec.height)
                throw Error(ErrorKind::Usage, final_path, "layer '" + layer->name()
                                            + "' does not cover the beauty's data window");
            for (auto& ch : rank_channel_names(layer->name(), ranks.depth()))
                spec.channelnames.push_back(ch);
        }
        spec.nchannels = int(spec.channelnames.size());
        spec.alpha_channel = 3;
        spec.attribute("compression", exact_exr_compression(options.compression, final_path).text());
        set_output_metadata(spec.extra_attribs, nullptr);
        // No time stamp (an empty DateTime writes none), as write_image: the same scene gives
        // byte-identical files whenever it is rendered.
        spec.attribute("DateTime", "");
        for (const Layer* layer : layers)
            set_cryptomatte_metadata(spec.extra_attribs, layer->name(), result.hash,
                                     layer->manifest(),
                                     scene.manifest == ManifestMode::Sidecar
                                         ? sidecar_name(stem, layer->name())
                                         : std::string());

        auto out = OIIO::ImageOutput::create("openexr");
        if (!out)
            throw Error(ErrorKind::Output, final_path, "cannot create an EXR writer: " + OIIO::geterror());
        if (!out->open(tmp, spec))
            throw Error(ErrorKind::Output, final_path, "cannot write: " + out->geterror());

        // In bands of rows: a 4K frame with deep layers needs a band of memory, not a frame.
        // A band spans many zip blocks (16 rows each), so OpenEXR's pool (OIIO's exr_threads)
        // compresses them in parallel, and the band is packed in parallel too: the write is
        // most of the sampler's time, so a serial write would cap its scaling.
        const int w = spec.width, nch = spec.nchannels;
        const int band = 128;
        std::vector<float> rows(size_t(w) * nch * band);
        const float* beauty = static_cast<const float*>(result.beauty.localpixels());
        if (!beauty || result.beauty.spec().format != OIIO::TypeDesc::FLOAT
            || result.beauty.nchannels() != 4)
            throw Error(ErrorKind::Usage, final_path, "the beauty must be a local RGBA float image");
        for (int y0 = spec.y; y0 < spec.y + spec.height; y0 += band) {
            const int y1 = std::min(spec.y + spec.height, y0 + band);
            OIIO::parallel_for(y0, y1, [&](int y) {
                const size_t yrow = size_t(y - spec.y);
                float* row = rows.data() + size_t(y - y0) * w * nch;
                for (int x = 0; x < w; ++x) {
                    float* px = row + size_t(x) * nch;
                    const float* b = beauty + (yrow * w + x) * 4;
                    std::copy(b, b + 4, px);
                    int c = 4;
                    for (const auto& ranks : ranks_of) {
                        const uint32_t* ids = ranks->ids(spec.x + x, y);
                        const float* cov = ranks->coverage(spec.x + x, y);
                        for (int k = 0; k < ranks->depth(); ++k) {
                            px[c++] = id_to_float(ids[k]);  // bit copy, never a numeric cast
                            px[c++] = cov[k];
                        }
                    }
                }
            });
            if (!out->write_scanlines(y0, y1, 0, OIIO::TypeDesc::FLOAT, rows.data())) {
                const std::string message = out->geterror();
                out->close();
                throw Error(ErrorKind::Output, final_path, "cannot write: " + message);
            }
        }
        if (!out->close())
            throw Error(ErrorKind::Output, final_path, "cannot write: " + out->geterror());
    }

    void write_sidecar(const std::string& tmp, const std::string& final_path,
                       const Layer& layer)
    {
        std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
        f << layer.manifest().to_json();
        f.close();
        if (!f)
            throw Error(ErrorKind::Output, final_path, "cannot write the manifest sidecar");
    }

}  // namespace

std::vector<std::string> render_output_paths(const Scene& scene, const std::string& path)
{
    std::vector<std::string> paths;
    for (const Planned& p : plan(nullptr, scene, path))
        paths.push_back(p.path);
    return paths;
}

std::vector<std::string> write_render(const RenderResult& result, const Scene& scene,
                                      const std::string& path, const WriteOptions& options)
{
    exact_exr_compression(options.compression, path);  // ids must stay ids
    if (scene.hash != result.hash)
        throw Error(ErrorKind::Usage, path, "the scene asks for hash " + std::string(hash_kind_name(scene.hash))
                              + " but the render was made with "
                              + hash_kind_name(result.hash));
    const std::string stem = exr_stem(path);
    const std::vector<Planned> files = plan(&result, scene, path);
    for (const Planned& p : files)
        for (const Layer* layer : p.layers)
            if (!layer)
                throw Error(ErrorKind::Usage, path, "the render lacks a layer the output needs");

    // Everything is written before anything is renamed: a failure (a full disk, a bad folder)
    // leaves only what was there before.
    std::vector<std::unique_ptr<TemporaryFile>> temps;
    for (const Planned& p : files) {
        temps.push_back(std::make_unique<TemporaryFile>(p.path, options.temporary_hooks));
        try {
            if (p.sidecar_of)
                write_sidecar(temps.back()->path(), p.path, *p.sidecar_of);
            else
                write_exr(temps.back()->path(), p.path, result, p.layers, scene, stem, options);
        } catch (const Error& e) {
            // OpenEXR names the file it opened: the user gave the final name.
            throw Error(e.kind(), e.context(), temps.back()->final_named(e.message()));
        }
    }
    // Sidecars (planned last) are renamed first, so an EXR never names a missing sidecar.
    for (size_t i = files.size(); i-- > 0;) {
        try {
            temps[i]->commit();
        } catch (const Error&) {
            // Take back the files of this write already in place: a partial set (an EXR whose
            // sidecar is missing) would be worse than none.
            std::error_code ec;
            for (size_t j = i + 1; j < files.size(); ++j)
                fs::remove(files[j].path, ec);
            throw;
        }
    }
    std::vector<std::string> written;
    for (const Planned& p : files)
        written.push_back(p.path);
    return written;
}

std::vector<std::string> render_to_file(const Scene& scene, const std::string& path,
                                        int nthreads, const WriteOptions& options)
{
    // Check what can be checked before spending the render time: the path names an EXR in a
    // folder that can be written, with a codec that keeps ids (check_output: Ids).
    exr_stem(path);
    WriteImageOptions checked;
    checked.compression = options.compression;
    check_output(path, ImageRole::Ids, checked);
    const RenderResult result = render(scene, {}, nthreads);
    return write_render(result, scene, path, options);
}

}  // namespace idmatte
