// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file file.h
/// The first two stages: a File (headers of every subimage, the layers they declare) and a Layer
/// (its rank channels, windows, manifest). Opening reads headers only; a layer's manifest is
/// parsed on first use and its pixels are read on first use, reading only its own channels.
/// Both objects are immutable to their users and safe to share between threads (the lazy parts
/// are guarded). Errors are idmatte::Error naming the file and layer.

#include <idmatte/hash.h>
#include <idmatte/manifest.h>
#include <idmatte/matte_list.h>
#include <idmatte/rank_image.h>

#include <OpenImageIO/imageio.h>

#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

class File;
class Layer;
using FileRef = std::shared_ptr<const File>;
using LayerRef = std::shared_ptr<const Layer>;

/// Where a layer's manifest comes from.
enum class ManifestSource { None, Inline, Sidecar };
const char* manifest_source_name(ManifestSource source);

/// One rank's channels: the id channel and the coverage channel, by index in the subimage.
struct RankChannels {
    int id = -1;
    int coverage = -1;
};

/// What a file's header says about one layer; built by File::open.
struct LayerInfo {
    std::string name;        ///< the layer (type) name, e.g. "CryptoObject"
    std::string key;         ///< the metadata key, opaque
    std::string hash_name;   ///< as written, e.g. "MurmurHash3_32"
    std::string conversion;  ///< as written, e.g. "uint32_to_float32"
    int subimage = 0;
    std::vector<RankChannels> ranks;  ///< in rank order
    std::string inline_manifest;      ///< the inline JSON, if any
    std::string sidecar;              ///< the manif_file value, if any
};

class Layer {
public:
    Layer(std::string file_path, OIIO::ImageSpec spec, LayerInfo info);

    const std::string& name() const { return m_info.name; }
    const std::string& key() const { return m_info.key; }
    const std::string& file_path() const { return m_path; }
    int subimage() const { return m_info.subimage; }
    /// Number of ranks (id, coverage pairs) per pixel.
    int depth() const { return int(m_info.ranks.size()); }
    const LayerInfo& info() const { return m_info; }
    const OIIO::ImageSpec& spec() const { return m_spec; }
    /// The hash ids were made with (names in lists are hashed with it).
    HashKind hash() const { return m_hash; }
    OIIO::ROI data_window() const;
    OIIO::ROI display_window() const;
    /// Channel names of the rank channels, in rank order: id then coverage.
    std::vector<std::string> channel_names() const;
    /// The type of the id channels ("float" when sound, "half" when corrupt).
    std::string id_channel_type() const;

    ManifestSource manifest_source() const;
    /// The sidecar manifest's path as the file names it, joined to the file's folder (unchecked).
    std::string sidecar_path() const;
    /// The manifest; parsed on first call. A missing or broken manifest gives an empty or
    /// partial one and warnings: extraction by name does not need it. Only a sidecar path that
    /// could reach outside the file's folder throws (the file is hostile or broken).
    const Manifest& manifest() const;
    /// Problems found in the header and, once loaded, in the manifest.
    std::vector<std::string> warnings() const;

    /// The layer's pixels over the whole data window; read on first call and kept.
    /// Throws Error when the layer cannot be decoded (half ids, missing channels, bad file).
    std::shared_ptr<const RankImage> ranks(int nthreads = 0) const;

    /// Parse list text and resolve it against this layer's manifest and hash.
    Selection select(std::string_view list_text, std::vector<std::string>* unmatched = nullptr) const;
    /// Resolve entries (one pattern each) against this layer's manifest and hash.
    Selection select(const std::vector<std::string>& entries,
                     std::vector<std::string>* unmatched = nullptr) const;

    /// "file: layer 'name'", the prefix of this layer's error messages.
    std::string context() const;
    /// Throws the reason this layer cannot be decoded (half ids, no channels, unknown hash).
    void check_decodable() const;

private:
    void load_manifest() const;
    std::string m_path;
    OIIO::ImageSpec m_spec;
    LayerInfo m_info;
    HashKind m_hash = HashKind::Murmur3;
    std::vector<std::string> m_header_warnings;
    std::string m_problem;  // why the layer cannot be decoded, empty when it can

    mutable std::once_flag m_manifest_once;
    mutable Manifest m_manifest;
    mutable std::vector<std::string> m_manifest_warnings;
    mutable std::string m_manifest_error;
    mutable std::mutex m_ranks_mutex;
    mutable std::shared_ptr<const RankImage> m_ranks;
};

class File {
public:
    /// Read the headers of every subimage of `path` and discover its layers.
    /// Throws Error when the file cannot be opened or has no crypto layer metadata.
    static FileRef open(const std::string& path);

    const std::string& path() const { return m_path; }
    const std::vector<OIIO::ImageSpec>& specs() const { return m_specs; }
    const std::vector<LayerRef>& layers() const { return m_layers; }
    std::vector<std::string> layer_names() const;
    /// Exact name, or an unambiguous suffix after a '.' ("CryptoObject" finds
    /// "ViewLayer.CryptoObject"); empty finds the only layer. Null when none or ambiguous.
    LayerRef find_layer(std::string_view name) const;
    /// Like find_layer, but throws an Error that lists the layers there are.
    LayerRef layer(std::string_view name) const;
    /// Problems found in the headers (layers declared without channels, ...).
    const std::vector<std::string>& warnings() const { return m_warnings; }

private:
    File() = default;
    std::string m_path;
    std::vector<OIIO::ImageSpec> m_specs;
    std::vector<LayerRef> m_layers;
    std::vector<std::string> m_warnings;
};

}  // namespace idmatte
