// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Level 1 of the list grammar (list text <-> entries) and level 2 (entry <-> name pattern).
// The reader behaves as Python's csv module does with the settings Nuke's Cryptomatte uses
// (quotechar '"', escapechar '\', no doubled quotes, skipinitialspace), so lists paste
// between tools unchanged.
#include <idmatte/error.h>
#include <idmatte/matte_list.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace idmatte {

std::vector<std::string> parse_list(std::string_view text)
{
    std::vector<std::string> entries;
    size_t i = 0;
    const size_t n = text.size();
    while (i <= n) {
        while (i < n && text[i] == ' ')
            ++i;
        std::string entry;
        bool quoted = false;
        if (i < n && text[i] == '"') {
            quoted = true;
            const size_t open = i++;
            for (;;) {
                if (i >= n)
                    throw Error("matte list", "unclosed quote in entry starting at column "
                                                  + std::to_string(open + 1) + ": "
                                                  + std::string(text.substr(open)));
                if (text[i] == '\\') {
                    if (i + 1 >= n)
                        throw Error("matte list", "dangling backslash at the end of the list");
                    entry += text[i + 1];
                    i += 2;
                } else if (text[i] == '"') {
                    ++i;
                    break;
                } else {
                    entry += text[i++];
                }
            }
        }
        // Bare part (or what follows a closing quote, which csv appends to the field).
        while (i < n && text[i] != ',') {
            if (text[i] == '\\') {
                if (i + 1 >= n)
                    throw Error("matte list", "dangling backslash at the end of the list");
                entry += text[i + 1];
                i += 2;
            } else {
                entry += text[i++];
            }
        }
        if (quoted || !entry.empty())
            entries.push_back(std::move(entry));
        ++i;  // skip the comma (or step past the end)
    }
    return entries;
}

std::string format_list(const std::vector<std::string>& entries)
{
    std::string out;
    for (const std::string& e : entries) {
        if (!out.empty())
            out += ", ";
        const bool needs_escape = e.find_first_of("\"\\") != std::string::npos;
        const bool needs_quotes = needs_escape || e.empty()
                                  || e.find_first_of(" ,") != std::string::npos;
        if (!needs_quotes) {
            out += e;
            continue;
        }
        out += '"';
        for (char c : e) {
            if (c == '"' || c == '\\')
                out += '\\';
            out += c;
        }
        out += '"';
    }
    return out;
}

std::string escape_name(std::string_view name)
{
    std::string out;
    out.reserve(name.size());
    for (char c : name) {
        if (c == '\\' || c == '*' || c == '?' || c == '[' || c == ']')
            out += '\\';
        out += c;
    }
    return out;
}

std::string raw_id_entry(uint32_t id)
{
    char buf[64];
    std::snprintf(buf, sizeof buf, "<%.12g>", double(id_to_float(id)));
    return buf;
}

std::string entry_for_id(uint32_t id, const Manifest& manifest)
{
    if (const std::string* name = manifest.find_name(id))
        return escape_name(*name);
    return raw_id_entry(id);
}

namespace {

// End of a `[...]` class starting at `open` (index of '['), or npos when it is not closed
// (an unclosed '[' is a literal character, as in Python's fnmatch).
size_t class_end(std::string_view p, size_t open)
{
    size_t j = open + 1;
    if (j < p.size() && (p[j] == '!' || p[j] == '^'))
        ++j;
    if (j < p.size() && p[j] == ']')
        ++j;  // a leading ']' is a member
    for (; j < p.size(); ++j) {
        if (p[j] == '\\')
            ++j;
        else if (p[j] == ']')
            return j;
    }
    return std::string_view::npos;
}

// Length of the UTF-8 character starting at s[i] (1 for invalid bytes, so matching never stalls).
size_t utf8_length(std::string_view s, size_t i)
{
    const unsigned char c = static_cast<unsigned char>(s[i]);
    size_t len = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 1;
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
    uint32_t cp = c & (0xff >> (len + 1));
    for (size_t k = 1; k < len; ++k)
        cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3f);
    return cp;
}

// Does code point `cp` belong to the class p[open..close] ('[' and ']' positions)?
bool class_matches(std::string_view p, size_t open, size_t close, uint32_t cp)
{
    size_t j = open + 1;
    bool negate = false;
    if (p[j] == '!' || p[j] == '^') {
        negate = true;
        ++j;
    }
    bool hit = false;
    // class_end() already stepped over a leading ']', so every byte before `close` is a member.
    while (j < close) {
        if (p[j] == '\\' && j + 1 < close)
            ++j;
        size_t len = utf8_length(p, j);
        uint32_t lo = utf8_decode(p, j, len);
        j += len;
        uint32_t hi = lo;
        if (j + 1 < close && p[j] == '-') {
            size_t k = j + 1;
            if (p[k] == '\\' && k + 1 < close)
                ++k;
            size_t len2 = utf8_length(p, k);
            hi = utf8_decode(p, k, len2);
            j = k + len2;
        }
        if (lo <= cp && cp <= hi)
            hit = true;
    }
    return hit != negate;
}

}  // namespace

bool has_wildcards(std::string_view entry)
{
    for (size_t i = 0; i < entry.size(); ++i) {
        if (entry[i] == '\\')
            ++i;
        else if (entry[i] == '*' || entry[i] == '?')
            return true;
        else if (entry[i] == '[' && class_end(entry, i) != std::string_view::npos)
            return true;
    }
    return false;
}

std::string unescape_entry(std::string_view entry)
{
    std::string out;
    out.reserve(entry.size());
    for (size_t i = 0; i < entry.size(); ++i) {
        if (entry[i] == '\\' && i + 1 < entry.size())
            ++i;
        out += entry[i];
    }
    return out;
}

bool parse_raw_id_entry(std::string_view entry, uint32_t& id)
{
    if (entry.size() < 3 || entry.front() != '<' || entry.back() != '>')
        return false;
    const std::string number(entry.substr(1, entry.size() - 2));
    char* end = nullptr;
    const double value = std::strtod(number.c_str(), &end);
    if (end == number.c_str() || *end != '\0' || !std::isfinite(value))
        return false;
    id = float_to_id(static_cast<float>(value));
    return true;
}

bool match_entry(std::string_view p, std::string_view s)
{
    // Iterative glob matching with single-star backtracking: linear in practice, never
    // recursive, so a hostile pattern cannot blow the stack.
    size_t pi = 0, si = 0;
    size_t star_p = std::string_view::npos, star_s = 0;
    while (si < s.size()) {
        if (pi < p.size()) {
            const char c = p[pi];
            if (c == '*') {
                star_p = ++pi;
                star_s = si;
                continue;
            }
            const size_t slen = utf8_length(s, si);
            if (c == '?') {
                ++pi;
                si += slen;
                continue;
            }
            if (c == '[') {
                const size_t close = class_end(p, pi);
                if (close != std::string_view::npos) {
                    if (class_matches(p, pi, close, utf8_decode(s, si, slen))) {
                        pi = close + 1;
                        si += slen;
                        continue;
                    }
                    goto backtrack;
                }
            }
            {
                size_t lit = pi;
                if (c == '\\' && pi + 1 < p.size())
                    lit = pi + 1;
                if (p[lit] == s[si]) {
                    pi = lit + 1;
                    ++si;
                    continue;
                }
            }
        }
    backtrack:
        if (star_p == std::string_view::npos)
            return false;
        pi = star_p;
        star_s += utf8_length(s, star_s);
        si = star_s;
    }
    while (pi < p.size() && p[pi] == '*')
        ++pi;
    return pi == p.size();
}

}  // namespace idmatte
