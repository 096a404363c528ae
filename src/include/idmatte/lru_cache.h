// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file lru_cache.h
/// The one shape of idmatte's caches (the core's Cache of files and decoded ranks, cache.h,
/// and the nodes' ResultCache): values bounded in bytes, least recently used evicted first,
/// and one maker per key at a time.
///
/// - get(key, make) makes a missing value with `make`, outside the lock; a second request for
///   a key being made waits for the first and shares its value, or its exception (as Gaffer's
///   cache policies let threads collaborate), so two threads never make one value twice.
///   Errors are not kept: the next request tries again.
/// - A value in use stays valid when it is evicted (values are shared pointers); eviction only
///   drops the cache's reference.
/// - Entries may carry a tag (the file they come from) so that everything of one tag is
///   dropped at once (a file re-rendered in place).
/// - Thread-safe. Makers may ask the cache for other keys (a node asks for its inputs); a
///   maker must never wait, directly or through its own makers, for its own key.
/// A building block of the two caches rather than an API of its own; hosts use Cache and
/// ResultCache.

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace idmatte {

template<class Value> class LruCache {
public:
    /// What a maker returns: the value and the bytes it counts against the limit.
    struct Made {
        Value value;
        size_t bytes = 0;
    };
    using Maker = std::function<Made()>;

    struct Stats {
        uint64_t made = 0;       ///< values made by get()'s makers
        uint64_t hits = 0;       ///< requests served from the cache, or by waiting for a maker
        uint64_t waits = 0;      ///< of the hits, those that waited for another thread's maker
        uint64_t misses = 0;     ///< get() calls that made the value, find() calls that found none
        uint64_t evictions = 0;  ///< values dropped to stay under the limit
        uint64_t entries = 0;    ///< values held now
    };

    explicit LruCache(size_t max_bytes) : m_max_bytes(max_bytes) {}
    LruCache(const LruCache&) = delete;
    LruCache& operator=(const LruCache&) = delete;

    /// The value under `key`, made by `make` on a miss (once, however many threads ask; the
    /// others wait and share it). Rethrows what `make` throws, to every thread that waited.
    Value get(const std::string& key, const Maker& make, const std::string& tag = {})
    {
        std::unique_lock<std::mutex> lock(m_mutex);
        if (auto it = m_slots.find(key); it != m_slots.end()) {
            std::shared_ptr<Slot> s = it->second;
            if (!s->ready) {
                ++m_stats.waits;
                m_made.wait(lock, [&] { return s->ready; });
            }
            if (s->error)
                std::rethrow_exception(s->error);
            ++m_stats.hits;
            touch(*s);
            return s->value;
        }
        ++m_stats.misses;
        auto s = std::make_shared<Slot>();
        s->key = key;
        s->tag = tag;
        m_slots.emplace(key, s);
        lock.unlock();
        Made made;
        try {
            made = make();
        } catch (...) {
            lock.lock();
            s->error = std::current_exception();
            finish(s, false);
            throw;
        }
        lock.lock();
        s->value = std::move(made.value);
        s->bytes = made.bytes;
        ++m_stats.made;
        finish(s, true);
        return s->value;
    }

    /// The value under `key` when one is made, else an empty Value (never makes or waits).
    /// A hit makes it the most recently used.
    Value find(const std::string& key)
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        auto it = m_slots.find(key);
        if (it == m_slots.end() || !it->second->ready || it->second->error) {
            ++m_stats.misses;
            return Value();
        }
        ++m_stats.hits;
        touch(*it->second);
        return it->second->value;
    }

    /// Drop the value under `key` (one being made is dropped when it is done, never served).
    void erase(const std::string& key)
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        if (auto it = m_slots.find(key); it != m_slots.end())
            drop(it->second);
    }

    /// Drop every made value of `tag`.
    void erase_tag(const std::string& tag)
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        std::vector<std::shared_ptr<Slot>> stale;
        for (const auto& [key, s] : m_slots)
            if (s->ready && s->tag == tag)
                stale.push_back(s);
        for (const auto& s : stale)
            drop(s);
    }

    /// The limit in bytes; lowering it evicts at once.
    void set_max_bytes(size_t max_bytes)
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        m_max_bytes = max_bytes;
        evict();
    }
    size_t max_bytes() const
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        return m_max_bytes;
    }
    /// Bytes of the values held now.
    size_t bytes() const
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        return m_bytes;
    }
    Stats stats() const
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        Stats s = m_stats;
        s.entries = m_lru.size();
        return s;
    }

    /// Drop every made value and reset the stats. Values being made stay: their makers and
    /// waiters finish normally.
    void clear()
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        std::vector<std::shared_ptr<Slot>> made;
        for (const auto& [key, s] : m_slots)
            if (s->ready)
                made.push_back(s);
        for (const auto& s : made)
            drop(s);
        m_stats = Stats();
    }

private:
    struct Slot {
        std::string key, tag;
        Value value;
        size_t bytes = 0;
        bool ready = false;
        std::exception_ptr error;
        bool listed = false;  // in m_lru (made, kept, not dropped since)
        typename std::list<std::shared_ptr<Slot>>::iterator where;
    };

    // The rest runs under the lock.
    void touch(Slot& s)
    {
        if (s.listed)
            m_lru.splice(m_lru.begin(), m_lru, s.where);
    }
    void unlist(Slot& s)
    {
        if (s.listed) {
            m_lru.erase(s.where);
            m_bytes -= s.bytes;
            s.listed = false;
        }
    }
    // By value: `s` may be the very list element (m_lru.back()) that unlist() destroys.
    void drop(std::shared_ptr<Slot> s)
    {
        unlist(*s);
        auto it = m_slots.find(s->key);
        if (it != m_slots.end() && it->second == s)
            m_slots.erase(it);
    }
    void evict()
    {
        while (m_bytes > m_max_bytes && !m_lru.empty()) {
            drop(m_lru.back());
            ++m_stats.evictions;
        }
    }
    // A maker is done: waiters wake; a value is kept unless it failed, was dropped meanwhile
    // (erase, clear) or is larger than the whole limit.
    void finish(const std::shared_ptr<Slot>& s, bool ok)
    {
        s->ready = true;
        auto it = m_slots.find(s->key);
        const bool current = it != m_slots.end() && it->second == s;
        if (ok && current && s->bytes <= m_max_bytes) {
            m_lru.push_front(s);
            s->where = m_lru.begin();
            s->listed = true;
            m_bytes += s->bytes;
            evict();
        } else if (current) {
            m_slots.erase(it);
        }
        m_made.notify_all();
    }

    mutable std::mutex m_mutex;
    std::condition_variable m_made;
    size_t m_max_bytes = 0, m_bytes = 0;
    Stats m_stats;
    std::unordered_map<std::string, std::shared_ptr<Slot>> m_slots;
    std::list<std::shared_ptr<Slot>> m_lru;  // most recently used first
};

}  // namespace idmatte
