// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The shared node result cache: a list in use order and a map into it, under one mutex (a
// lookup is a hash and a splice; the work it saves is a whole node's compute).
#include <idmatte/nodes/result_cache.h>

#include <cstdlib>
#include <list>
#include <mutex>
#include <unordered_map>

namespace idmatte::nodes {

namespace {

size_t image_bytes(const OIIO::ImageBuf& image)
{
    return image.spec().image_bytes();
}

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

struct ResultCache::Impl {
    struct Entry {
        std::string key;
        std::shared_ptr<const OIIO::ImageBuf> image;
        size_t bytes;
    };
    mutable std::mutex mutex;
    std::list<Entry> order;  // most recently used first
    std::unordered_map<std::string, std::list<Entry>::iterator> index;
    size_t max_bytes = 0, bytes = 0;
    Stats stats;

    void erase(std::list<Entry>::iterator it)
    {
        bytes -= it->bytes;
        index.erase(it->key);
        order.erase(it);
    }
    void trim()
    {
        while (bytes > max_bytes && !order.empty()) {
            erase(std::prev(order.end()));
            ++stats.evictions;
        }
    }
};

ResultCache::ResultCache(size_t max_bytes) : m_impl(std::make_unique<Impl>())
{
    m_impl->max_bytes = max_bytes;
}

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

std::shared_ptr<const OIIO::ImageBuf> ResultCache::find(const std::string& key)
{
    std::lock_guard<std::mutex> lock(m_impl->mutex);
    auto it = m_impl->index.find(key);
    if (it == m_impl->index.end()) {
        ++m_impl->stats.misses;
        return nullptr;
    }
    ++m_impl->stats.hits;
    m_impl->order.splice(m_impl->order.begin(), m_impl->order, it->second);
    return it->second->image;
}

void ResultCache::insert(const std::string& key, std::shared_ptr<const OIIO::ImageBuf> image)
{
    const size_t size = image ? image_bytes(*image) : 0;
    std::lock_guard<std::mutex> lock(m_impl->mutex);
    if (auto it = m_impl->index.find(key); it != m_impl->index.end())
        m_impl->erase(it->second);
    if (!image || size > m_impl->max_bytes)
        return;
    m_impl->order.push_front({ key, std::move(image), size });
    m_impl->index[key] = m_impl->order.begin();
    m_impl->bytes += size;
    m_impl->trim();
}

void ResultCache::set_max_bytes(size_t max_bytes)
{
    std::lock_guard<std::mutex> lock(m_impl->mutex);
    m_impl->max_bytes = max_bytes;
    m_impl->trim();
}

size_t ResultCache::max_bytes() const
{
    std::lock_guard<std::mutex> lock(m_impl->mutex);
    return m_impl->max_bytes;
}

size_t ResultCache::bytes() const
{
    std::lock_guard<std::mutex> lock(m_impl->mutex);
    return m_impl->bytes;
}

ResultCache::Stats ResultCache::stats() const
{
    std::lock_guard<std::mutex> lock(m_impl->mutex);
    Stats s = m_impl->stats;
    s.entries = m_impl->order.size();
    return s;
}

void ResultCache::clear()
{
    std::lock_guard<std::mutex> lock(m_impl->mutex);
    m_impl->order.clear();
    m_impl->index.clear();
    m_impl->bytes = 0;
    m_impl->stats = {};
}

}  // namespace idmatte::nodes
