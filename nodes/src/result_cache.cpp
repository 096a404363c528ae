// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The shared node result cache: the core's LruCache of images, sized in pixel bytes.
#include <idmatte/lru_cache.h>
#include <idmatte/nodes/result_cache.h>

#include <cstdlib>

namespace idmatte::nodes {

namespace {

size_t default_max_bytes()
{
    if (const char* mb = std::getenv("IDMATTE_NODE_CACHE_MB")) {
        char* end = nullptr;
        const unsigned long long v = std::strtoull(mb, &end, 10);
        if (end != mb && *end == '\0')
            return size_t(v) << 20;
    }
    return size_t(1) << 30;
}

}  // namespace

struct ResultCache::Impl : LruCache<Image> {
    using LruCache<Image>::LruCache;
};

ResultCache::ResultCache(size_t max_bytes) : m_impl(std::make_unique<Impl>(max_bytes)) {}

ResultCache::~ResultCache() = default;

std::shared_ptr<ResultCache> ResultCache::create(size_t max_bytes)
{
    return std::shared_ptr<ResultCache>(new ResultCache(max_bytes));
}

const std::shared_ptr<ResultCache>& ResultCache::shared()
{
    static const std::shared_ptr<ResultCache> cache = create(default_max_bytes());
    return cache;
}

ResultCache::Image ResultCache::find(const std::string& key) { return m_impl->find(key); }

ResultCache::Image ResultCache::get(const std::string& key, const std::function<Image()>& compute)
{
    return m_impl->get(key, [&] {
        Image image = compute();
        const size_t bytes = image ? image->spec().image_bytes() : 0;
        return LruCache<Image>::Made{ std::move(image), bytes };
    });
}

void ResultCache::set_max_bytes(size_t max_bytes) { m_impl->set_max_bytes(max_bytes); }

size_t ResultCache::max_bytes() const { return m_impl->max_bytes(); }

size_t ResultCache::bytes() const { return m_impl->bytes(); }

ResultCache::Stats ResultCache::stats() const
{
    const LruCache<Image>::Stats s = m_impl->stats();
    Stats out;
    out.hits = s.hits;
    out.waits = s.waits;
    out.misses = s.misses;
    out.evictions = s.evictions;
    out.entries = s.entries;
    return out;
}

void ResultCache::clear() { m_impl->clear(); }

}  // namespace idmatte::nodes
