// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Keyable, Preview and Decrypt: the core's kernels on a source's ranks (only the region's), as
// images.
#include <idmatte/decrypt.h>
#include <idmatte/error.h>
#include <idmatte/file_names.h>
#include <idmatte/nodes/crypto.h>

#include "node_pvt.h"

#include <OpenImageIO/imagebufalgo.h>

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

// The ranks of the layer over the context's region (decoded for it alone, or served from the
// cached whole layer), and that region clipped to the data window.
struct RegionRanks {
    std::shared_ptr<const RankImage> ranks;
    OIIO::ROI roi;
};

RegionRanks region_ranks(const Layer& layer, const Context& ctx)
{
    RegionRanks out;
    out.ranks = ctx.roi.defined() ? layer.ranks(ctx.roi, ctx.nthreads) : layer.ranks(ctx.nthreads);
    out.roi = clip_roi(ctx.roi, out.ranks->roi());
    return out;
}

// The layout of a kernel's image over the context's region of `layer`.
Layout ranks_layout(const Layer& layer, const Context& ctx, std::vector<std::string> channels)
{
    Layout out;
    out.data_window = clip_roi(ctx.roi, layer.data_window());
    out.data_window.chbegin = 0, out.data_window.chend = int(channels.size());
    out.display_window = layer.display_window();
    out.channels = std::move(channels);
    return out;
}

}  // namespace

Keyable::Keyable(std::string name)
    : Node(std::move(name), { { "source", true, "a CryptoSource (or a Keyer)" } }, {})
{
}

OIIO::ImageBuf Keyable::compute(const Context& ctx)
{
    const CryptoLayer cl = source_layer(*this, required_input("source"), ctx);
    const RegionRanks rr = region_ranks(*cl.layer, ctx);
    return with_opaque_alpha(keyable(*rr.ranks, rr.roi, ctx.nthreads), ctx.nthreads);
}

Layout Keyable::compute_layout(const Context& ctx) const
{
    const CryptoLayer cl = source_layer(*this, required_input("source"), ctx);
    return ranks_layout(*cl.layer, ctx, { "R", "G", "B", "A" });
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
            throw Error(ErrorKind::Usage, context() + ".mode",
                        "unknown mode '" + v.get<std::string>() + "' (expected colors or edges)");
        }
    }
}

OIIO::ImageBuf Preview::compute(const Context& ctx)
{
    const CryptoLayer cl = source_layer(*this, required_input("source"), ctx);
    const RegionRanks rr = region_ranks(*cl.layer, ctx);
    Selection highlight;
    if (NodeRef h = input("highlight")) {
        auto keyer = std::dynamic_pointer_cast<Keyer>(h);
        if (!keyer)
            throw Error(ErrorKind::Usage, context(),
                        "input 'highlight' must be a Keyer, not a " + std::string(h->type()));
        highlight = keyer->selection(ctx);
    }
    return with_opaque_alpha(preview(*rr.ranks, parse_preview_mode(string_param("mode")),
                                     highlight, rr.roi, ctx.nthreads),
                             ctx.nthreads);
}

Layout Preview::compute_layout(const Context& ctx) const
{
    const CryptoLayer cl = source_layer(*this, required_input("source"), ctx);
    return ranks_layout(*cl.layer, ctx, { "R", "G", "B", "A" });
}

Decrypt::Decrypt(std::string name)
    : Node(std::move(name), { { "source", true, "a CryptoSource (or a Keyer)" } }, {})
{
}

OIIO::ImageBuf Decrypt::compute(const Context& ctx)
{
    const CryptoLayer cl = source_layer(*this, required_input("source"), ctx);
    const RegionRanks rr = region_ranks(*cl.layer, ctx);
    const std::vector<SparseMatte> mattes = decrypt(*rr.ranks, *cl.manifest, rr.roi,
                                                    ctx.nthreads);
    if (mattes.empty())
        throw Error(ErrorKind::Input, cl.layer->context(), "no manifest names to decrypt");
    return decrypt_image(mattes, rr.roi, rr.ranks->display_window(), cl.layer->context());
}

Layout Decrypt::compute_layout(const Context& ctx) const
{
    const CryptoLayer cl = source_layer(*this, required_input("source"), ctx);
    std::vector<std::string> names;
    std::vector<uint32_t> ids;
    for (const Manifest::Entry& e : cl.manifest->entries()) {
        names.push_back(e.name);
        ids.push_back(e.id);
    }
    if (names.empty())
        throw Error(ErrorKind::Input, cl.layer->context(), "no manifest names to decrypt");
    return ranks_layout(*cl.layer, ctx, channel_names(names, ids));
}

}  // namespace idmatte::nodes
