// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file result_cache.h
/// The one cache of node results, shared by every node and graph of the process (as the core's
/// Cache is for decoded ranks): bounded in bytes, least recently used evicted first, keyed by
/// (fingerprint, region). Two frames or two regions switched back and forth are computed once
/// each while they fit, and two nodes that compute the same thing share one result.
/// Thread-safe; a result in use stays valid when it is evicted (it is shared). Two threads
/// asking for one missing (fingerprint, region) at once compute it once: the second waits for
/// the first and shares its result (LruCache, lru_cache.h, as the core's Cache does).

#include <OpenImageIO/imagebuf.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace idmatte::nodes {

class ResultCache {
public:
    /// A cache of its own (tests, or a host that wants a separate budget).
    static std::shared_ptr<ResultCache> create(size_t max_bytes);
    /// The process-wide cache every node uses. Its size: $IDMATTE_NODE_CACHE_MB when set,
    /// else 1 GiB.
    static const std::shared_ptr<ResultCache>& shared();

    using Image = std::shared_ptr<const OIIO::ImageBuf>;
    /// The result stored under `key`, or null (never computes or waits); a hit makes it the
    /// most recently used.
    Image find(const std::string& key);
    /// The result under `key`, computed by `compute` on a miss, once however many threads ask
    /// at the same time (the others wait and share it, or what `compute` threw). Then least
    /// recently used results are evicted until the cache holds at most max_bytes(); a result
    /// larger than the limit is not kept.
    Image get(const std::string& key, const std::function<Image()>& compute);

    /// The limit in bytes; lowering it evicts at once.
    void set_max_bytes(size_t max_bytes);
    size_t max_bytes() const;
    /// Bytes of pixels held now.
    size_t bytes() const;

    struct Stats {
        uint64_t hits = 0;       ///< requests answered (by a result, or by waiting for one)
        uint64_t waits = 0;      ///< of the hits, those that waited for another thread's compute
        uint64_t misses = 0;     ///< requests that found nothing (get() then computed)
        uint64_t evictions = 0;  ///< results dropped to stay under the limit
        uint64_t entries = 0;    ///< results held now
    };
    Stats stats() const;
    /// Drop every result (those in use stay valid) and reset the stats.
    void clear();

    ~ResultCache();
    ResultCache(const ResultCache&) = delete;
    ResultCache& operator=(const ResultCache&) = delete;

private:
    explicit ResultCache(size_t max_bytes);
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

}  // namespace idmatte::nodes
