// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// encrypt: one matte added to a layer as a new named id (Psyop's Encryptomatte), over, under
// or plus the ids already there.
#include "authored_layer_pvt.h"

#include "../file/exr_input_pvt.h"

#include <idmatte/author.h>
#include <idmatte/error.h>

#include <algorithm>

namespace idmatte {

using pvt::in_quotes;
using pvt::roi_text;

const char* encrypt_mode_name(EncryptMode mode)
{
    switch (mode) {
    case EncryptMode::Over: return "over";
    case EncryptMode::Under: return "under";
    case EncryptMode::Plus: return "plus";
    }
    return "over";
}

EncryptMode parse_encrypt_mode(std::string_view name, std::string_view context)
{
    for (EncryptMode mode : { EncryptMode::Over, EncryptMode::Under, EncryptMode::Plus })
        if (name == encrypt_mode_name(mode))
            return mode;
    throw Error(ErrorKind::Usage, context,
                "unknown encrypt mode " + in_quotes(name) + " (expected over, under or plus)");
}

namespace {

    // The matte's channel: the one asked for, else A, else Y, else the only one.
    int matte_channel(const OIIO::ImageBuf& matte, const std::string& asked,
                      const std::string& context)
    {
        const OIIO::ImageSpec& spec = matte.spec();
        if (!asked.empty()) {
            const int c = spec.channelindex(asked);
            if (c < 0)
                throw Error(ErrorKind::Usage, context, "the matte has no channel " + in_quotes(asked));
            return c;
        }
        for (const char* name : { "A", "Y" })
            if (spec.channelindex(name) >= 0)
                return spec.channelindex(name);
        if (spec.nchannels == 1)
            return 0;
        throw Error(ErrorKind::Usage, context,
                    "the matte has no A or Y channel and " + std::to_string(spec.nchannels)
                        + " channels: name the one to use");
    }

    // The matte's values over `region` (layer coordinates), one float per pixel, 0 where it
    // has none. `shift` maps a layer pixel to the matte's.
    std::vector<float> matte_values(const OIIO::ImageBuf& matte, int channel,
                                    const OIIO::ROI& region, int shift_x, int shift_y,
                                    const std::string& context)
    {
        std::vector<float> values(size_t(region.npixels()), 0.f);
        OIIO::ROI src = region;
        src.xbegin += shift_x, src.xend += shift_x, src.ybegin += shift_y, src.yend += shift_y;
        src.chbegin = channel, src.chend = channel + 1;
        // get_pixels fills what lies outside the matte's data window with 0.
        if (!matte.get_pixels(src, OIIO::TypeDesc::FLOAT, values.data()))
            throw Error(ErrorKind::Input, context, "cannot read the matte: " + matte.geterror());
        return values;
    }

}  // namespace

LayerRef encrypt(const Layer& layer, std::string_view name, const OIIO::ImageBuf& matte,
                 const EncryptOptions& options, OIIO::ROI roi, int nthreads)
{
    const std::string context = layer.context();
    if (name.empty())
        throw Error(ErrorKind::Usage, context, "the encrypted matte needs a name");
    if (!matte.initialized())
        throw Error(ErrorKind::Usage, context, "the matte holds no image");
    const int depth = pvt::checked_depth(options.depth, layer.depth(), context);
    const uint32_t id = hash_name(name, layer.hash());
    const std::string* owner = layer.manifest().find_name(id);
    if (owner && *owner != name)
        throw Error(ErrorKind::Usage, context, "name collision: " + in_quotes(name) + " has the id "
                                                   + id_hex(id) + ", which the manifest gives to "
                                                   + in_quotes(*owner));

    // Where the matte's pixels are: at the layer's coordinates when its window holds the
    // layer's, else aligned to the layer's data window when it has that size (an array).
    const OIIO::ROI dw = layer.data_window(), mw = matte.roi();
    int shift_x = 0, shift_y = 0;
    OIIO::ROI region = pvt::window_union(dw, mw);
    if (!(mw.xbegin <= dw.xbegin && mw.ybegin <= dw.ybegin && mw.xend >= dw.xend
          && mw.yend >= dw.yend)) {
        if (mw.width() != dw.width() || mw.height() != dw.height())
            throw Error(ErrorKind::Usage, context,
                        "the matte is " + std::to_string(mw.width()) + "x"
                            + std::to_string(mw.height()) + " " + roi_text(mw)
                            + ", the layer's data window is " + std::to_string(dw.width()) + "x"
                            + std::to_string(dw.height()) + " " + roi_text(dw));
        shift_x = mw.xbegin - dw.xbegin, shift_y = mw.ybegin - dw.ybegin;
        region = dw;
    }
    if (roi.defined())
        region = OIIO::roi_intersection(region, roi);
    if (region.width() <= 0 || region.height() <= 0)
        throw Error(ErrorKind::Usage, context, "the region " + roi_text(roi) + " is empty");
    const std::vector<float> alpha = matte_values(
        matte, matte_channel(matte, options.channel, context), region, shift_x, shift_y, context);
    const std::shared_ptr<const RankImage> ranks = layer.ranks(nthreads);

    std::vector<Manifest::Entry> entries = layer.manifest().entries();
    entries.push_back({ std::string(name), id });
    pvt::AuthoredLayer out;
    out.name = layer.name();
    out.source = layer.file_path() + " + encrypt " + in_quotes(name);
    out.hash = layer.hash();
    out.manifest = Manifest(std::move(entries));
    out.region = region;
    out.display = layer.display_window();
    out.depth = depth;
    const EncryptMode mode = options.mode;
    return pvt::make_layer(
        out,
        [&](int x, int y, pvt::PixelPairs& pairs) {
            const double a = std::clamp(
                double(alpha[size_t(y - region.ybegin) * size_t(region.width())
                             + size_t(x - region.xbegin)]),
                0.0, 1.0);
            if (const uint32_t* ids = ranks->ids(x, y)) {
                const float* cov = ranks->coverage(x, y);
                for (int k = 0; k < ranks->depth(); ++k)
                    pairs.add(ids[k], cov[k]);
            }
            double c = a;
            if (mode == EncryptMode::Over)
                pairs.scale(1.0 - a);
            else if (mode == EncryptMode::Under)
                c = std::max(0.0, a * (1.0 - pairs.sum()));
            if (a != 0.0)
                pairs.mark_covered();
            pairs.add(id, c);
        },
        options.warnings, nthreads);
}

}  // namespace idmatte
