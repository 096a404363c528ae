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
// manifest has thousands of names and most are far from the word). `rows` are three rows of
// scratch, reused between calls.
size_t distance(std::string_view a, std::string_view b, size_t limit, std::vector<size_t>* rows)
{
    const size_t n = a.size(), m = b.size();
    if ((n > m ? n - m : m - n) > limit)
        return limit + 1;
    for (int r = 0; r < 3; ++r)
        rows[r].assign(m + 1, 0);
    std::vector<size_t>*prev2 = &rows[0], *prev = &rows[1], *cur = &rows[2];
    for (size_t j = 0; j <= m; ++j)
        (*prev)[j] = j;
    for (size_t i = 1; i <= n; ++i) {
        (*cur)[0] = i;
        size_t row_min = i;
        for (size_t j = 1; j <= m; ++j) {
            const size_t cost = fold(a[i - 1]) == fold(b[j - 1]) ? 0 : 1;
            size_t d = std::min({ (*prev)[j] + 1, (*cur)[j - 1] + 1, (*prev)[j - 1] + cost });
            if (i > 1 && j > 1 && fold(a[i - 1]) == fold(b[j - 2])
                && fold(a[i - 2]) == fold(b[j - 1]))
                d = std::min(d, (*prev2)[j - 2] + 1);
            (*cur)[j] = d;
            row_min = std::min(row_min, d);
        }
        if (row_min > limit)
            return limit + 1;
        std::swap(prev2, prev);
        std::swap(prev, cur);
    }
    return (*prev)[m];
}

size_t threshold(std::string_view a, std::string_view b)
{
    return std::max<size_t>(1, std::max(a.size(), b.size()) / 3);
}

std::string hint(const std::string& best)
{
    return best.empty() ? std::string() : " (did you mean '" + one_line(best) + "'?)";
}

}  // namespace

std::string closest_name(std::string_view word, const std::vector<std::string>& candidates)
{
    std::string best;
    size_t best_distance = 0;
    std::vector<size_t> rows[3];
    for (const std::string& c : candidates) {
        if (c == word)
            return {};
        const size_t limit = threshold(word, c);
        const size_t d = distance(word, c, limit, rows);
        if (d <= limit && (best.empty() || d < best_distance)) {
            best = c;
            best_distance = d;
        }
    }
    return best;
}

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates)
{
    return hint(closest_name(word, candidates));
}

std::string ClosestName::did_you_mean() const { return hint(best()); }

ClosestName::ClosestName(std::string_view word) : m_word(word)
{
    for (char c : word)
        ++m_letters[static_cast<unsigned char>(fold(c))];
}

void ClosestName::offer(std::string_view c)
{
    if (m_exact)
        return;
    if (c == m_word) {
        m_exact = true;
        return;
    }
    // Only a closer name, or one as close that sorts first, can replace the best so far.
    size_t limit = threshold(m_word, c);
    if (!m_best.empty()) {
        if (c < std::string_view(m_best))
            limit = std::min(limit, m_best_distance);
        else if (m_best_distance == 0)
            return;
        else
            limit = std::min(limit, m_best_distance - 1);
    }
    const size_t n = m_word.size(), m = c.size();
    if ((n > m ? n - m : m - n) > limit)
        return;
    // Every edit (swaps included) changes the letters shared by at most one, so max(n, m) less
    // the letters the two have in common is a bound below the distance; it costs one pass.
    size_t shared = 0;
    for (char ch : c)
        shared += m_letters[static_cast<unsigned char>(fold(ch))]-- > 0;
    for (char ch : c)
        ++m_letters[static_cast<unsigned char>(fold(ch))];
    if (std::max(n, m) - shared > limit)
        return;
    const size_t d = distance(m_word, c, limit, m_rows);
    if (d <= limit) {
        m_best.assign(c);
        m_best_distance = d;
    }
}

}  // namespace idmatte
