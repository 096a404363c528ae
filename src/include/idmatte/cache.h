// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file cache.h
/// One bounded cache of what is expensive to make again: opened files (their headers), parsed
/// manifests and decoded ranks. Like OpenImageIO's shared ImageCache, one
/// process-wide instance (Cache::shared()) serves every front end, so the CLI, Python and the
/// nodes never decode one layer twice while it fits.
///
/// - Least recently used entries are evicted first, counted in bytes of decoded ranks plus an
///   estimate of headers and manifests. A value in use stays valid (it is shared); eviction
///   only drops the cache's reference.
/// - Keyed by file identity (path, size, modification and change time, inode, device; see
///   FileIdentity) plus the layer and region: a file re-rendered at the same path is a new key,
///   decoded again and never mixed with the old one, whose entries are dropped when it is seen.
/// - Manifests are keyed by their bytes (a hash, then the bytes compared), never by path: the
///   frames of a shot carry one manifest and share one parse; a re-rendered frame whose
///   manifest changed is parsed again.
/// - Concurrent requests for one key make it once: the others wait for the first and share its
///   result (or its error).
/// - Thread-safe. The LRU, the byte limit and the waiting are LruCache's (lru_cache.h), which
///   the nodes' result cache shares.

#include <idmatte/file.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace idmatte {

class Cache {
public:
    /// A cache of its own (tests, or a host that wants a separate budget).
    static std::shared_ptr<Cache> create(size_t max_bytes);
    /// The process-wide cache Layer::ranks() uses. Its size: $IDMATTE_CACHE_MB when set,
    /// else a quarter of physical memory (2 GiB when that is unknown).
    static const std::shared_ptr<Cache>& shared();

    /// File::open through the cache: while the file's identity is unchanged, the same File
    /// (headers read once, manifests parsed once); a file changed on disk gives a new File and
    /// drops what was cached of the old one. Throws Error as File::open does.
    FileRef open(const std::string& path);

    /// Decoded ranks under `key`, made by `decode` on a miss (once, however many threads ask).
    /// `file` is the fingerprint of the file they come from (FileIdentity::fingerprint), so a
    /// changed file's entries can be dropped. Rethrows what `decode` throws. Layer::ranks()
    /// calls this; hosts rarely need to.
    std::shared_ptr<const RankImage>
    ranks(const std::string& file, const std::string& key,
          const std::function<std::shared_ptr<const RankImage>()>& decode);
    /// The cached ranks under `key` (which names their file's identity), or null (never
    /// decodes or waits for a decode; counts a hit when found).
    std::shared_ptr<const RankImage> find_ranks(const std::string& key);

    /// A parsed manifest and the warnings of its parse (each starting ": manifest", for the
    /// caller to prefix with its context).
    struct ParsedManifest {
        Manifest manifest;
        std::vector<std::string> warnings;
    };
    /// Manifest::parse(json) through the cache: the same result for the same bytes, parsed
    /// once. Throws Error as Manifest::parse does (nothing is cached then).
    std::shared_ptr<const ParsedManifest> manifest(const std::string& json);
    /// The same, indexing `json` itself on a miss instead of a copy of it (a layer's inline
    /// manifest: LayerInfo::inline_manifest). `json` must not be null.
    std::shared_ptr<const ParsedManifest> manifest(std::shared_ptr<const std::string> json);

    /// The limit in bytes; lowering it evicts at once.
    void set_max_bytes(size_t max_bytes);
    size_t max_bytes() const;
    /// Bytes held now.
    size_t bytes() const;

    struct Stats {
        uint64_t decodes = 0;    ///< values made (rank decodes and file opens)
        uint64_t hits = 0;       ///< requests served from the cache (or by waiting for a maker)
        uint64_t evictions = 0;  ///< entries dropped to stay under the limit
        uint64_t manifest_parses = 0;  ///< manifests parsed (not in decodes)
        uint64_t manifest_hits = 0;    ///< manifests served parsed (not in hits)
    };
    Stats stats() const;
    /// Drop every entry (values in use stay valid) and reset the stats.
    void clear();

    ~Cache();
    Cache(const Cache&) = delete;
    Cache& operator=(const Cache&) = delete;

private:
    explicit Cache(size_t max_bytes);
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

}  // namespace idmatte
