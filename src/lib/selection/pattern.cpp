// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Level 2 of the list grammar: an entry as a wildcard pattern over manifest names.
// Compiled once into tokens, so that finding each class's closing bracket is a linear
// pre-pass (scanning for it at every '[' made hostile patterns cubic) and matching a
// 100,000-name manifest does no parsing per name.
#include <idmatte/matte_list.h>

namespace idmatte {

namespace {

// Length of the UTF-8 character starting at s[i] (1 for invalid bytes, so matching never stalls).
size_t utf8_length(std::string_view s, size_t i)
{
    const unsigned char c = static_cast<unsigned char>(s[i]);
    const size_t len = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 1;
    if (i + len > s.size())
        return 1;
    for (size_t k = 1; k < len; ++k)
        if ((static_cast<unsigned char>(s[i + k]) & 0xc0) != 0x80)
            return 1;
    return len;
}

uint32_t utf8_decode(std::string_view s, size_t i, size_t len)
{
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (len == 1)
        return c;
    uint32_t cp = c & (0xffu >> (len + 1));
    for (size_t k = 1; k < len; ++k)
        cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3fu);
    return cp;
}

}  // namespace

bool Pattern::CharClass::contains(uint32_t cp) const
{
    bool hit = false;
    for (const auto& [lo, hi] : ranges)
        hit = hit || (lo <= cp && cp <= hi);
    return hit != negate;
}

Pattern::Pattern(std::string_view p)
{
    const size_t n = p.size();
    // escaped[i]: p[i] follows an escaping backslash. next_close[i]: the first unescaped ']' at
    // or after i (n if none). Both in one pass each, so every class end is found in O(1).
    std::vector<bool> escaped(n, false);
    for (size_t i = 0; i + 1 < n; ++i)
        if (p[i] == '\\' && !escaped[i])
            escaped[i + 1] = true;
    std::vector<size_t> next_close(n + 1, n);
    for (size_t i = n; i-- > 0;)
        next_close[i] = (p[i] == ']' && !escaped[i]) ? i : next_close[i + 1];

    for (size_t i = 0; i < n;) {
        const char c = p[i];
        if (c == '\\' && i + 1 < n) {
            m_tokens.push_back({ Token::Byte, static_cast<unsigned char>(p[i + 1]) });
            i += 2;
        } else if (c == '*') {
            if (m_tokens.empty() || m_tokens.back().kind != Token::Star)
                m_tokens.push_back({ Token::Star, 0 });
            m_wildcards = true;
            ++i;
        } else if (c == '?') {
            m_tokens.push_back({ Token::AnyChar, 0 });
            m_wildcards = true;
            ++i;
        } else if (c == '[') {
            size_t first = i + 1;
            CharClass cls;
            if (first < n && (p[first] == '!' || p[first] == '^')) {
                cls.negate = true;
                ++first;
            }
            // A ']' right after the opening (and negation) is a member, not the end.
            const size_t close = first < n ? next_close[p[first] == ']' ? first + 1 : first] : n;
            if (close >= n) {  // unclosed: a literal '['
                m_tokens.push_back({ Token::Byte, static_cast<unsigned char>(c) });
                ++i;
                continue;
            }
            for (size_t j = first; j < close;) {
                if (p[j] == '\\' && j + 1 < close)
                    ++j;
                size_t len = utf8_length(p, j);
                const uint32_t lo = utf8_decode(p, j, len);
                j += len;
                uint32_t hi = lo;
                if (j + 1 < close && p[j] == '-') {
                    size_t k = j + 1;
                    if (p[k] == '\\' && k + 1 < close)
                        ++k;
                    len = utf8_length(p, k);
                    hi = utf8_decode(p, k, len);
                    j = k + len;
                }
                cls.ranges.emplace_back(lo, hi);
            }
            m_tokens.push_back({ Token::Class, uint32_t(m_classes.size()) });
            m_classes.push_back(std::move(cls));
            m_wildcards = true;
            i = close + 1;
        } else {
            m_tokens.push_back({ Token::Byte, static_cast<unsigned char>(c) });
            ++i;
        }
    }
}

bool Pattern::matches(std::string_view s) const
{
    // Greedy matching that backtracks only to the last star: correct for globs, and linear in
    // the name for each pattern position.
    const size_t nt = m_tokens.size();
    size_t ti = 0, si = 0;
    size_t star_t = SIZE_MAX, star_s = 0;
    while (si < s.size()) {
        if (ti < nt) {
            const Token& t = m_tokens[ti];
            if (t.kind == Token::Star) {
                star_t = ++ti;
                star_s = si;
                continue;
            }
            const size_t len = utf8_length(s, si);
            if (t.kind == Token::AnyChar
                || (t.kind == Token::Class
                    && m_classes[t.value].contains(utf8_decode(s, si, len)))) {
                ++ti;
                si += len;
                continue;
            }
            if (t.kind == Token::Byte && static_cast<unsigned char>(s[si]) == t.value) {
                ++ti;
                ++si;
                continue;
            }
        }
        if (star_t == SIZE_MAX)
            return false;
        ti = star_t;
        star_s += utf8_length(s, star_s);
        si = star_s;
    }
    while (ti < nt && m_tokens[ti].kind == Token::Star)
        ++ti;
    return ti == nt;
}

bool has_wildcards(std::string_view entry) { return Pattern(entry).has_wildcards(); }

bool match_entry(std::string_view pattern, std::string_view name)
{
    return Pattern(pattern).matches(name);
}

}  // namespace idmatte
