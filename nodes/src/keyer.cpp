// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Keyer: a list resolved once per (list, layer), the core's matte kernel on the cached ranks,
// and the eyedropper through the core's pick / apply_pick.
#include <idmatte/error.h>
#include <idmatte/nodes/crypto.h>

#include "node_pvt.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imagebufalgo_util.h>

namespace idmatte::nodes {

namespace IBA = OIIO::ImageBufAlgo;

namespace {

std::shared_ptr<CryptoNode> crypto_input(const NodeRef& n, const std::string& context)
{
    auto c = std::dynamic_pointer_cast<CryptoNode>(n);
    if (!c)
        throw Error(ErrorKind::Usage, context, "input 'source' must be a CryptoSource or a Keyer, not a "
                                 + std::string(n->type()));
    return c;
}

// The image a Keyer makes over `r`, with the display window of its source.
OIIO::ImageSpec keyer_spec(const OIIO::ROI& r, const OIIO::ROI& display)
{
    OIIO::ImageSpec spec(r.width(), r.height(), 4, OIIO::TypeDesc::FLOAT);
    spec.x = r.xbegin, spec.y = r.ybegin;
    spec.set_roi_full(display);
    spec.channelnames = { "R", "G", "B", "A" };
    spec.alpha_channel = 3;
    return spec;
}

}  // namespace

CryptoLayer source_layer(const Node& node, const NodeRef& source, const Context& ctx)
{
    auto c = crypto_input(source, node.name().empty() ? node.type() : node.name());
    try {
        return c->crypto_layer(ctx);
    } catch (const InputFailed&) {
        throw;
    } catch (const std::exception& e) {
        // The source's failure (a file it cannot open) is that node's error.
        throw InputFailed(error_kind(e),
                          named(source->name().empty() ? source->type() : source->name(),
                                e.what()));
    }
}

Keyer::Keyer(std::string name)
    : CryptoNode(std::move(name), { { "source", true, "a CryptoSource (or a Keyer)" } },
                 {
                     { "matte_list", "", "the names to key (FORMAT.md list text)" },
                     { "single_selection", false, "each pick replaces the list" },
                     { "output", "rgba", "rgba, matte_only or premult" },
                     { "unpremult", false, "divide the source RGB by its alpha first" },
                 })
{
}

void Keyer::check_param(const std::string& name, const Value& v) const
{
    if (name == "matte_list") {
        try {
            parse_list(v.get<std::string>());  // unclosed quotes, a dangling '\'
        } catch (const std::exception& e) {
            throw Error(ErrorKind::Usage, context() + ".matte_list", e.what());
        }
    } else if (name == "output") {
        const std::string o = v.get<std::string>();
        if (o != "rgba" && o != "matte_only" && o != "premult")
            throw Error(ErrorKind::Usage, context() + ".output",
                        "unknown output '" + o + "' (expected rgba, matte_only or premult)");
    }
}

CryptoLayer Keyer::crypto_layer(const Context& ctx) const
{
    return source_layer(*this, required_input("source"), ctx);
}

std::vector<std::string> Keyer::entries() const { return parse_list(string_param("matte_list")); }

Selection Keyer::selection(const Context& ctx) const
{
    const CryptoLayer cl = crypto_layer(ctx);
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    // The layer and manifest objects are immutable and replaced (not changed) when their file
    // changes, so their addresses identify them while this node holds them.
    const std::string key = std::to_string(reinterpret_cast<uintptr_t>(cl.layer.get())) + "|"
                            + std::to_string(reinterpret_cast<uintptr_t>(cl.manifest.get()))
                            + "|" + string_param("matte_list");
    if (key != m_selection_key) {
        m_selection = Selection::resolve(entries(), *cl.manifest, cl.layer->hash());
        m_selection_key = key;
        m_selection_layer = cl;
    }
    return m_selection;
}

std::vector<std::string> Keyer::selected_names(const Context& ctx) const
{
    const CryptoLayer cl = crypto_layer(ctx);
    std::vector<std::string> out;
    const Selection selected = selection(ctx);  // held: ids() is a view into it
    for (uint32_t id : selected.ids()) {
        const std::string* name = cl.manifest->find_name(id);
        out.push_back(name ? *name : raw_id_entry(id));
    }
    return out;
}

PickRecord Keyer::edit(int x, int y, PickMode mode, const Context& ctx)
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);  // one edit at a time
    const CryptoLayer cl = crypto_layer(ctx);
    const bool replace = mode == PickMode::Add && bool_param("single_selection");
    const Selection current = replace ? Selection() : selection(ctx);
    PickRecord picked = pick_record(*cl.layer->ranks(), *cl.manifest, cl.layer->hash(), x, y,
                                    mode, replace ? std::vector<std::string>() : entries(),
                                    false, &current);
    if (picked.pick.found)
        set_param("matte_list", format_list(picked.entries));
    else
        picked.entries = entries();  // unchanged, even with single_selection
    return picked;
}

PickRecord Keyer::pick(int x, int y, const Context& ctx)
{
    try {
        return edit(x, y, PickMode::Add, ctx);
    } catch (const InputFailed&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(error_kind(e), context(), e.what());
    }
}

PickRecord Keyer::unpick(int x, int y, const Context& ctx)
{
    try {
        return edit(x, y, PickMode::Remove, ctx);
    } catch (const InputFailed&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(error_kind(e), context(), e.what());
    }
}

OIIO::ImageBuf Keyer::compute(const Context& ctx)
{
    const CryptoLayer cl = crypto_layer(ctx);
    const int nthreads = ctx.nthreads;
    std::shared_ptr<const OIIO::ImageBuf> source = input_image("source", ctx);
    const OIIO::ROI r = clip_roi(ctx.roi, source->roi());
    // Only the region's ranks are decoded (the cached whole layer serves it when decoded).
    const std::shared_ptr<const RankImage> ranks = ctx.roi.defined()
                                                       ? cl.layer->ranks(r, nthreads)
                                                       : cl.layer->ranks(nthreads);

    // One new RGBA image: the matte goes straight into its A (the kernel's ROI channel), then
    // one pass fills R, G, B from it and the source. Each pixel is touched twice, instead of
    // once per ImageBufAlgo step.
    OIIO::ImageBuf out(keyer_spec(r, source->roi_full()), OIIO::InitializePixels::No);
    OIIO::ROI alpha = r;
    alpha.chbegin = 3, alpha.chend = 4;
    if (!idmatte::matte(out, *ranks, selection(ctx), alpha, nthreads))
        throw Error(cl.layer->context(), out.geterror());

    const std::string output = string_param("output");
    if (output == "matte_only") {
        IBA::parallel_image(r, nthreads, [&](OIIO::ROI block) {
            for (int y = block.ybegin; y < block.yend; ++y) {
                float* px = static_cast<float*>(out.pixeladdr(block.xbegin, y));
                for (int x = block.xbegin; x < block.xend; ++x, px += 4)
                    px[0] = px[1] = px[2] = px[3];
            }
        });
        return out;
    }
    // Source RGB (straight colour when unpremult is on: divided by its alpha where that is not
    // 0, as ImageBufAlgo::unpremult), times the matte for premult. A local float source is read
    // in place; anything else is made one first.
    OIIO::ImageBuf converted;
    const OIIO::ImageBuf* src = source.get();
    if (!src->localpixels() || src->spec().format != OIIO::TypeDesc::FLOAT) {
        converted = IBA::copy(*src, OIIO::TypeDesc::FLOAT, r, nthreads);
        src = &converted;
    }
    const int nch = src->nchannels();
    const int src_alpha = src->spec().alpha_channel >= 0 ? src->spec().alpha_channel
                                                         : src->spec().channelindex("A");
    const bool unpremult = bool_param("unpremult") && src_alpha >= 0;
    const bool premult = output == "premult";
    IBA::parallel_image(r, nthreads, [&](OIIO::ROI block) {
        for (int y = block.ybegin; y < block.yend; ++y) {
            const float* in = static_cast<const float*>(src->pixeladdr(block.xbegin, y));
            float* px = static_cast<float*>(out.pixeladdr(block.xbegin, y));
            for (int x = block.xbegin; x < block.xend; ++x, in += nch, px += 4) {
                const float a = unpremult ? in[src_alpha] : 0.f;
                const float m = premult ? px[3] : 1.f;
                for (int c = 0; c < 3; ++c) {
                    const float v = c < nch ? in[c] : 0.f;
                    px[c] = (unpremult && a != 0.f ? v / a : v) * m;
                }
            }
        }
    });
    return out;
}

Layout Keyer::compute_layout(const Context& ctx) const
{
    crypto_layer(ctx);  // the source must be a crypto node with its layer
    const Layout source = input_layout("source", ctx);
    Layout out;
    out.data_window = clip_roi(ctx.roi, source.data_window);
    out.data_window.chbegin = 0, out.data_window.chend = 4;
    out.display_window = source.display_window;
    out.channels = { "R", "G", "B", "A" };
    return out;
}

}  // namespace idmatte::nodes
