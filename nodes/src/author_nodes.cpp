// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The authoring nodes: CryptoMerge and Encrypt over the core's merge_layers and encrypt, their
// layers made once per fingerprint.
#include <idmatte/author.h>
#include <idmatte/error.h>
#include <idmatte/nodes/author.h>

#include "evaluation_pvt.h"
#include "node_pvt.h"

#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>

namespace idmatte::nodes {

namespace {

// Layers kept per node: a few frames evaluated at once, or switched back and forth, are made
// once each; more would hold a whole layer per frame of a long batch.
constexpr size_t k_kept_layers = 4;

// The layer of the CryptoNode connected to `input` of `node` (a Usage error naming the node
// and the input when it is another kind of node).
CryptoLayer input_layer(const Node& node, const std::string& context, const char* input,
                        const NodeRef& connected, const Context& ctx)
{
    if (!std::dynamic_pointer_cast<CryptoNode>(connected))
        throw Error(ErrorKind::Usage, context,
                    std::string("input '") + input
                        + "' must be a crypto node (CryptoSource, Keyer, CryptoMerge or "
                          "Encrypt), not a "
                        + connected->type());
    return source_layer(node, connected, ctx);
}

}  // namespace

CryptoLayer AuthoringNode::crypto_layer(const Context& ctx) const
{
    const Context c = in_evaluation(ctx);
    try {
        const std::string key = fingerprint(c);
        std::shared_future<LayerRef> made;
        std::promise<LayerRef> making;
        bool mine = false;
        {
            std::lock_guard<std::mutex> lock(m_layers_mutex);
            auto it = std::find_if(m_layers.begin(), m_layers.end(),
                                   [&](const auto& entry) { return entry.first == key; });
            if (it != m_layers.end()) {
                m_layers.splice(m_layers.begin(), m_layers, it);  // the most recent first
                made = it->second;
            } else {
                made = making.get_future().share();
                m_layers.emplace_front(key, made);
                if (m_layers.size() > k_kept_layers)
                    m_layers.pop_back();
                mine = true;
            }
        }
        if (mine) {
            try {
                making.set_value(make_layer(c.with_roi({})));
            } catch (...) {
                making.set_exception(std::current_exception());
                std::lock_guard<std::mutex> lock(m_layers_mutex);  // a failure is not kept
                m_layers.remove_if([&](const auto& entry) { return entry.first == key; });
            }
        }
        CryptoLayer out;
        out.layer = made.get();
        // Aliasing pointer: the manifest lives as long as its layer.
        out.manifest = std::shared_ptr<const Manifest>(out.layer, &out.layer->manifest());
        return out;
    } catch (const InputFailed&) {
        throw;
    } catch (const Error& e) {
        throw Error(e.kind(), {}, named(context(), e.what()));
    }
}

CryptoMerge::CryptoMerge(std::string name)
    : AuthoringNode(std::move(name),
                    { { "a", true, "the foreground crypto node" },
                      { "b", true, "the background crypto node" } },
                    {
                        { "mode", "over", "over (c_A + (1 - alpha_A) c_B) or plus (c_A + c_B)" },
                        { "depth", 0, "ranks kept; 0: the larger input depth" },
                        { "drop_a", "", "ids removed from a first (FORMAT.md list text)" },
                        { "drop_b", "", "ids removed from b first (FORMAT.md list text)" },
                    })
{
}

void CryptoMerge::check_param(const std::string& name, const Value& v) const
{
    const std::string where = context() + "." + name;
    if (name == "mode") {
        parse_merge_mode(v.get<std::string>(), where);
    } else if (name == "depth") {
        if (v.get<int64_t>() < 0)
            throw Error(ErrorKind::Usage, where,
                        "depth " + v.dump() + " must be >= 1 (or 0: the larger input depth)");
    } else if (name == "drop_a" || name == "drop_b") {
        try {
            parse_list(v.get<std::string>());
        } catch (const std::exception& e) {
            throw Error(ErrorKind::Usage, where, e.what());
        }
    }
}

LayerRef CryptoMerge::make_layer(const Context& ctx) const
{
    const CryptoLayer a = input_layer(*this, context(), "a", required_input("a"), ctx);
    const CryptoLayer b = input_layer(*this, context(), "b", required_input("b"), ctx);
    MergeOptions options;
    options.mode = parse_merge_mode(string_param("mode"), context() + ".mode");
    options.drop_a = string_param("drop_a");
    options.drop_b = string_param("drop_b");
    if (const int64_t depth = value("depth").get<int64_t>(); depth > 0)
        options.depth = int(depth);
    return merge_layers(*a.layer, *b.layer, options, {}, ctx.nthreads);
}

OIIO::ImageBuf CryptoMerge::compute(const Context& ctx)
{
    crypto_layer(ctx);  // the layer's failures are the image's
    const std::shared_ptr<const OIIO::ImageBuf> a = input_image("a", ctx);
    const std::shared_ptr<const OIIO::ImageBuf> b = input_image("b", ctx);
    const OIIO::ROI both = OIIO::roi_union(a->roi(), b->roi());
    const OIIO::ROI r = ctx.roi.defined() ? clip_roi(ctx.roi, both) : OIIO::ROI();
    return merge_beauty(*a, *b, parse_merge_mode(string_param("mode"), context() + ".mode"), r,
                        ctx.nthreads);
}

Layout CryptoMerge::compute_layout(const Context& ctx) const
{
    // merge_beauty's image: the union of both data windows (clipped to the region), checked
    // as the merge checks its layers, without making them.
    const Layout a = input_layout("a", ctx);
    const Layout b = input_layout("b", ctx);
    for (const char* input : { "a", "b" })
        if (!std::dynamic_pointer_cast<CryptoNode>(required_input(input)))
            input_layer(*this, context(), input, required_input(input), ctx);  // throws
    if (a.display_window != b.display_window)
        throw Error(ErrorKind::Input, context(), "the display windows of inputs a and b differ");
    Layout out = a;
    out.data_window = clip_roi(ctx.roi, OIIO::roi_union(a.data_window, b.data_window));
    out.data_window.chbegin = 0, out.data_window.chend = 4;
    out.channels = { "R", "G", "B", "A" };
    return out;
}

Encrypt::Encrypt(std::string name)
    : AuthoringNode(std::move(name),
                    { { "source", true, "the crypto node the matte is added to" },
                      { "matte", true, "the matte (its channel `channel`)" } },
                    {
                        { "name", "", "the new id's name; empty: the matte node's name" },
                        { "mode", "over", "over, under or plus" },
                        { "channel", "", "the matte's channel; empty: A, else Y, else the only one" },
                    })
{
}

void Encrypt::check_param(const std::string& name, const Value& v) const
{
    if (name == "mode")
        parse_encrypt_mode(v.get<std::string>(), context() + ".mode");
}

std::string Encrypt::id_name() const
{
    std::string name = string_param("name");
    if (name.empty())
        name = required_input("matte")->name();
    if (name.empty())
        throw Error(ErrorKind::Usage, context() + ".name",
                    "is empty and the matte node has no name to take instead");
    return name;
}

LayerRef Encrypt::make_layer(const Context& ctx) const
{
    const CryptoLayer source = input_layer(*this, context(), "source", required_input("source"),
                                           ctx);
    const std::shared_ptr<const OIIO::ImageBuf> matte = input_image("matte", ctx);
    EncryptOptions options;
    options.mode = parse_encrypt_mode(string_param("mode"), context() + ".mode");
    options.channel = string_param("channel");
    return encrypt(*source.layer, id_name(), *matte, options, {}, ctx.nthreads);
}

OIIO::ImageBuf Encrypt::compute(const Context& ctx)
{
    crypto_layer(ctx);  // the layer's failures (a name collision) are the image's
    const std::shared_ptr<const OIIO::ImageBuf> source = input_image("source", ctx);
    const OIIO::ROI r = clip_roi(ctx.roi, source->roi());
    if (r != source->roi())
        return OIIO::ImageBufAlgo::crop(*source, r, ctx.nthreads);
    OIIO::ImageBuf out;
    out.copy(*source);
    return out;
}

Layout Encrypt::compute_layout(const Context& ctx) const
{
    input_layout("matte", ctx);  // its failures are this node's too
    if (!std::dynamic_pointer_cast<CryptoNode>(required_input("source")))
        input_layer(*this, context(), "source", required_input("source"), ctx);  // throws
    id_name();
    return input_layout("source", ctx);
}

}  // namespace idmatte::nodes
