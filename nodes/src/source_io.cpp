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

namespace {

// Where the beauty over `roi` comes from, and what the output covers: the layer's part (or
// the first with R, G, B) over its data window, black over the layer's when there is none.
struct BeautyPlan {
    int part = -1;       // -1: no beauty there, the output is black
    OIIO::ROI covered;   // what is read from the part
    OIIO::ROI window;    // what the output covers
    OIIO::ROI display;
};

BeautyPlan plan_beauty(const File& file, const Layer& layer, OIIO::ROI roi)
{
    BeautyPlan p;
    p.window = roi.defined() ? roi : layer.data_window();
    p.display = layer.spec().roi_full();
    const int part = beauty_subimage(file, &layer);
    if (part < 0)
        return p;
    const OIIO::ImageSpec& spec = file.specs()[size_t(part)];
    p.covered = roi.defined() ? OIIO::roi_intersection(roi, spec.roi()) : spec.roi();
    if (!roi.defined())
        p.window = p.covered;
    if (p.covered.npixels() > 0) {
        p.part = part;
        p.display = spec.roi_full();  // read_beauty keeps the part's display window
    }
    return p;
}

}  // namespace

Layout source_beauty_layout(const File& file, const Layer& layer, OIIO::ROI roi)
{
    const BeautyPlan p = plan_beauty(file, layer, roi);
    Layout out;
    out.data_window = p.window;
    out.data_window.chbegin = 0, out.data_window.chend = 4;
    out.display_window = p.display;
    out.display_window.chbegin = 0, out.display_window.chend = 4;
    out.channels = { "R", "G", "B", "A" };
    return out;
}

OIIO::ImageBuf read_source_beauty(const File& file, const Layer& layer, OIIO::ROI roi,
                                  int nthreads)
{
    // The beauty where the file has one, black (A = 0) where it has none: a Keyer's matte_only
    // output and the mattes need no beauty.
    const BeautyPlan p = plan_beauty(file, layer, roi);
    if (p.part >= 0) {
        OIIO::ImageBuf rgba = read_beauty(file, layer, p.covered, nthreads);
        if (rgba.roi() != p.window)
            rgba = OIIO::ImageBufAlgo::crop(rgba, p.window, nthreads);
        return rgba;
    }
    OIIO::ImageSpec out(p.window.width(), p.window.height(), 4, OIIO::TypeDesc::FLOAT);
    out.x = p.window.xbegin;
    out.y = p.window.ybegin;
    out.set_roi_full(p.display);
    out.default_channel_names();
    return OIIO::ImageBuf(out, OIIO::InitializePixels::Yes);
}

}  // namespace idmatte::nodes
