// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file output.h
/// Writing results safely, once for every front end (the CLI, Python, the sampler):
/// - Atomic: a file is written under a temporary name in its final folder and renamed into
///   place when complete, so a failure or a kill never leaves a partial file under the final
///   name. A caller that must clean up after signals observes the temporary names through
///   TemporaryFileHooks.
/// - Reproducible: no DateTime stamp unless asked, so the same input gives byte-identical files
///   (farm caches, Dask against local runs, renders of one scene).
/// - One header convention (metadata.h), whoever writes.
/// Errors are idmatte::Error naming the final path.

#include <idmatte/metadata.h>  // the header conventions (set_matte_metadata, ...)

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/paramlist.h>

#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

class Layer;

/// Lets a caller know which temporary files exist at any moment, e.g. so that a signal handler
/// can remove them. Both calls run on the writing thread; either may be empty.
struct TemporaryFileHooks {
    /// Called with a temporary path before anything is created there; returns a token.
    /// May throw (the write is then abandoned before it starts).
    std::function<int(const std::string& temp_path)> track;
    /// Called with that token once the temporary file is gone (renamed into place or removed).
    std::function<void(int token)> forget;
};

/// A temporary name for one output file and its life: hidden, in the final file's folder (so
/// the rename is atomic), unique per process and call, keeping the extension (so OIIO picks the
/// same format for it). Nothing is created by the constructor; the destructor removes whatever
/// was written there unless commit() renamed it into place.
class TemporaryFile {
public:
    explicit TemporaryFile(std::string final_path, TemporaryFileHooks hooks = {});
    ~TemporaryFile();
    TemporaryFile(const TemporaryFile&) = delete;
    TemporaryFile& operator=(const TemporaryFile&) = delete;

    /// Where to write.
    const std::string& path() const { return m_temp; }
    const std::string& final_path() const { return m_final; }
    /// Rename the finished file into place. Throws Error naming the final path.
    void commit();
    /// `message` (a writer's error) with the temporary path replaced by the final one: errors
    /// name the path the user gave, never a name they have never seen.
    std::string final_named(std::string message) const;

private:
    void forget();
    std::string m_final, m_temp;
    TemporaryFileHooks m_hooks;
    int m_token = 0;
    bool m_live = false;  // tracked, neither committed nor removed yet
};

/// An OpenEXR compression as outputs name it: "zip", "zip:1", "dwaa:45" (the name in any case).
struct ExrCompression {
    std::string name;    ///< lower case: none, rle, zips, zip, piz, pxr24, b44, b44a, dwaa, dwab
    std::string level;   ///< what followed the colon; empty when nothing did
    bool lossy = false;  ///< pxr24, b44, b44a, dwaa, dwab change values (never for ids, coverage)
    /// "name" or "name:level", as OpenImageIO's "compression" attribute reads it.
    std::string text() const { return level.empty() ? name : name + ":" + level; }
};

/// Parse and check an EXR compression: zip and zips take a zlib level 1-9 (plain: OpenEXR's
/// default; 1 writes about twice as fast for files about a third larger), dwaa and dwab a
/// positive quality, the others no level. Throws Error of kind Usage naming `context` for an
/// unknown name (with the nearest known one) or a level the name does not take.
ExrCompression parse_exr_compression(std::string_view text, std::string_view context);
/// parse_exr_compression() for exact data (ids, coverage, renders): a lossy codec is an Error
/// too, since it would turn ids into other ids and change mattes.
ExrCompression exact_exr_compression(std::string_view text, std::string_view context);

/// How write_image encodes a file.
struct WriteImageOptions {
    /// OpenEXR compression ("zip", "zips", "piz", "none", "zip:4", ...: parse_exr_compression()
    /// checks it, an Error naming the path otherwise); other formats ignore it. Empty:
    /// OpenImageIO's default.
    std::string compression = "zip";
    /// The pixel type of the file; UNKNOWN writes the image's own.
    OIIO::TypeDesc type = OIIO::TypeDesc::UNKNOWN;
    /// Let OpenImageIO stamp the current time (DateTime). Off by default: without a stamp the
    /// same pixels and attributes always give the same bytes.
    bool stamp_datetime = false;
    /// Files that must never be replaced (the inputs the result was made from), each checked
    /// as the same file under any spelling or link (same_file()). Empty paths are
    /// skipped.
    std::vector<std::string> protect;
    /// Header attributes added to the image's own (an attribute of the same name is replaced).
    OIIO::ParamValueList attributes;
    TemporaryFileHooks temporary_hooks;
};

/// Whether `a` and `b` name one file, by file identity: the same device and inode when both
/// exist (any spelling, a hard or symbolic link), else the same absolute path once normalised
/// (a file still to be made, a sequence pattern).
bool same_file(const std::string& a, const std::string& b);

/// OpenImageIO's name of the format `path` would be written in ("openexr", "png", ...), or ""
/// when its extension names none that can be written.
std::string output_format(const std::string& path);

/// What the pixels of an image are, which decides the files that may hold them and whether
/// they get a display transform.
enum class ImageRole {
    Data,                 ///< mattes, coverage, anything measured: never transformed, lossless
    Colour,               ///< scene-linear colour without alpha (preview)
    PremultipliedColour,  ///< scene-linear colour premultiplied by its alpha (spec alpha_channel)
    Ids,                  ///< id bits stored as float (the keyable's B): a float, lossless EXR
};

/// Output legality, the one rule every writer and front end applies (the CLI while planning,
/// write_image and write_output while writing). Throws Error of kind Output naming `path` when
/// `path` cannot be written as `role` with `options`:
/// - `path` is a directory, or its folder does not exist or cannot be written (a folder
///   holding a frame token or `{name}` is left to the write of each file);
/// - its extension names no format that can be written;
/// - the type does not fit the format (EXR holds no uint8 or uint16), or the role (Ids: only a
///   float EXR keeps ids);
/// - a lossy EXR compression for Data or Ids (exact_exr_compression(): kind Usage);
/// - it is the same file as one of `options.protect`: "is also an input".
void check_output(const std::string& path, ImageRole role, const WriteImageOptions& options = {});

/// Throws Error of kind Output naming `path` when its format cannot hold `nchannels`
/// channels: formats without arbitrary channels (PNG, JPEG, ...: OpenImageIO's
/// supports("nchannels")) hold at most four, R, G, B, A. A layout (the nodes' layout()) is
/// checked with it before any pixel is computed.
void check_output_channels(const std::string& path, int nchannels);

/// Write `image` to `path` in the format its extension names, through a TemporaryFile: on any
/// failure nothing is left behind and an existing file at `path` is untouched. The image's data
/// and display windows and channel names are written as they are. check_output() (as Colour:
/// any compression) and check_output_channels() first. The file gets the permissions any new file gets (0666 less the
/// umask).
void write_image(const OIIO::ImageBuf& image, const std::string& path,
                 const WriteImageOptions& options = {});

}  // namespace idmatte
