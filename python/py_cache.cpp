// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The shared cache (cache.h) as Python sees it: its stats and its limit. Python's layers
// decode through the same process-wide cache as every other front end.
#include "py_common.h"

#include <idmatte/cache.h>

using namespace idmatte;
using namespace idmatte::python;

void declare_cache(py::module_& m)
{
    m.def(
        "cache_stats",
        [] {
            const auto& cache = Cache::shared();
            const Cache::Stats s = cache->stats();
            py::dict d;
            d["decodes"] = s.decodes;
            d["hits"] = s.hits;
            d["evictions"] = s.evictions;
            d["manifest_parses"] = s.manifest_parses;
            d["manifest_hits"] = s.manifest_hits;
            d["bytes"] = cache->bytes();
            d["max_bytes"] = cache->max_bytes();
            // The node result cache beside it (idmatte.nodes.cache_stats()).
            d["results"] = py::module_::import("idmatte.nodes").attr("cache_stats")();
            return d;
        },
        R"doc(The shared cache of decoded ranks and opened files, as a dict.

``decodes`` (values made: rank decodes and file opens), ``hits`` (requests
served from the cache), ``evictions`` (entries dropped to stay under the limit),
``manifest_parses`` and ``manifest_hits`` (manifests parsed, and served parsed: keyed by their
bytes, so the frames of a shot parse one manifest once), ``bytes`` (held now) and
``max_bytes`` (the limit). The cache is shared with every other user of idmatte in the
process; a file re-rendered on disk is decoded again, never mixed with the old one.
``results`` is the node result cache beside it (idmatte.nodes.cache_stats()).

>>> sorted(idmatte.cache_stats())
['bytes', 'decodes', 'evictions', 'hits', 'manifest_hits', 'manifest_parses', 'max_bytes', 'results']
)doc");
    m.def(
        "set_cache_limit",
        [](size_t max_bytes) {
            py::gil_scoped_release release;
            Cache::shared()->set_max_bytes(max_bytes);
        },
        py::arg("max_bytes"),
        R"doc(Set the shared cache's limit in bytes (evicting at once if it holds more).

The default is $IDMATTE_CACHE_MB megabytes when set, else a quarter of physical memory. Arrays
already returned stay valid: eviction only drops the cache's reference.
)doc");
    m.def(
        "clear_cache",
        [] {
            py::gil_scoped_release release;
            Cache::shared()->clear();
        },
        "Drop everything the shared cache holds and reset its stats (arrays in use stay valid).");
}
