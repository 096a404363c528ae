// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Closest-name suggestions for typos (optimal string alignment distance).
#include <idmatte/error.h>
#include <idmatte/suggest.h>

#include <algorithm>
#include <cctype>

namespace idmatte {

namespace {

char fold(char c) { return char(std::tolower(static_cast<unsigned char>(c))); }

// Edit distance with adjacent swaps, case-insensitive; stops early above `limit` (a
// manifest has thousands of names and most are far from the word).
size_t distance(std::string_view a, std::string_view b, size_t limit)
{
    const size_t n = a.size(), m = b.size();
    if ((n > m ? n - m : m - n) > limit)
        return limit + 1;
    std::vector<size_t> prev2(m + 1), prev(m + 1), cur(m + 1);
    for (size_t j = 0; j <= m; ++j)
        prev[j] = j;
    for (size_t i = 1; i <= n; ++i) {
        cur[0] = i;
        size_t row_min = cur[0];
        for (size_t j = 1; j <= m; ++j) {
            const size_t cost = fold(a[i - 1]) == fold(b[j - 1]) ? 0 : 1;
            cur[j] = std::min({ prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost });
            if (i > 1 && j > 1 && fold(a[i - 1]) == fold(b[j - 2])
                && fold(a[i - 2]) == fold(b[j - 1]))
                cur[j] = std::min(cur[j], prev2[j - 2] + 1);
            row_min = std::min(row_min, cur[j]);
        }
        if (row_min > limit)
            return limit + 1;
        std::swap(prev2, prev);
        std::swap(prev, cur);
    }
    return prev[m];
}

}  // namespace

std::string closest_name(std::string_view word, const std::vector<std::string>& candidates)
{
    std::string best;
    size_t best_distance = 0;
    for (const std::string& c : candidates) {
        if (c == word)
            return {};
        const size_t limit = std::max<size_t>(1, std::max(word.size(), c.size()) / 3);
        const size_t d = distance(word, c, limit);
        if (d <= limit && (best.empty() || d < best_distance)) {
            best = c;
            best_distance = d;
        }
    }
    return best;
}

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates)
{
    const std::string best = closest_name(word, candidates);
    return best.empty() ? std::string() : " (did you mean '" + one_line(best) + "'?)";
}

}  // namespace idmatte
