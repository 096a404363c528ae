// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file layer.h
/// The second stage: a Layer of a file (its rank channels, windows, manifest), or of pixels in
/// memory. A layer's manifest is parsed on first use and its pixels are read on first use,
/// reading only its own channels. Layers are immutable to their users and safe to share between
/// threads (the lazy parts are guarded). Errors are idmatte::Error naming the file and layer.

#include <idmatte/file_identity.h>
#include <idmatte/hash.h>
#include <idmatte/manifest.h>
#include <idmatte/matte_list.h>
#include <idmatte/rank_image.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

namespace pvt {
class RankDecoder;
}

class Layer;
using LayerRef = std::shared_ptr<const Layer>;

/// Where a layer's manifest comes from.
enum class ManifestSource { None, Inline, Sidecar };
const char* manifest_source_name(ManifestSource source);

/// One rank's channels: the id channel and the coverage channel, by index in the subimage.
struct RankChannels {
    int id = -1;
    int coverage = -1;
};

/// The rank channel names of a layer as writers spell them, in rank order (id, coverage):
/// rank 2k is (R, G) and rank 2k+1 is (B, A) of group `<layer>NN` with NN = k as two digits.
/// For an odd depth the last group has R and G only. File::open reads these (and other case
/// spellings) back.
std::vector<std::string> rank_channel_names(std::string_view layer, int depth);

/// What a file's header says about one layer; built by File::open.
struct LayerInfo {
    std::string name;        ///< the layer (type) name, e.g. "CryptoObject"
    std::string key;         ///< the metadata key, opaque
    std::string hash_name;   ///< as written, e.g. "MurmurHash3_32"
    std::string conversion;  ///< as written, e.g. "uint32_to_float32"
    int subimage = 0;
    std::vector<RankChannels> ranks;  ///< in rank order
    /// The inline JSON, if any (null or empty when none). Shared, never copied: a city's is
    /// 45 MB, and the parsed manifest (Cache::manifest) indexes this very text.
    std::shared_ptr<const std::string> inline_manifest;
    std::string sidecar;              ///< the manif_file value, if any
};

class Layer {
public:
    /// A layer of a file on disk (File::open makes these); `identity` is the file's when its
    /// headers were read, and its pixels are only ever decoded from a file of that identity.
    Layer(std::string file_path, OIIO::ImageSpec spec, LayerInfo info, FileIdentity identity = {});

    /// A layer from pixels in memory: `buf` holds the rank channels and its spec the
    /// `cryptomatte/<key>/*` metadata, found by the same rules as File::open. `name` is exact or
    /// an unambiguous suffix after a '.' (empty: the only layer). The ranks are copied out of
    /// `buf` now (ids as bit copies of float32 channels; half ids are refused as in a file, when
    /// ranks() is called), so `buf` need not outlive the layer. A sidecar manifest is looked for
    /// next to `buf.name()` when that names a file. Throws Error when `buf` declares no such
    /// layer or its pixels cannot be read.
    static LayerRef from_imagebuf(const OIIO::ImageBuf& buf, std::string_view name = {});
    /// A layer whose ranks are already in memory (what merge_layers and encrypt make):
    /// `spec` declares it as from_imagebuf's buffer would (the `cryptomatte/<key>/*` metadata,
    /// the rank channel names and the windows; its pixels are not read) and `ranks` are its
    /// pixels over spec's data window at its depth, shared, not copied. `source` names where
    /// it comes from in messages (its file_path()). Throws Error (Usage) when `spec` declares
    /// no such layer or the ranks do not match it.
    static LayerRef from_ranks(std::string source, const OIIO::ImageSpec& spec,
                               std::shared_ptr<const RankImage> ranks, std::string_view name = {});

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

    /// The layer's pixels over the whole data window, through Cache::shared(): decoded once and
    /// shared by every user of this file until evicted. Throws Error when the layer cannot be
    /// decoded (half ids, missing channels, a bad file, a file changed on disk since it was
    /// opened). `nthreads = 0` uses OpenImageIO's "exr_threads" setting for the decode.
    std::shared_ptr<const RankImage> ranks(int nthreads = 0) const;
    /// Only `roi` (intersected with the data window) decoded: only the scanlines or tiles it
    /// touches are read. Served from the cached whole window when that is already decoded.
    /// Throws Error when `roi` does not overlap the data window.
    std::shared_ptr<const RankImage> ranks(OIIO::ROI roi, int nthreads = 0) const;
    /// The layer's pixels in one pass, for a file that will not be read again: decoded a band
    /// of whole rows at a time (about `rows` each, aligned to the file's compressed blocks, top
    /// to bottom) into one RankImage that is reused, `visit(band)` called on each; nothing is
    /// cached or kept, so the memory is a band's, not the layer's. Served from the cached ranks
    /// as one band when Cache::shared() holds them (and a layer from memory is one band).
    /// Throws Error as ranks() does, and whatever `visit` throws.
    void stream_ranks(const std::function<void(const RankImage& band)>& visit, int rows = 128,
                      int nthreads = 0) const;
    /// True once stream_ranks() has decoded this layer from its file: a second pass over the
    /// same layer predicts more, so mattes() caches the ranks from then on.
    bool was_streamed() const { return m_streamed.load(); }
    /// The cached ranks of the whole layer if Cache::shared() (or the layer itself, from
    /// memory) holds them; null otherwise. Never decodes.
    std::shared_ptr<const RankImage> cached_ranks() const;
    /// The identity of the file when it was opened (empty path for a layer from memory).
    const FileIdentity& identity() const { return m_identity; }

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
    std::shared_ptr<const RankImage> decode(OIIO::ROI roi, int nthreads) const;
    /// A decoder of this layer's part on `fd` (checked against the identity by the caller).
    std::unique_ptr<pvt::RankDecoder> open_decoder(int fd, int nthreads) const;
    std::string m_path;
    FileIdentity m_identity;
    OIIO::ImageSpec m_spec;
    LayerInfo m_info;
    HashKind m_hash = HashKind::Murmur3;
    std::vector<std::string> m_header_warnings;
    std::string m_problem;  // why the layer cannot be decoded (after "context: "), empty when it can

    mutable std::once_flag m_manifest_once;
    mutable Manifest m_manifest;
    mutable std::vector<std::string> m_manifest_warnings;
    mutable std::string m_manifest_error;
    std::shared_ptr<const RankImage> m_memory_ranks;  // a layer from memory: its ranks
    mutable std::atomic<bool> m_streamed{ false };     // stream_ranks() decoded it once
};

}  // namespace idmatte
