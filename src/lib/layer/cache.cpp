// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Cache: opened files and decoded ranks in one LruCache (lru_cache.h), keyed by file identity
// and tagged with it, so that a file re-rendered in place drops what was cached of the old one.
#include "../memory_pvt.h"

#include <idmatte/cache.h>
#include <idmatte/error.h>
#include <idmatte/lru_cache.h>

#include <atomic>
#include <cstdlib>
#include <mutex>
#include <unordered_map>

namespace idmatte {

namespace {

// Headers are small, but hold the manifests' JSON text; parsed manifests are counted apart.
size_t estimated_bytes(const File& file)
{
    size_t bytes = 4096 * file.specs().size();
    for (const LayerRef& l : file.layers())
        bytes += 256 + (l->info().inline_manifest ? l->info().inline_manifest->size() : 0);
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
    explicit Impl(size_t max_bytes) : values(max_bytes) {}
    // Files and ranks, each tagged with the fingerprint of the file it comes from.
    LruCache<std::shared_ptr<const void>> values;
    std::mutex mutex;  // guards file_of_path
    std::unordered_map<std::string, std::string> file_of_path;  // path -> fingerprint last seen
    // Manifests share `values` (one byte limit) but are counted apart from decodes and hits;
    // stats() subtracts them from the LruCache's counts.
    std::atomic<uint64_t> manifest_parses{ 0 }, manifest_hits{ 0 };
};

Cache::Cache(size_t max_bytes) : m_impl(std::make_unique<Impl>(max_bytes)) {}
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
        std::string stale;
        {
            std::lock_guard<std::mutex> lock(m_impl->mutex);
            std::string& seen = m_impl->file_of_path[path];
            if (!seen.empty() && seen != file)
                stale = seen;
            seen = file;
        }
        if (!stale.empty())
            m_impl->values.erase_tag(stale);  // re-rendered: nothing of the old file is served again
        const std::string key = "file\n" + file;
        auto value = m_impl->values.get(key, [&] {
            FileRef f = File::open(path);
            const size_t bytes = estimated_bytes(*f);
            return LruCache<std::shared_ptr<const void>>::Made{ std::move(f), bytes };
        }, file);
        FileRef f = std::static_pointer_cast<const File>(value);
        if (f->identity() == id || attempt == 2)
            return f;
        m_impl->values.erase(key);  // replaced between the stat and the open: not of this key
    }
}

std::shared_ptr<const RankImage>
Cache::ranks(const std::string& file, const std::string& key,
             const std::function<std::shared_ptr<const RankImage>()>& decode)
{
    auto value = m_impl->values.get("ranks\n" + key, [&] {
        std::shared_ptr<const RankImage> r = decode();
        const size_t size = r ? r->bytes() : 0;
        return LruCache<std::shared_ptr<const void>>::Made{ std::move(r), size };
    }, file);
    return std::static_pointer_cast<const RankImage>(value);
}

namespace {
// A manifest cached under its key: its bytes, to tell two texts of one hash apart.
struct CachedManifest : Cache::ParsedManifest {
    std::shared_ptr<const std::string> json;  // shared with a plain manifest
};
}  // namespace

std::shared_ptr<const Cache::ParsedManifest> Cache::manifest(const std::string& json)
{
    return manifest(std::make_shared<const std::string>(json));
}

std::shared_ptr<const Cache::ParsedManifest> Cache::manifest(std::shared_ptr<const std::string> json)
{
    const auto parse = [&json] {
        auto m = std::make_shared<CachedManifest>();
        m->json = json;
        m->manifest = Manifest::parse(m->json, "", &m->warnings);
        return m;
    };
    // Keyed by content, never by path: a re-rendered frame with another manifest is another key.
    const std::string key = "manifest\n" + std::to_string(json->size()) + "\n"
                            + std::to_string(std::hash<std::string>()(*json));
    bool parsed = false;
    auto value = m_impl->values.get(key, [&] {
        std::shared_ptr<const CachedManifest> m = parse();
        parsed = true;
        // The flat index, and the sorted entries once they are asked for (the text is the
        // layer's, counted with its file).
        return LruCache<std::shared_ptr<const void>>::Made{ std::move(m), 2 * json->size() + 256 };
    });
    ++(parsed ? m_impl->manifest_parses : m_impl->manifest_hits);
    auto cached = std::static_pointer_cast<const CachedManifest>(value);
    if (cached->json != json && *cached->json != *json)
        return parse();  // another text of the same hash and size: parsed, not cached
    return cached;
}

std::shared_ptr<const RankImage> Cache::find_ranks(const std::string& key)
{
    return std::static_pointer_cast<const RankImage>(m_impl->values.find("ranks\n" + key));
}

void Cache::set_max_bytes(size_t max_bytes) { m_impl->values.set_max_bytes(max_bytes); }

size_t Cache::max_bytes() const { return m_impl->values.max_bytes(); }

size_t Cache::bytes() const { return m_impl->values.bytes(); }

Cache::Stats Cache::stats() const
{
    // The manifest counts first: they are bumped after the LruCache's, so never exceed them.
    Stats out;
    out.manifest_parses = m_impl->manifest_parses;
    out.manifest_hits = m_impl->manifest_hits;
    const auto s = m_impl->values.stats();
    out.decodes = s.made - out.manifest_parses;
    out.hits = s.hits - out.manifest_hits;
    out.evictions = s.evictions;
    return out;
}

void Cache::clear()
{
    m_impl->values.clear();
    m_impl->manifest_parses = 0;
    m_impl->manifest_hits = 0;
    std::lock_guard<std::mutex> lock(m_impl->mutex);
    m_impl->file_of_path.clear();
}

}  // namespace idmatte
