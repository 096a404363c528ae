// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file author.h
/// Authoring ID layers in comp: merge two renders' layers, add a matte as a new named id
/// (Psyop's Encryptomatte), and write several layers into one EXR (pack).
///
/// Shared rules:
/// - Per pixel, A is the foreground and B the background; alpha_A is the sum of A's non-null
///   coverages, clamped to [0, 1]. The operations compute the non-null pairs; the null id 0
///   then gets what they leave, max(0, 1 - their sum), on every pixel where an input holds
///   any coverage, so dropped and held-out coverage is "nothing" again.
/// - Pairs of one id are combined into one, sorted by |coverage| descending (ties: smaller id
///   bits first, as the sampler ranks), and truncated to the output depth; the largest
///   |coverage| truncation discarded is recorded in the result's header as
///   `idmatte/merge/max_dropped_coverage` (float), and a warning says so above 1e-3.
/// - Results are in-memory layers (Layer::from_imagebuf) with their manifest inline: every
///   kernel (matte, keyable, pick, decrypt) works on them, and write_layers writes them.
/// - `roi` limits the result (default: the union of the inputs' data windows); `nthreads` as
///   in ImageBufAlgo (0: OpenImageIO's global setting).
/// - Errors are idmatte::Error: Usage for bad options, Input or Format for inputs that cannot
///   be combined (naming both files and the layer), Output for what cannot be written.
///   Warnings (manifest collisions, truncation) go to `warnings` when it is given.

#include <idmatte/file.h>
#include <idmatte/output.h>

#include <OpenImageIO/imagebuf.h>

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

/// How merge_layers combines A and B: `over` c = c_A + (1 - alpha_A) c_B; `plus` c = c_A + c_B
/// (exact for renders split by holdouts).
enum class MergeMode { Over, Plus };
/// "over", "plus".
const char* merge_mode_name(MergeMode mode);
/// The mode of that name; a Usage error naming `context` and the modes otherwise.
MergeMode parse_merge_mode(std::string_view name, std::string_view context);

struct MergeOptions {
    MergeMode mode = MergeMode::Over;
    /// Lists (matte-list grammar) of ids removed from A / B before merging, resolved against
    /// that input's manifest: their coverage becomes the null id (the hidden wheels).
    std::string drop_a, drop_b;
    /// Ranks kept (>= 1, a Usage error otherwise); unset: the larger input depth.
    std::optional<int> depth;
    /// Told about manifest collisions and truncation losses over 1e-3.
    std::vector<std::string>* warnings = nullptr;
};

/// Merge layer `a` (foreground) with `b` (background). The manifest is the union of both
/// (the same name with two ids, or two new names sharing an id, is a warning); both must use
/// the same hash and display window. The result is named as `a`.
LayerRef merge_layers(const Layer& a, const Layer& b, const MergeOptions& options = {},
                      OIIO::ROI roi = {}, int nthreads = 0);

/// The beauty of a merge: A over B (premultiplied), or A + B for `plus`, over the union of
/// their data windows (0 where one is missing). An uninitialised input gives the other one.
OIIO::ImageBuf merge_beauty(const OIIO::ImageBuf& a, const OIIO::ImageBuf& b, MergeMode mode,
                            OIIO::ROI roi = {}, int nthreads = 0);

/// How encrypt places the new matte a among the existing ids: `over` (Psyop's default) gives
/// it a and scales every existing pair by (1 - a); `under` gives it a * (1 - sum of the
/// existing non-null coverages), clamped at 0, and keeps the others; `plus` gives it a and
/// keeps the others (a matte already held out).
enum class EncryptMode { Over, Under, Plus };
/// "over", "under", "plus".
const char* encrypt_mode_name(EncryptMode mode);
/// The mode of that name; a Usage error naming `context` and the modes otherwise.
EncryptMode parse_encrypt_mode(std::string_view name, std::string_view context);

struct EncryptOptions {
    EncryptMode mode = EncryptMode::Over;
    /// The matte's channel: empty takes A, else Y, else the only channel.
    std::string channel;
    /// Ranks kept (>= 1); unset: the layer's depth.
    std::optional<int> depth;
    /// Told about truncation losses over 1e-3.
    std::vector<std::string>* warnings = nullptr;
};

/// Add `matte` to `layer` as the id of `name` (hashed with the layer's hash) and add the name
/// to the manifest. The matte is read at the layer's pixel coordinates when its data window
/// holds the layer's, else it must have the size of the layer's data window and is aligned to
/// it (an array from numpy); any other size is a Usage error giving both. A name whose id the
/// manifest gives to another name is an error naming both.
LayerRef encrypt(const Layer& layer, std::string_view name, const OIIO::ImageBuf& matte,
                 const EncryptOptions& options = {}, OIIO::ROI roi = {}, int nthreads = 0);

/// How write_layers writes: write_image's options (the EXR compression must be lossless), and
/// the files the layers were made from, which are never replaced (as `protect`; the layers'
/// own files are protected too).
struct WriteLayersOptions : WriteImageOptions {
    WriteLayersOptions() { compression = "zips"; }
    std::vector<std::string> inputs;
    /// The name each layer is written under, in the order of the layers (a missing or empty
    /// entry: the layer's own name). Its rank channels and its metadata key follow that name.
    std::vector<std::string> names;
    int nthreads = 0;
};

/// Write `layers` (and `beauty` as R G B A when it is initialised) into one EXR at `path`:
/// float32 rank channels `<layer>NN.R G B A`, each layer declared by set_cryptomatte_metadata
/// with its manifest inline (under the key the spec derives from the name it is written
/// under), the largest `idmatte/merge/max_dropped_coverage` of the layers, over the union of
/// the data windows (pixels outside a layer: id 0, coverage 0). Two layers of one name, or
/// different display windows, are a Usage error naming both files.
void write_layers(const std::string& path, const std::vector<LayerRef>& layers,
                  const OIIO::ImageBuf& beauty = {}, const WriteLayersOptions& options = {});

/// A file to pack, and new names for some of its layers.
struct PackInput {
    PackInput(std::string path, std::map<std::string, std::string> rename = {})
        : path(std::move(path)), rename(std::move(rename))
    {
    }
    std::string path;
    /// Layer (a full name or unambiguous suffix, as File::layer) -> the name it gets in the
    /// pack. A layer the file does not have is a Usage error naming the file.
    std::map<std::string, std::string> rename;
};

/// What pack writes: every crypto layer of the inputs in order, the name each is written
/// under (options.names of write_layers), the first file's beauty (uninitialised when it has
/// none) and the files read.
struct PackContents {
    std::vector<LayerRef> layers;
    std::vector<std::string> names;
    OIIO::ImageBuf beauty;
    std::vector<std::string> inputs;
};
/// Open the inputs of a pack and resolve their renames (headers and the first beauty only).
/// Throws Error naming the file.
PackContents pack_contents(const std::vector<PackInput>& inputs, int nthreads = 0);

/// Pack the crypto layers of `inputs` and the first file's beauty (if it has one) into one
/// EXR at `out` (pack_contents, then write_layers). Two layers of one name are a Usage error
/// naming both files (rename one: PackInput::rename).
void pack(const std::vector<PackInput>& inputs, const std::string& out,
          const WriteLayersOptions& options = {});

}  // namespace idmatte
