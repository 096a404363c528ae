// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// How CryptoSource reaches files. Everything here delegates to the core: the shared cache,
// file identities, frame patterns and the checked beauty read.
#include <idmatte/cache.h>
#include <idmatte/error.h>
#include <idmatte/manifest.h>

#include "source_io_pvt.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace idmatte::nodes {

namespace fs = std::filesystem;

std::string resolve_source_path(const std::string& text, const std::string& base_dir, int frame)
{
    std::string path = text;
    const size_t hash = path.find('#');
    if (hash != std::string::npos) {
        size_t end = hash;
        while (end < path.size() && path[end] == '#')
            ++end;
        std::string digits = std::to_string(frame);
        const size_t pad = end - hash;
        if (digits.size() < pad)
            digits.insert(digits.begin(), pad - digits.size(), '0');
        path.replace(hash, end - hash, digits);
    }
    if (!base_dir.empty() && fs::path(path).is_relative())
        path = (fs::path(base_dir) / path).lexically_normal().string();
    return path;
}

std::string file_identity(const std::string& path)
{
    return FileIdentity::of(path).fingerprint();
}

FileRef open_source_file(const std::string& path) { return Cache::shared()->open(path); }

Manifest read_manifest_file(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in)
        throw Error(path, "cannot read the manifest");
    std::ostringstream text;
    text << in.rdbuf();
    return Manifest::parse(text.str(), path);
}

OIIO::ImageBuf read_source_beauty(const File& file, const Layer& layer, OIIO::ROI roi,
                                  int nthreads)
{
    std::vector<int> order = { layer.subimage() };
    for (int s = 0; s < int(file.specs().size()); ++s)
        if (s != layer.subimage())
            order.push_back(s);
    for (int s : order) {
        const OIIO::ImageSpec& spec = file.specs()[size_t(s)];
        const int r = spec.channelindex("R"), g = spec.channelindex("G"),
                  b = spec.channelindex("B"), a = spec.channelindex("A");
        if (r < 0 || g < 0 || b < 0)
            continue;
        const int lo = std::min({ r, g, b, a < 0 ? r : a });
        const int hi = std::max({ r, g, b, a }) + 1;
        // Read with ImageInput, not through OIIO's ImageCache: a file re-rendered on disk
        // must give its new pixels.
        auto in = OIIO::ImageInput::open(file.path());
        if (!in)
            throw Error(file.path(), "cannot read the beauty RGBA: " + OIIO::geterror());
        OIIO::ImageSpec part = spec;
        part.nchannels = hi - lo;
        part.channelnames.assign(spec.channelnames.begin() + lo, spec.channelnames.begin() + hi);
        part.channelformats.clear();
        part.format = OIIO::TypeDesc::FLOAT;
        OIIO::ImageBuf buf(part);
        if (!in->read_image(s, 0, lo, hi, OIIO::TypeDesc::FLOAT, buf.localpixels()))
            throw Error(file.path(), "cannot read the beauty RGBA: " + in->geterror());
        const int order4[4] = { r - lo, g - lo, b - lo, a < 0 ? -1 : a - lo };
        const float fill[4] = { 0.f, 0.f, 0.f, 1.f };
        const std::string names[4] = { "R", "G", "B", "A" };
        OIIO::ImageBuf rgba = OIIO::ImageBufAlgo::channels(buf, 4, order4, fill, names, false,
                                                           nthreads);
        if (roi.defined() && roi != rgba.roi())
            rgba = OIIO::ImageBufAlgo::crop(rgba, roi, nthreads);
        return rgba;
    }
    OIIO::ImageSpec spec(layer.spec());
    OIIO::ROI window = roi.defined() ? roi : layer.data_window();
    OIIO::ImageSpec out(window.width(), window.height(), 4, OIIO::TypeDesc::FLOAT);
    out.x = window.xbegin;
    out.y = window.ybegin;
    out.full_x = spec.full_x;
    out.full_y = spec.full_y;
    out.full_width = spec.full_width;
    out.full_height = spec.full_height;
    out.default_channel_names();
    return OIIO::ImageBuf(out, OIIO::InitializePixels::Yes);
}

}  // namespace idmatte::nodes
