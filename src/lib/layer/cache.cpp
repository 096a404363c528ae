// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Cache: a bounded LRU of opened files and decoded ranks, keyed by file identity. Makers run
// outside the lock; a second request for a key being made waits for the first.
#include "../memory_pvt.h"

#include <idmatte/cache.h>
#include <idmatte/error.h>

#include <condition_variable>
#include <cstdlib>
#include <exception>
#include <list>
#include <mutex>
#include <unordered_map>

#include <unistd.h>

namespace idmatte {

namespace {

struct Slot {
    std::string key;
    std::string file;  // fingerprint of the file the value comes from
    std::shared_ptr<const void> value;
    size_t bytes = 0;
    bool ready = false;
    std::exception_ptr error;
    bool listed = false;  // in the LRU list (made, and not dropped since)
    std::list<std::shared_ptr<Slot>>::iterator where;
};

// Headers are small; a parsed manifest costs a few times its JSON text.
size_t estimated_bytes(const File& file)
{
    size_t bytes = 4096 * file.specs().size();
    for (const LayerRef& l : file.layers())
        bytes += 256 + 3 * l->info().inline_manifest.size();
    return bytes;
}

size_t default_max_bytes()
{
    if (const char* env = std::getenv("IDMATTE_CACHE_MB"); env && *env) {
        char* end = nullptr;
        const unsigned long long mb = std::strtoull(env, &end, 10);
        if (end && *end == '\0')
            return size_t(mb) << 20;
    }
    const size_t physical = pvt::physical_memory_bytes();
    return physical > 0 ? physical / 4 : size_t(2) << 30;
}

}  // namespace

struct Cache::Impl {
    mutable std::mutex mutex;
    std::condition_variable made;
    size_t max_bytes = 0;
    size_t bytes = 0;
    Stats stats;
    std::unordered_map<std::string, std::shared_ptr<Slot>> slots;
    std::list<std::shared_ptr<Slot>> lru;  // most recently used first
    std::unordered_map<std::string, std::string> file_of_path;  // path -> fingerprint last seen

    // Under the lock.
    void unlist(const std::shared_ptr<Slot>& s)
    {
        if (s->listed) {
            lru.erase(s->where);
            bytes -= s->bytes;
            s->listed = false;
        }
    }
    void drop(const std::shared_ptr<Slot>& s)
    {
        unlist(s);
        auto it = slots.find(s->key);
        if (it != slots.end() && it->second == s)
            slots.erase(it);
    }
    void evict()
    {
        while (bytes > max_bytes && !lru.empty()) {
            std::shared_ptr<Slot> last = lru.back();
            drop(last);
            ++stats.evictions;
        }
    }
    void drop_file(const std::string& file)
    {
        std::vector<std::shared_ptr<Slot>> stale;
        for (const auto& [key, s] : slots)
            if (s->file == file && s->ready)
                stale.push_back(s);
        for (const auto& s : stale)
            drop(s);
    }

    using Maker = std::function<std::pair<std::shared_ptr<const void>, size_t>()>;
    std::shared_ptr<const void> get(const std::string& file, const std::string& key,
                                    const Maker& make)
    {
        std::unique_lock<std::mutex> lock(mutex);
        if (auto it = slots.find(key); it != slots.end()) {
            std::shared_ptr<Slot> s = it->second;
            made.wait(lock, [&] { return s->ready; });
            if (s->error)
                std::rethrow_exception(s->error);
            ++stats.hits;
            if (s->listed)
                lru.splice(lru.begin(), lru, s->where);
            return s->value;
        }
        auto s = std::make_shared<Slot>();
        s->key = key;
        s->file = file;
        slots.emplace(key, s);
        lock.unlock();
        try {
            auto [value, size] = make();
            lock.lock();
            s->value = std::move(value);
            s->bytes = size;
            s->ready = true;
            ++stats.decodes;
            auto it = slots.find(key);
            if (it != slots.end() && it->second == s) {  // not cleared meanwhile
                lru.push_front(s);
                s->where = lru.begin();
                s->listed = true;
                bytes += size;
                evict();
            }
            made.notify_all();
            return s->value;
        } catch (...) {
            if (!lock.owns_lock())
                lock.lock();
            s->error = std::current_exception();
            s->ready = true;
            drop(s);  // errors are not kept: the next request tries again
            made.notify_all();
            throw;
        }
    }
};

Cache::Cache(size_t max_bytes) : m_impl(std::make_unique<Impl>()) { m_impl->max_bytes = max_bytes; }
Cache::~Cache() = default;

std::shared_ptr<Cache> Cache::create(size_t max_bytes)
{
    return std::shared_ptr<Cache>(new Cache(max_bytes));
}

const std::shared_ptr<Cache>& Cache::shared()
{
    static const std::shared_ptr<Cache> cache = create(default_max_bytes());
    return cache;
}

FileRef Cache::open(const std::string& path)
{
    for (int attempt = 0;; ++attempt) {
        const FileIdentity id = FileIdentity::of(path);
        const std::string file = id.fingerprint();
        {
            std::lock_guard<std::mutex> lock(m_impl->mutex);
            auto& seen = m_impl->file_of_path[path];
            if (!seen.empty() && seen != file)
                m_impl->drop_file(seen);  // re-rendered: nothing of the old file is served again
            seen = file;
        }
        auto value = m_impl->get(file, "file\n" + file, [&] {
            FileRef f = File::open(path);
            return std::make_pair(std::shared_ptr<const void>(f), estimated_bytes(*f));
        });
        FileRef f = std::static_pointer_cast<const File>(value);
        if (f->identity() == id || attempt == 2)
            return f;
        // Replaced between the stat and the open: that File is not of this key.
        std::lock_guard<std::mutex> lock(m_impl->mutex);
        if (auto it = m_impl->slots.find("file\n" + file); it != m_impl->slots.end())
            m_impl->drop(it->second);
    }
}

std::shared_ptr<const RankImage>
Cache::ranks(const std::string& file, const std::string& key,
             const std::function<std::shared_ptr<const RankImage>()>& decode)
{
    auto value = m_impl->get(file, "ranks\n" + key, [&] {
        std::shared_ptr<const RankImage> r = decode();
        const size_t size = r ? r->bytes() : 0;
        return std::make_pair(std::shared_ptr<const void>(std::move(r)), size);
    });
    return std::static_pointer_cast<const RankImage>(value);
}

std::shared_ptr<const RankImage> Cache::find_ranks(const std::string& file, const std::string& key)
{
    std::lock_guard<std::mutex> lock(m_impl->mutex);
    auto it = m_impl->slots.find("ranks\n" + key);
    if (it == m_impl->slots.end() || !it->second->ready || it->second->error
        || it->second->file != file)
        return nullptr;
    ++m_impl->stats.hits;
    if (it->second->listed)
        m_impl->lru.splice(m_impl->lru.begin(), m_impl->lru, it->second->where);
    return std::static_pointer_cast<const RankImage>(it->second->value);
}

void Cache::set_max_bytes(size_t max_bytes)
{
    std::lock_guard<std::mutex> lock(m_impl->mutex);
    m_impl->max_bytes = max_bytes;
    m_impl->evict();
}

size_t Cache::max_bytes() const
{
    std::lock_guard<std::mutex> lock(m_impl->mutex);
    return m_impl->max_bytes;
}

size_t Cache::bytes() const
{
    std::lock_guard<std::mutex> lock(m_impl->mutex);
    return m_impl->bytes;
}

Cache::Stats Cache::stats() const
{
    std::lock_guard<std::mutex> lock(m_impl->mutex);
    return m_impl->stats;
}

void Cache::clear()
{
    std::lock_guard<std::mutex> lock(m_impl->mutex);
    std::vector<std::shared_ptr<Slot>> all;
    for (const auto& [key, s] : m_impl->slots)
        if (s->ready)
            all.push_back(s);
    for (const auto& s : all)
        m_impl->drop(s);
    // Slots still being made stay: their makers and waiters finish normally.
    m_impl->file_of_path.clear();
    m_impl->stats = Stats();
}

}  // namespace idmatte
