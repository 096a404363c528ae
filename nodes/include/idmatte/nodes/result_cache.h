// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file result_cache.h
/// The one cache of node results, shared by every node and graph of the process (as the core's
/// Cache is for decoded ranks): bounded in bytes, least recently used evicted first, keyed by
/// (fingerprint, region). Two frames or two regions switched back and forth are computed once
/// each while they fit, and two nodes that compute the same thing share one result.
/// Thread-safe; a result in use stays valid when it is evicted (it is shared).

#include <OpenImageIO/imagebuf.h>

#include <cstddef>
#include <cstdint>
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

    /// The result stored under `key`, or null; a hit makes it the most recently used.
    std::shared_ptr<const OIIO::ImageBuf> find(const std::string& key);
    /// Store `image` under `key` (replacing what was there), then evict least recently used
    /// results until the cache holds at most max_bytes(). A result larger than the limit is
    /// not kept.
    void insert(const std::string& key, std::shared_ptr<const OIIO::ImageBuf> image);

    /// The limit in bytes; lowering it evicts at once.
    void set_max_bytes(size_t max_bytes);
    size_t max_bytes() const;
    /// Bytes of pixels held now.
    size_t bytes() const;

    struct Stats {
        uint64_t hits = 0;       ///< find() calls answered
        uint64_t misses = 0;     ///< find() calls that found nothing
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
