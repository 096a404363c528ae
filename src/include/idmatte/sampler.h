// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file sampler.h
/// The reference sampler (the seed paper's "ranking sample filter"): renders a 2D Scene into
/// the in-memory ground truth of a Cryptomatte render (a beauty image and, per layer, a
/// Manifest and a RankImage) and writes it as spec-conformant EXR.
///
/// Shared rules:
/// - Like ImageBufAlgo: inputs first, then options, then `ROI roi = {}, int nthreads = 0`. A
///   default ROI renders the whole image; any ROI is intersected with it and becomes the data
///   window (the display window is always the scene's width x height). `nthreads = 0` uses
///   OpenImageIO's global thread setting; rows are rendered on OIIO's thread pool.
/// - Deterministic: every random number is a hash of (seed, sample cell x, y, sample index,
///   dimension), and every pixel sums its samples in one fixed order, so the result is
///   bit-identical for any thread count and any ROI that contains the pixel.
/// - Errors are idmatte::Error naming what is wrong (the scene key, the output file).
///
/// Sampling. Each pixel cell holds `samples` samples. With n = floor(sqrt(samples)), the first
/// n*n samples are jittered on an n x n grid (one per stratum); when `samples` is not a square,
/// the remaining samples - n*n are uniform over the cell, so the estimate stays unbiased and
/// only the stratification of those extra samples is lost. Shutter time is stratified in
/// `samples` strata, shuffled per cell (so time is not correlated with position); the lens
/// point for defocus is stratified like the position, shuffled, and mapped to the unit disc by
/// the concentric (area-preserving) map, then scaled by each object's `defocus` radius.
///
/// Shading. A sample at p, time t, lens point l tests every object at p - motion*t -
/// defocus*l, front to back (smaller z nearer; equal z: later in the list nearer). A surface
/// with opacity a behind surfaces a1..ak gets weight a * prod(1 - ai); the remainder
/// prod(1 - ai) over all surfaces hit goes to the null id 0. The sample adds filter(p - c) times
/// each weight to every pixel centre c within the filter's reach (filter.h).
/// A holdout object (SceneObject::holdout) hides what lies behind it like any surface, but its
/// weight goes to the null id too; the random numbers never depend on which objects are
/// holdouts, so two renders with complementary holdouts sum to the full render.
///
/// Per pixel and layer the weights of equal ids are summed, ids are ranked by |weight|
/// descending (ties: smaller id bits first), the first `depth` are kept, and coverage =
/// weight / (sum of all weights, including the null id and the ids dropped). Ranks beyond the
/// ids present are (id 0, coverage 0). A pixel no sample reaches (possible only with a filter
/// narrower than a pixel) has all ranks (0, 0) and a black transparent beauty.
///
/// Beauty. RGBA float, associated (premultiplied) alpha over a black background:
/// RGB = sum(w * colour) / sum(w) over the surfaces, A = sum(w of surfaces) / sum(w), with the
/// same filter weights as the ids.

#include <idmatte/file.h>
#include <idmatte/hash.h>
#include <idmatte/manifest.h>
#include <idmatte/output.h>
#include <idmatte/rank_image.h>
#include <idmatte/scene.h>

#include <OpenImageIO/imagebuf.h>

#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

struct RenderResult {
    OIIO::ImageBuf beauty;  ///< RGBA float over the ROI
    /// CryptoObject, CryptoMaterial, CryptoAsset, in that order: layers from memory
    /// (Layer::from_imagebuf), read exactly as a file's layers are, with an inline manifest.
    std::vector<LayerRef> layers;
    HashKind hash = HashKind::Murmur3;  ///< the hash the ids were made with

    /// The layer of that exact name, or null.
    LayerRef find_layer(std::string_view name) const;
};

/// Render `scene` (checked with validate_scene, without cost limits: those are for parsing).
RenderResult render(const Scene& scene, OIIO::ROI roi = {}, int nthreads = 0);

/// How write_render encodes the files.
struct WriteOptions {
    /// OpenEXR compression, optionally with a level ("zip", "zips", "piz", "rle", "none",
    /// "zip:4"). Lossy ones (pxr24, b44, b44a, dwaa, dwab) are refused: ids are bit patterns and
    /// must survive exactly. The default, zips (one scanline per zlib block), is the fastest of
    /// the lossless ones to read back on this data at about zip's size (bench/run_bench.py
    /// prints the table: size and decode time of zip, zips, piz and rle).
    std::string compression = "zips";
    /// Told about the temporary files (see output.h), e.g. to remove them on a signal.
    TemporaryFileHooks temporary_hooks;
};

/// Write a render as Cryptomatte EXR, as `scene` asks (hash from the render; `manifest` and
/// `split` from the scene):
/// - split false: one EXR at `path` with channels R G B A and, per layer, `<layer>NN.R/G/B/A`
///   (NN = 00.. ceil(depth/2)-1; for odd depth the last group has R and G only), all float32.
/// - split true (the paper's encoding): one EXR per layer, `<stem>.<layer>.exr` next to `path`
///   (stem = `path` without `.exr`); each carries the beauty R G B A too, so every file is a
///   complete Cryptomatte image on its own. Nothing is written at `path` itself.
/// - manifest sidecar: `cryptomatte/<key>/manif_file` names `<stem>.<layer>.json`, written next
///   to the EXR(s); embedded: `cryptomatte/<key>/manifest` holds the JSON inline.
/// Every file is written to a TemporaryFile (output.h) and renamed when all are complete,
/// sidecars first so that an EXR never names a sidecar that is not there yet; a failed write
/// leaves nothing behind. No DateTime stamp: the same scene gives the same bytes. `path` must
/// end in `.exr`.
/// @returns the paths written (EXRs first, then sidecars).
std::vector<std::string> write_render(const RenderResult& result, const Scene& scene,
                                      const std::string& path, const WriteOptions& options = {});

/// The files write_render would write for `scene` at `path`, in the same order.
std::vector<std::string> render_output_paths(const Scene& scene, const std::string& path);

/// render() then write_render() in one call.
std::vector<std::string> render_to_file(const Scene& scene, const std::string& path,
                                        int nthreads = 0, const WriteOptions& options = {});

}  // namespace idmatte
