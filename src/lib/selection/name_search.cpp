// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Name search: one pass, a bounded heap of the smallest matches (n log limit, not a sort of
// everything that matched).
#include <idmatte/matte_list.h>
#include <idmatte/name_search.h>

#include <algorithm>
#include <cctype>
#include <functional>
#include <queue>

namespace idmatte {

namespace {

char fold(char c) { return char(std::tolower(static_cast<unsigned char>(c))); }

bool contains_folded(std::string_view name, std::string_view folded_query)
{
    return std::search(name.begin(), name.end(), folded_query.begin(), folded_query.end(),
                       [](char a, char b) { return fold(a) == b; })
           != name.end();
}

}  // namespace

NameSearch find_names(const Manifest& manifest, std::string_view query, size_t limit)
{
    NameSearch found;
    if (query.empty())
        return found;
    std::function<bool(std::string_view)> matches;
    if (has_wildcards(query)) {
        matches = [pattern = Pattern(query)](std::string_view name) {
            return pattern.matches(name);
        };
    } else {
        std::string folded(query);
        std::transform(folded.begin(), folded.end(), folded.begin(), fold);
        matches = [folded](std::string_view name) { return contains_folded(name, folded); };
    }
    // The largest kept name on top, so a smaller match replaces it.
    std::priority_queue<std::string> kept;
    manifest.for_each([&](std::string_view name, uint32_t) {
        if (!matches(name))
            return;
        ++found.total;
        if (kept.size() < limit)
            kept.emplace(name);
        else if (limit > 0 && name < kept.top()) {
            kept.pop();
            kept.emplace(name);
        }
    });
    found.names.resize(kept.size());
    for (size_t i = kept.size(); i-- > 0; kept.pop())
        found.names[i] = kept.top();
    return found;
}

}  // namespace idmatte
