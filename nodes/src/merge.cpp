// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Merge: fg over bg (associated alpha), optionally limited by a mask, with ImageBufAlgo.
#include <idmatte/error.h>
#include <idmatte/nodes/merge.h>

#include "node_pvt.h"

#include <OpenImageIO/imagebufalgo.h>

namespace idmatte::nodes {

namespace IBA = OIIO::ImageBufAlgo;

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
        throw Error(ErrorKind::Usage, context() + ".operation",
                    "unknown operation '" + v.get<std::string>() + "' (expected over)");
}

OIIO::ImageBuf Merge::compute(const Context& ctx)
{
    const int nthreads = ctx.nthreads;
    std::shared_ptr<const OIIO::ImageBuf> fg = input_image("fg", ctx);
    std::shared_ptr<const OIIO::ImageBuf> bg = input_image("bg", ctx);
    const OIIO::ROI r = ctx.roi.defined() ? ctx.roi : OIIO::roi_union(fg->roi(), bg->roi());
    OIIO::ImageBuf over = IBA::over(*fg, *bg, r, nthreads);
    if (over.has_error())
        throw Error(context(), over.geterror());
    if (!input("mask"))
        return over;
    // bg + mask * (over - bg)
    std::shared_ptr<const OIIO::ImageBuf> mask = input_image("mask", ctx.with_roi(r));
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

Layout Merge::compute_layout(const Context& ctx) const
{
    // As ImageBufAlgo::over makes it: fg's channels over the region (the union of both data
    // windows by default), the union of both display windows.
    const Layout fg = input_layout("fg", ctx);
    const Layout bg = input_layout("bg", ctx);
    if (input("mask"))
        input_layout("mask", ctx);
    Layout out = fg;
    out.data_window = ctx.roi.defined() ? ctx.roi : OIIO::roi_union(fg.data_window, bg.data_window);
    out.display_window = OIIO::roi_union(fg.display_window, bg.display_window);
    return out;
}

}  // namespace idmatte::nodes
