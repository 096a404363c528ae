// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Keyable, Preview and Decrypt: the core's kernels on a source's cached ranks, as RGBA images.
#include <idmatte/decrypt.h>
#include <idmatte/error.h>
#include <idmatte/nodes/crypto.h>

#include "node_pvt.h"

#include <OpenImageIO/imagebufalgo.h>

#include <map>

namespace idmatte::nodes {

namespace IBA = OIIO::ImageBufAlgo;

namespace {

// RGB -> RGBA with A = 1 (so every image node gives four channels).
OIIO::ImageBuf with_opaque_alpha(const OIIO::ImageBuf& rgb, int nthreads)
{
    const int order[4] = { 0, 1, 2, -1 };
    const float fill[4] = { 0.f, 0.f, 0.f, 1.f };
    const std::string names[4] = { "R", "G", "B", "A" };
    return IBA::channels(rgb, 4, order, fill, names, false, nthreads);
}

OIIO::ROI ranks_roi(OIIO::ROI roi, const RankImage& ranks)
{
    return clip_roi(roi, ranks.roi());
}

// A channel name EXR and compositors accept, unique among `used`.
std::string channel_name(const std::string& name, std::map<std::string, int>& used)
{
    std::string out;
    for (char c : name)
        out += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-') ? c : '_';
    if (out.empty())
        out = "_";
    int& n = used[out];
    const std::string unique = n == 0 ? out : out + "_" + std::to_string(n);
    ++n;
    if (unique != out)
        ++used[unique];
    return unique;
}

}  // namespace

Keyable::Keyable(std::string name)
    : Node(std::move(name), { { "source", true, "a CryptoSource (or a Keyer)" } }, {})
{
}

OIIO::ImageBuf Keyable::compute(OIIO::ROI roi, int nthreads)
{
    const CryptoLayer cl = source_layer(*this, required_input("source"));
    const auto ranks = cl.layer->ranks(nthreads);
    return with_opaque_alpha(keyable(*ranks, ranks_roi(roi, *ranks), nthreads), nthreads);
}

Preview::Preview(std::string name)
    : Node(std::move(name),
           { { "source", true, "a CryptoSource (or a Keyer)" },
             { "highlight", false, "a Keyer whose selection is highlighted" } },
           { { "mode", "colors", "colors or edges" } })
{
}

void Preview::check_param(const std::string& name, const Value& v) const
{
    if (name == "mode") {
        try {
            parse_preview_mode(v.get<std::string>());
        } catch (const Error& e) {
            throw Error(context() + ".mode", "unknown mode '" + v.get<std::string>()
                                                 + "' (expected colors or edges)");
        }
    }
}

OIIO::ImageBuf Preview::compute(OIIO::ROI roi, int nthreads)
{
    const CryptoLayer cl = source_layer(*this, required_input("source"));
    const auto ranks = cl.layer->ranks(nthreads);
    Selection highlight;
    if (NodeRef h = input("highlight")) {
        auto keyer = std::dynamic_pointer_cast<Keyer>(h);
        if (!keyer)
            throw Error(context(), "input 'highlight' must be a Keyer, not a "
                                       + std::string(h->type()));
        highlight = keyer->selection();
    }
    return with_opaque_alpha(preview(*ranks, parse_preview_mode(string_param("mode")), highlight,
                                     ranks_roi(roi, *ranks), nthreads),
                             nthreads);
}

Decrypt::Decrypt(std::string name)
    : Node(std::move(name), { { "source", true, "a CryptoSource (or a Keyer)" } }, {})
{
}

OIIO::ImageBuf Decrypt::compute(OIIO::ROI roi, int nthreads)
{
    const CryptoLayer cl = source_layer(*this, required_input("source"));
    const auto ranks = cl.layer->ranks(nthreads);
    const OIIO::ROI r = ranks_roi(roi, *ranks);
    const std::vector<SparseMatte> mattes = decrypt(*ranks, *cl.manifest, r, nthreads);
    if (mattes.empty())
        throw Error(cl.layer->context(), "no manifest names to decrypt");
    OIIO::ImageSpec spec(r.width(), r.height(), int(mattes.size()), OIIO::TypeDesc::FLOAT);
    spec.x = r.xbegin;
    spec.y = r.ybegin;
    const OIIO::ROI& full = ranks->display_window();
    spec.full_x = full.xbegin;
    spec.full_y = full.ybegin;
    spec.full_width = full.width();
    spec.full_height = full.height();
    std::map<std::string, int> used;
    for (size_t i = 0; i < mattes.size(); ++i) {
        spec.channelnames[i] = channel_name(mattes[i].name, used);
        spec.attribute("idmatte/decrypt/" + spec.channelnames[i], mattes[i].name);
    }
    OIIO::ImageBuf out(spec, OIIO::InitializePixels::Yes);
    for (size_t i = 0; i < mattes.size(); ++i) {
        const SparseMatte& m = mattes[i];
        if (!m.bbox.defined() || m.pixels.empty())
            continue;
        OIIO::ROI box = m.bbox;
        box.chbegin = int(i);
        box.chend = int(i) + 1;
        out.set_pixels(box, OIIO::TypeDesc::FLOAT, m.pixels.data());
    }
    return out;
}

}  // namespace idmatte::nodes
