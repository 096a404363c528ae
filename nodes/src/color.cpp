// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Colour through OpenColorIO inside a matte: transforms from JSON, processors built once per
// (transform, config), applied with the CPU processor on packed rows in parallel.
#include <idmatte/color.h>
#include <idmatte/error.h>
#include <idmatte/nodes/color.h>

#include "node_pvt.h"

#include <OpenColorIO/OpenColorIO.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imagebufalgo_util.h>

#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>

namespace idmatte::nodes {

namespace OCIO = OCIO_NAMESPACE;
namespace IBA = OIIO::ImageBufAlgo;

namespace {

// ---------------------------------------------------------------------------------------------
// Transforms from JSON

struct TransformKind {
    const char* type;
    std::vector<const char*> numbers3;  // [r, g, b] arrays
    std::vector<const char*> numbers;   // plain numbers
    std::vector<const char*> strings;
    std::vector<const char*> required;
};

const std::vector<TransformKind>& kinds()
{
    static const std::vector<TransformKind> k = {
        { "cdl", { "slope", "offset", "power" }, { "sat" }, {}, {} },
        { "exposure_contrast", {}, { "exposure", "contrast", "pivot" }, {}, {} },
        { "colorspace", {}, {}, { "src", "dst" }, { "dst" } },
        { "look", {}, {}, { "name", "src", "dst" }, { "name" } },
        { "display", {}, {}, { "src", "display", "view" }, { "display" } },
    };
    return k;
}

bool listed(const std::vector<const char*>& names, const std::string& key)
{
    for (const char* n : names)
        if (key == n)
            return true;
    return false;
}

double number(const Value& t, const char* key, double fallback)
{
    return t.contains(key) ? t[key].get<double>() : fallback;
}

void triple(const Value& t, const char* key, double fallback, double out[3])
{
    for (int i = 0; i < 3; ++i)
        out[i] = t.contains(key) ? t[key][size_t(i)].get<double>() : fallback;
}

std::string text(const Value& t, const char* key, const char* fallback)
{
    return t.contains(key) ? t[key].get<std::string>() : std::string(fallback);
}

OCIO::ConstTransformRcPtr make_transform(const Value& t, const OCIO::ConstConfigRcPtr& config)
{
    const std::string type = t["type"].get<std::string>();
    if (type == "cdl") {
        OCIO::CDLTransformRcPtr cdl = OCIO::CDLTransform::Create();
        double v[3];
        triple(t, "slope", 1.0, v);
        cdl->setSlope(v);
        triple(t, "offset", 0.0, v);
        cdl->setOffset(v);
        triple(t, "power", 1.0, v);
        cdl->setPower(v);
        cdl->setSat(number(t, "sat", 1.0));
        return cdl;
    }
    if (type == "exposure_contrast") {
        OCIO::ExposureContrastTransformRcPtr ec = OCIO::ExposureContrastTransform::Create();
        ec->setStyle(OCIO::EXPOSURE_CONTRAST_LINEAR);
        ec->setExposure(number(t, "exposure", 0.0));
        ec->setContrast(number(t, "contrast", 1.0));
        ec->setPivot(number(t, "pivot", 0.18));
        return ec;
    }
    if (type == "colorspace") {
        OCIO::ColorSpaceTransformRcPtr cs = OCIO::ColorSpaceTransform::Create();
        cs->setSrc(text(t, "src", OCIO::ROLE_SCENE_LINEAR).c_str());
        cs->setDst(text(t, "dst", "").c_str());
        return cs;
    }
    if (type == "look") {
        OCIO::LookTransformRcPtr look = OCIO::LookTransform::Create();
        look->setSrc(text(t, "src", OCIO::ROLE_SCENE_LINEAR).c_str());
        look->setDst(text(t, "dst", OCIO::ROLE_SCENE_LINEAR).c_str());
        look->setLooks(text(t, "name", "").c_str());
        return look;
    }
    // display
    OCIO::DisplayViewTransformRcPtr dv = OCIO::DisplayViewTransform::Create();
    const std::string display = text(t, "display", "");
    std::string view = text(t, "view", "");
    if (view.empty())
        view = config->getDefaultView(display.c_str());
    dv->setSrc(text(t, "src", OCIO::ROLE_SCENE_LINEAR).c_str());
    dv->setDisplay(display.c_str());
    dv->setView(view.c_str());
    return dv;
}

// ---------------------------------------------------------------------------------------------
// Configs and processors, built once and shared (both are immutable and thread-safe)

OCIO::ConstConfigRcPtr config_for(const std::string& path)
{
    static std::mutex mutex;
    static std::map<std::string, OCIO::ConstConfigRcPtr> configs;
    std::lock_guard<std::mutex> lock(mutex);
    auto it = configs.find(path);
    if (it != configs.end())
        return it->second;
    try {
        return configs[path] = OCIO::Config::CreateFromFile(path.c_str());
    } catch (const OCIO::Exception& e) {
        throw Error(path, std::string("cannot load the OCIO config: ") + e.what());
    }
}

OCIO::ConstCPUProcessorRcPtr processor_for(const Value& transform, const std::string& config)
{
    const std::string path = config.empty() ? default_ocio_config() : config;
    if (path.empty())
        throw Error(ErrorKind::Usage, "OCIO", "no OCIO config: set $OCIO, or install idmatte with its shipped config");
    const std::string key = path + "\n" + transform.dump();
    static std::mutex mutex;
    static std::map<std::string, OCIO::ConstCPUProcessorRcPtr> processors;
    {
        std::lock_guard<std::mutex> lock(mutex);
        auto it = processors.find(key);
        if (it != processors.end())
            return it->second;
    }
    OCIO::ConstConfigRcPtr cfg = config_for(path);
    OCIO::ConstCPUProcessorRcPtr cpu;
    try {
        cpu = cfg->getProcessor(make_transform(transform, cfg))->getDefaultCPUProcessor();
    } catch (const OCIO::Exception& e) {
        throw Error("OCIO", transform.dump() + ": " + e.what());
    }
    std::lock_guard<std::mutex> lock(mutex);
    // A slider drag makes a new transform per step: keep the cache bounded.
    if (processors.size() >= 64)
        processors.clear();
    processors[key] = cpu;
    return cpu;
}

int alpha_index(const OIIO::ImageSpec& spec)
{
    if (spec.alpha_channel >= 0)
        return spec.alpha_channel;
    return spec.channelindex("A");
}

}  // namespace

// ---------------------------------------------------------------------------------------------

void check_transform(const Value& t, std::string_view context)
{
    const std::string ctx(context);
    if (!t.is_object())
        throw Error(ctx, std::string("a transform must be an object, got ") + value_type_name(t));
    if (!t.contains("type") || !t["type"].is_string())
        throw Error(ctx, "a transform needs a \"type\" (cdl, exposure_contrast, colorspace, "
                         "look or display)");
    const std::string type = t["type"].get<std::string>();
    const TransformKind* kind = nullptr;
    for (const TransformKind& k : kinds())
        if (type == k.type)
            kind = &k;
    if (!kind)
        throw Error(ctx, "unknown transform type '" + type
                             + "' (expected cdl, exposure_contrast, colorspace, look or display)");
    for (auto it = t.begin(); it != t.end(); ++it) {
        const std::string& key = it.key();
        const Value& v = it.value();
        if (key == "type")
            continue;
        if (listed(kind->numbers3, key)) {
            if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number()
                || !v[2].is_number())
                throw Error(ctx, type + "." + key + ": expected 3 numbers, got " + v.dump());
        } else if (listed(kind->numbers, key)) {
            if (!v.is_number())
                throw Error(ctx, type + "." + key + ": expected a number, got " + v.dump());
        } else if (listed(kind->strings, key)) {
            if (!v.is_string())
                throw Error(ctx, type + "." + key + ": expected a string, got " + v.dump());
        } else {
            throw Error(ctx, "unknown key '" + key + "' in a " + type + " transform");
        }
    }
    for (const char* r : kind->required)
        if (!t.contains(r) || t[r].get<std::string>().empty())
            throw Error(ctx, std::string("a ") + type + " transform needs \"" + r + "\"");
}

OIIO::ImageBuf apply_color(const OIIO::ImageBuf& image, const OIIO::ImageBuf* matte,
                           const Value& transform, bool premultiplied, const std::string& config,
                           OIIO::ROI roi, int nthreads)
{
    check_transform(transform, "transform");
    const OCIO::ConstCPUProcessorRcPtr cpu = processor_for(transform, config);
    if (image.nchannels() < 3)
        throw Error(image.name().empty() ? "image" : image.name(),
                    "colour needs R, G, B (the image has "
                        + std::to_string(image.nchannels()) + " channels)");
    const OIIO::ROI r = clip_roi(roi, image.roi());
    // The output starts as the input, bit for bit: pixels outside the matte stay as they are.
    // A local float input is copied row by row (ImageBufAlgo::copy over a ROI goes through
    // its pixel iterators, several times slower).
    OIIO::ImageBuf out;
    if (image.localpixels() && image.spec().format == OIIO::TypeDesc::FLOAT) {
        OIIO::ImageSpec spec = image.spec();
        spec.x = r.xbegin, spec.y = r.ybegin, spec.width = r.width(), spec.height = r.height();
        out.reset(spec, OIIO::InitializePixels::No);
        IBA::parallel_image(r, nthreads, [&](OIIO::ROI block) {
            for (int y = block.ybegin; y < block.yend; ++y)
                std::memcpy(out.pixeladdr(block.xbegin, y), image.pixeladdr(block.xbegin, y),
                            size_t(block.width()) * spec.pixel_bytes());
        });
    } else {
        out = IBA::copy(image, OIIO::TypeDesc::FLOAT, r, nthreads);
    }
    if (out.has_error())
        throw Error("image", out.geterror());
    // The matte read in place when it is a local float image covering the region (a Keyer's
    // output), else as a float plane of its own.
    OIIO::ImageBuf plane;
    const float* mattes = nullptr;
    size_t mstride = 1, mrow_stride = size_t(r.width());
    if (matte && matte->localpixels() && matte->spec().format == OIIO::TypeDesc::FLOAT
        && matte->xbegin() <= r.xbegin && matte->xend() >= r.xend
        && matte->ybegin() <= r.ybegin && matte->yend() >= r.yend) {
        const int ch = matte_channel(*matte);
        mattes = static_cast<const float*>(matte->pixeladdr(r.xbegin, r.ybegin)) + ch;
        mstride = size_t(matte->nchannels());
        mrow_stride = size_t(matte->scanline_stride()) / sizeof(float);
    } else if (matte) {
        plane = matte_plane(*matte, r, nthreads);
        mattes = static_cast<const float*>(plane.localpixels());
    }
    const int nch = out.nchannels();
    const int alpha = premultiplied ? alpha_index(out.spec()) : -1;

    std::mutex error_mutex;
    std::string error;
    IBA::parallel_image(r, nthreads, [&](OIIO::ROI block) {
        std::vector<float> colour(size_t(block.width()) * 3);
        std::vector<int> xs(size_t(block.width()));
        for (int y = block.ybegin; y < block.yend; ++y) {
            float* row = static_cast<float*>(out.pixeladdr(block.xbegin, y));
            const float* mrow = mattes ? mattes + size_t(y - r.ybegin) * mrow_stride
                                                    + size_t(block.xbegin - r.xbegin) * mstride
                                       : nullptr;
            // Gather the pixels inside the matte, as straight colour.
            int n = 0;
            for (int i = 0; i < block.width(); ++i) {
                if (mrow && mrow[size_t(i) * mstride] == 0.f)
                    continue;
                const float* px = row + size_t(i) * size_t(nch);
                const float a = alpha >= 0 ? px[alpha] : 1.f;
                const float k = (alpha >= 0 && a != 0.f) ? a : 1.f;
                for (int c = 0; c < 3; ++c)
                    colour[size_t(n) * 3 + size_t(c)] = k == 1.f ? px[c] : px[c] / k;
                xs[size_t(n)] = i;
                ++n;
            }
            if (n == 0)
                continue;
            try {
                OCIO::PackedImageDesc desc(colour.data(), n, 1, 3);
                cpu->apply(desc);
            } catch (const std::exception& e) {
                std::lock_guard<std::mutex> lock(error_mutex);
                error = e.what();
                return;
            }
            // Mix: (1 - m) * in + m * ocio(in), which is the input where m = 0 and the
            // transform's result exactly where m = 1; then premultiply back.
            for (int j = 0; j < n; ++j) {
                const int i = xs[size_t(j)];
                float* px = row + size_t(i) * size_t(nch);
                const float m = mrow ? mrow[size_t(i) * mstride] : 1.f;
                const float a = alpha >= 0 ? px[alpha] : 1.f;
                const float k = (alpha >= 0 && a != 0.f) ? a : 1.f;
                for (int c = 0; c < 3; ++c) {
                    const float in = k == 1.f ? px[c] : px[c] / k;
                    const float mixed = (1.f - m) * in + m * colour[size_t(j) * 3 + size_t(c)];
                    px[c] = k == 1.f ? mixed : mixed * k;
                }
            }
        }
    });
    if (!error.empty())
        throw Error("OCIO", error);
    return out;
}

int matte_channel(const OIIO::ImageBuf& matte)
{
    const int a = matte.spec().channelindex("A");
    return a >= 0 ? a : 0;
}

OIIO::ImageBuf matte_plane(const OIIO::ImageBuf& matte, OIIO::ROI roi, int nthreads)
{
    const int ch[1] = { matte_channel(matte) };
    OIIO::ImageBuf plane = IBA::channels(matte, 1, ch, {}, {}, false, nthreads);
    if (plane.spec().format != OIIO::TypeDesc::FLOAT || plane.roi() != roi) {
        OIIO::ImageBuf cropped = IBA::crop(plane, roi, nthreads);
        plane = IBA::copy(cropped, OIIO::TypeDesc::FLOAT, {}, nthreads);
    }
    if (plane.has_error())
        throw Error("matte", plane.geterror());
    return plane;
}

// ---------------------------------------------------------------------------------------------

MatteGrade::MatteGrade(std::string name)
    : Node(std::move(name),
           { { "image", true, "the image to grade" },
             { "matte", false, "the matte (its A channel); none: everywhere" } },
           {
               { "transform", Value { { "type", "exposure_contrast" }, { "exposure", 0.0 } },
                 "the OpenColorIO transform (cdl, exposure_contrast, colorspace, look)" },
               { "premultiplied", true, "the image has associated alpha" },
               { "config", "", "an .ocio config; empty: $OCIO, else the shipped one" },
           })
{
}

void MatteGrade::check_param(const std::string& name, const Value& v) const
{
    if (name == "transform")
        check_transform(v, context() + ".transform");
}

OIIO::ImageBuf MatteGrade::compute(OIIO::ROI roi, int nthreads)
{
    std::shared_ptr<const OIIO::ImageBuf> image = input_image("image", roi, nthreads);
    std::shared_ptr<const OIIO::ImageBuf> matte;
    if (input("matte"))
        matte = input_image("matte", roi, nthreads);
    return apply_color(*image, matte.get(), value("transform"), bool_param("premultiplied"),
                       string_param("config"), clip_roi(roi, image->roi()), nthreads);
}

ColorConvert::ColorConvert(std::string name)
    : Node(std::move(name), { { "image", true, "the image to convert" } },
           {
               { "src", "scene_linear", "the image's colour space" },
               { "dst", "", "the colour space to convert to" },
               { "display", "", "or: the display to convert to" },
               { "view", "", "the display's view (empty: its default)" },
               { "premultiplied", true, "the image has associated alpha" },
               { "config", "", "an .ocio config; empty: $OCIO, else the shipped one" },
           })
{
}

void ColorConvert::check_param(const std::string&, const Value&) const {}

OIIO::ImageBuf ColorConvert::compute(OIIO::ROI roi, int nthreads)
{
    std::shared_ptr<const OIIO::ImageBuf> image = input_image("image", roi, nthreads);
    Value t;
    if (!string_param("display").empty())
        t = { { "type", "display" }, { "src", string_param("src") },
              { "display", string_param("display") }, { "view", string_param("view") } };
    else if (!string_param("dst").empty())
        t = { { "type", "colorspace" }, { "src", string_param("src") },
              { "dst", string_param("dst") } };
    else
        throw Error(context(), "set 'dst' (a colour space) or 'display'");
    return apply_color(*image, nullptr, t, bool_param("premultiplied"), string_param("config"),
                       clip_roi(roi, image->roi()), nthreads);
}

// ---------------------------------------------------------------------------------------------

Merge::Merge(std::string name)
    : Node(std::move(name),
           { { "fg", true, "the foreground (associated alpha)" },
             { "bg", true, "the background" },
             { "mask", false, "limits the merge (its A channel)" } },
           { { "operation", "over", "over" } })
{
}

void Merge::check_param(const std::string& name, const Value& v) const
{
    if (name == "operation" && v.get<std::string>() != "over")
        throw Error(context() + ".operation",
                    "unknown operation '" + v.get<std::string>() + "' (expected over)");
}

OIIO::ImageBuf Merge::compute(OIIO::ROI roi, int nthreads)
{
    std::shared_ptr<const OIIO::ImageBuf> fg = input_image("fg", roi, nthreads);
    std::shared_ptr<const OIIO::ImageBuf> bg = input_image("bg", roi, nthreads);
    const OIIO::ROI r = roi.defined() ? roi : OIIO::roi_union(fg->roi(), bg->roi());
    OIIO::ImageBuf over = IBA::over(*fg, *bg, r, nthreads);
    if (over.has_error())
        throw Error(context(), over.geterror());
    if (!input("mask"))
        return over;
    // bg + mask * (over - bg)
    std::shared_ptr<const OIIO::ImageBuf> mask = input_image("mask", r, nthreads);
    const OIIO::ImageBuf plane = matte_plane(*mask, over.roi(), nthreads);
    const int spread[4] = { 0, 0, 0, 0 };
    const OIIO::ImageBuf m4 = IBA::channels(plane, over.nchannels() < 4 ? over.nchannels() : 4,
                                            spread, {}, {}, false, nthreads);
    const OIIO::ImageBuf base = IBA::crop(*bg, over.roi(), nthreads);
    const OIIO::ImageBuf diff = IBA::sub(over, base, {}, nthreads);
    OIIO::ImageBuf out = IBA::mad(diff, m4, base, {}, nthreads);
    if (out.has_error())
        throw Error(context(), out.geterror());
    out.specmod().channelnames = over.spec().channelnames;
    out.specmod().alpha_channel = over.spec().alpha_channel;
    return out;
}

}  // namespace idmatte::nodes
