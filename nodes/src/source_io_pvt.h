// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// How CryptoSource reaches files: paths, identities, the shared cache, the beauty.
#include <idmatte/file.h>
#include <idmatte/nodes/node.h>

#include <OpenImageIO/imagebuf.h>

#include <string>

namespace idmatte::nodes {

/// `path` joined to `base_dir` when it is relative (and base_dir is set).
std::string join_base_dir(const std::string& path, const std::string& base_dir);
/// A relative `path` (relative to `base_dir`, or to the current directory when that is empty)
/// made relative to `folder` instead, so it names the same file from there; absolute paths
/// and empty text are returned as they are. Purely lexical: frame tokens pass through.
std::string rebase_path(const std::string& path, const std::string& base_dir,
                        const std::string& folder);
/// `text` with its frame token replaced by `frame`, joined to `base_dir` when relative.
std::string resolve_source_path(const std::string& text, const std::string& base_dir, int frame);
/// The identity of a file on disk as text (path, size, mtime, inode); throws Error when the
/// file cannot be found.
std::string file_identity(const std::string& path);
/// Open a file through the core's shared cache.
FileRef open_source_file(const std::string& path);
/// What read_source_beauty gives, without reading pixels.
Layout source_beauty_layout(const File& file, const Layer& layer, OIIO::ROI roi);
/// The beauty RGBA of `file` over `roi` (the layer's part first, else the first part with
/// R, G, B); zeros over the layer's data window when the file has none.
OIIO::ImageBuf read_source_beauty(const File& file, const Layer& layer, OIIO::ROI roi,
                                  int nthreads);

}  // namespace idmatte::nodes
