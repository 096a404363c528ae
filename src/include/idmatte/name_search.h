// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file name_search.h
/// Finding names in a manifest of hundreds of thousands, as one types (the viewer's names
/// search box, Python's Layer.find_names): one pass over the names, keeping only the first
/// few in name order, so neither the answer nor its cost grows with what matches.

#include <idmatte/manifest.h>

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

struct NameSearch {
    size_t total = 0;                ///< how many names match
    std::vector<std::string> names;  ///< the first `limit` of them, in byte order
};

/// The names of `manifest` that match `query`. A query with a wildcard (matte_list.h's
/// has_wildcards) is a matte-list pattern, and the names found are those it keys: the whole
/// name must match, case-sensitively. Any other query is plain text found anywhere in a name,
/// ignoring ASCII case ("lamp" finds "/set/Lamp_01"). An empty query matches nothing.
NameSearch find_names(const Manifest& manifest, std::string_view query, size_t limit);

}  // namespace idmatte
