// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file matte.h
/// Pixel operations over a RankImage, in the style of OIIO's ImageBufAlgo.
///
/// Shared rules:
/// - Inputs first, then options, then `ROI roi = {}, int nthreads = 0`. A default ROI means the
///   whole region the RankImage holds; any ROI is intersected with it.
/// - `nthreads = 0` uses OpenImageIO's global thread setting (`OIIO::attribute("threads")`);
///   the work runs on OIIO's thread pool, never on threads of our own.
/// - Results are float32 ImageBufs whose data window is the ROI and whose display window is the
///   source's; ids never pass through filtering, colour transforms or premultiplication.
/// - Ids are compared as uint32 bits, exactly.
/// - Every kernel has two forms. The returning form makes a new image over the ROI (clipped to
///   the ranks' data window, which it must overlap) and throws Error. The form writing into
///   `dst` follows ImageBufAlgo: a default ROI means dst's region when dst is initialised (else
///   the ranks' data window); an uninitialised dst is allocated over the ROI; only the ROI of
///   dst is written, in the channels from the ROI's chbegin on (0 for a default ROI; any pixel
///   type: converted), every other pixel and channel is left untouched (so a matte can go
///   straight into the A of an RGBA image: roi.chbegin = 3); pixels outside the ranks' data
///   window get 0. It returns false
///   with the message on dst (dst.geterror()) instead of throwing. Messages name the layer.

#include <idmatte/layer.h>
#include <idmatte/matte_list.h>
#include <idmatte/pick.h>  // the eyedropper, once declared here
#include <idmatte/rank_image.h>

#include <OpenImageIO/imagebuf.h>

#include <string>
#include <vector>

namespace idmatte {

/// One channel "A": per pixel, the summed coverage of the ranks whose id is in `selection`.
OIIO::ImageBuf matte(const RankImage& ranks, const Selection& selection, OIIO::ROI roi = {},
                     int nthreads = 0);
/// The matte into channel roi.chbegin (0 by default) of `dst` over `roi` (see the shared rules).
bool matte(OIIO::ImageBuf& dst, const RankImage& ranks, const Selection& selection,
           OIIO::ROI roi = {}, int nthreads = 0);

/// The mattes of `selections` straight from a layer, one "A" image each over its data window,
/// all in one pass. From the cached ranks when Cache::shared() holds them (or the layer is from
/// memory); else the first time streamed from the file (Layer::stream_ranks), nothing kept, so
/// a one-off matte costs the memory of the mattes, not of the ranks; when the layer is asked
/// again its ranks are decoded into the cache, and later mattes are re-extractions (a few
/// milliseconds). Call layer.ranks() first to cache from the start (an interactive keyer).
/// Throws Error (naming the layer) as Layer::ranks() does.
std::vector<OIIO::ImageBuf> mattes(const Layer& layer, const std::vector<Selection>& selections,
                                   int nthreads = 0);
/// mattes() of one selection.
OIIO::ImageBuf matte(const Layer& layer, const Selection& selection, int nthreads = 0);

/// The keyable image (R, G, B): R and G are the coverage-weighted id colours, B is the rank-0 id
/// itself, bit-exact, so an eyedropper sample of B is an id.
OIIO::ImageBuf keyable(const RankImage& ranks, OIIO::ROI roi = {}, int nthreads = 0);
/// The keyable image into three channels of `dst` from roi.chbegin (0-2 by default) over `roi`. B holds id bits only in a float dst.
bool keyable(OIIO::ImageBuf& dst, const RankImage& ranks, OIIO::ROI roi = {}, int nthreads = 0);

/// The colour of an id in the keyable image (the reference tools' formula).
void keyable_color(uint32_t id, float& r, float& g);

enum class PreviewMode {
    Colors,  ///< per-id colours blended by coverage (as artists know them from Nuke)
    Edges,   ///< the colours weighted by 2 * rank-1 coverage: bright only where ids meet
};
/// Parse "colors" / "edges"; throws Error otherwise.
PreviewMode parse_preview_mode(std::string_view text);

/// An RGB preview. Pixels selected by `highlight` (when not empty) are lifted halfway to white
/// by their matte, so the current selection shows on top of the colours.
OIIO::ImageBuf preview(const RankImage& ranks, PreviewMode mode, const Selection& highlight = {},
                       OIIO::ROI roi = {}, int nthreads = 0);
/// The preview into three channels of `dst` from roi.chbegin (0-2 by default) over `roi`.
bool preview(OIIO::ImageBuf& dst, const RankImage& ranks, PreviewMode mode,
             const Selection& highlight = {}, OIIO::ROI roi = {}, int nthreads = 0);

/// The preview colour of an id (sum of these times coverage gives the colours preview).
void preview_color(uint32_t id, float rgb[3]);

}  // namespace idmatte
