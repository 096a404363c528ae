// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Keyable, Preview and Decrypt: the core's kernels on a source's cached ranks, as RGBA images.
#include <idmatte/decrypt.h>
#include <idmatte/error.h>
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

OIIO::ROI ranks_roi(OIIO::ROI roi, const RankImage& ranks)
{
    return clip_roi(roi, ranks.roi());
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
            throw Error(ErrorKind::Usage, context() + ".mode", "unknown mode '" + v.get<std::string>()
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
            throw Error(ErrorKind::Usage, context(), "input 'highlight' must be a Keyer, not a "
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
    return decrypt_image(mattes, r, ranks->display_window(), cl.layer->context());
}

}  // namespace idmatte::nodes
