// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// How CryptoSource reaches files. Everything here delegates to the core: the shared cache,
// file identities, frame patterns and the checked beauty read.
#include <idmatte/beauty.h>
#include <idmatte/cache.h>
#include <idmatte/error.h>
#include <idmatte/sequence.h>

#include "source_io_pvt.h"

#include <OpenImageIO/imagebufalgo.h>

#include <filesystem>

namespace idmatte::nodes {

namespace fs = std::filesystem;

std::string join_base_dir(const std::string& path, const std::string& base_dir)
{
    if (base_dir.empty() || fs::path(path).is_absolute())
        return path;
    return (fs::path(base_dir) / path).lexically_normal().string();
}

std::string rebase_path(const std::string& path, const std::string& base_dir,
                        const std::string& folder)
{
    if (path.empty() || fs::path(path).is_absolute())
        return path;
    const fs::path from = fs::absolute(join_base_dir(path, base_dir)).lexically_normal();
    const fs::path rel = from.lexically_relative(fs::absolute(folder).lexically_normal());
    return rel.empty() ? from.string() : rel.string();
}

std::string resolve_source_path(const std::string& text, const std::string& base_dir, int frame)
{
    return join_base_dir(PathPattern(text).at(frame), base_dir);
}

std::string file_identity(const std::string& path)
{
    return FileIdentity::of(path).fingerprint();
}

FileRef open_source_file(const std::string& path) { return Cache::shared()->open(path); }

OIIO::ImageBuf read_source_beauty(const File& file, const Layer& layer, OIIO::ROI roi,
                                  int nthreads)
{
    // The beauty where the file has one, black (A = 0) where it has none: a Keyer's matte_only
    // output and the mattes need no beauty.
    OIIO::ROI window = roi.defined() ? roi : layer.data_window();
    const int part = beauty_subimage(file, &layer);
    OIIO::ROI covered;
    if (part >= 0) {
        const OIIO::ImageSpec& spec = file.specs()[size_t(part)];
        covered = roi.defined() ? OIIO::roi_intersection(roi, spec.roi()) : spec.roi();
        if (!roi.defined())
            window = covered;
    }
    if (part >= 0 && covered.npixels() > 0) {
        OIIO::ImageBuf rgba = read_beauty(file, layer, covered, nthreads);
        if (rgba.roi() != window)
            rgba = OIIO::ImageBufAlgo::crop(rgba, window, nthreads);
        return rgba;
    }
    OIIO::ImageSpec out(window.width(), window.height(), 4, OIIO::TypeDesc::FLOAT);
    out.x = window.xbegin;
    out.y = window.ybegin;
    const OIIO::ImageSpec& spec = layer.spec();
    out.full_x = spec.full_x;
    out.full_y = spec.full_y;
    out.full_width = spec.full_width;
    out.full_height = spec.full_height;
    out.default_channel_names();
    return OIIO::ImageBuf(out, OIIO::InitializePixels::Yes);
}

}  // namespace idmatte::nodes
