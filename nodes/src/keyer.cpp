// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Keyer: a list resolved once per (list, layer), the core's matte kernel on the cached ranks,
// and the eyedropper through the core's pick / apply_pick.
#include <idmatte/error.h>
#include <idmatte/nodes/crypto.h>

#include "node_pvt.h"

#include <OpenImageIO/imagebufalgo.h>

namespace idmatte::nodes {

namespace IBA = OIIO::ImageBufAlgo;

namespace {

std::shared_ptr<CryptoNode> crypto_input(const NodeRef& n, const std::string& context)
{
    auto c = std::dynamic_pointer_cast<CryptoNode>(n);
    if (!c)
        throw Error(context, "input 'source' must be a CryptoSource or a Keyer, not a "
                                 + std::string(n->type()));
    return c;
}

}  // namespace

CryptoLayer source_layer(const Node& node, const NodeRef& source)
{
    auto c = crypto_input(source, node.name().empty() ? node.type() : node.name());
    try {
        return c->crypto_layer();
    } catch (const InputFailed&) {
        throw;
    } catch (const std::exception& e) {
        // The source's failure (a file it cannot open) is that node's error.
        throw InputFailed(named(source->name().empty() ? source->type() : source->name(),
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
            throw Error(context() + ".matte_list", e.what());
        }
    } else if (name == "output") {
        const std::string o = v.get<std::string>();
        if (o != "rgba" && o != "matte_only" && o != "premult")
            throw Error(context() + ".output",
                        "unknown output '" + o + "' (expected rgba, matte_only or premult)");
    }
}

CryptoLayer Keyer::crypto_layer() const
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    return source_layer(*this, required_input("source"));
}

std::vector<std::string> Keyer::entries() const
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    return parse_list(string_param("matte_list"));
}

Selection Keyer::selection() const
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    const CryptoLayer cl = crypto_layer();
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

Pick Keyer::edit(int x, int y, PickMode mode)
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    const CryptoLayer cl = crypto_layer();
    const bool replace = mode == PickMode::Add && bool_param("single_selection");
    const Selection current = replace ? Selection() : selection();
    const Pick picked = idmatte::pick(*cl.layer->ranks(), x, y, mode, current);
    if (!picked.found)
        return picked;
    const std::vector<std::string> before = replace ? std::vector<std::string>() : entries();
    set_param("matte_list",
              format_list(apply_pick(before, picked, mode, *cl.manifest, cl.layer->hash())));
    return picked;
}

Pick Keyer::pick(int x, int y)
{
    try {
        return edit(x, y, PickMode::Add);
    } catch (const InputFailed&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(context(), e.what());
    }
}

Pick Keyer::unpick(int x, int y)
{
    try {
        return edit(x, y, PickMode::Remove);
    } catch (const InputFailed&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(context(), e.what());
    }
}

OIIO::ImageBuf Keyer::compute(OIIO::ROI roi, int nthreads)
{
    const CryptoLayer cl = crypto_layer();
    const std::shared_ptr<const RankImage> ranks = cl.layer->ranks(nthreads);
    std::shared_ptr<const OIIO::ImageBuf> source = input_image("source", roi, nthreads);
    const OIIO::ROI r = clip_roi(roi, source->roi());
    const OIIO::ImageBuf m = idmatte::matte(*ranks, selection(), r, nthreads);
    if (m.has_error())
        throw Error(cl.layer->context(), m.geterror());

    const std::string output = string_param("output");
    if (output == "matte_only") {
        const int spread[4] = { 0, 0, 0, 0 };
        const std::string names[4] = { "R", "G", "B", "A" };
        OIIO::ImageBuf out = IBA::channels(m, 4, spread, {}, names, false, nthreads);
        return out;
    }
    // Source RGB (straight colour when unpremult is on), then the matte as A.
    OIIO::ImageBuf colour = bool_param("unpremult") ? IBA::unpremult(*source, r, nthreads)
                                                    : IBA::copy(*source, OIIO::TypeDesc::FLOAT,
                                                                r, nthreads);
    if (colour.nchannels() < 4) {
        const int order[4] = { 0, 1, 2, -1 };
        colour = IBA::channels(colour, 4, order, {}, {}, false, nthreads);
    }
    if (output == "premult") {
        const int spread[4] = { 0, 0, 0, 0 };
        IBA::mul(colour, colour, IBA::channels(m, 4, spread, {}, {}, false, nthreads), r,
                 nthreads);
    }
    IBA::paste(colour, r.xbegin, r.ybegin, 0, 3, m, {}, nthreads);
    colour.specmod().channelnames = { "R", "G", "B", "A" };
    colour.specmod().alpha_channel = 3;
    return colour;
}

}  // namespace idmatte::nodes
