// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Manifest names as file names (UTF-8 kept, only what a file name cannot hold replaced) and as
// ASCII channel names.
#include <idmatte/error.h>
#include <idmatte/file_names.h>
#include <idmatte/hash.h>

#include <algorithm>

#include <cctype>
#include <cstdint>
#include <set>

namespace idmatte {

namespace {

constexpr size_t kMaxBytes = 200;

// The length of the UTF-8 sequence starting at s[i] (1..4), or 0 when it is not valid UTF-8
// (a stray continuation byte, a truncated or overlong sequence, a surrogate, > U+10FFFF).
size_t utf8_length(const std::string& s, size_t i)
{
    const auto b = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
    const unsigned char c = b(i);
    size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xe ? 3 : (c >> 3) == 0x1e ? 4 : 0;
    if (n == 0 || i + n > s.size())
        return 0;
    uint32_t cp = n == 1 ? c : n == 2 ? (c & 0x1f) : n == 3 ? (c & 0x0f) : (c & 0x07);
    for (size_t k = 1; k < n; ++k) {
        if ((b(i + k) & 0xc0) != 0x80)
            return 0;
        cp = (cp << 6) | (b(i + k) & 0x3f);
    }
    static const uint32_t min_for_length[5] = { 0, 0, 0x80, 0x800, 0x10000 };
    if (cp < min_for_length[n] || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff))
        return 0;
    return n;
}

std::string file_name(const std::string& name)
{
    std::string out;
    for (size_t i = 0; i < name.size();) {
        const size_t n = utf8_length(name, i);
        const unsigned char c = static_cast<unsigned char>(name[i]);
        const bool bad = n == 0 || c < 0x20 || c == 0x7f || c == '/' || c == '\\'
                         || (i == 0 && c == '.');
        const size_t step = n == 0 ? 1 : n;
        const size_t add = bad ? 1 : step;
        if (out.size() + add > kMaxBytes)
            break;
        if (bad)
            out += '_';
        else
            out.append(name, i, step);
        i += step;
    }
    // Windows drops trailing spaces and dots from file names and Explorer hides them: a file
    // named so could not be opened by its own name there.
    while (!out.empty() && (out.back() == ' ' || out.back() == '.'))
        out.pop_back();
    return out.empty() ? "unnamed" : out;
}

std::string channel_name(const std::string& name, uint32_t id)
{
    // Without an ASCII letter (a Cyrillic name, digits and signs) the name would become a row
    // of '_' that says nothing and tells one such name from another only by a "_2": the id does.
    if (std::none_of(name.begin(), name.end(),
                     [](unsigned char c) { return c < 0x80 && std::isalpha(c); }))
        return "id_" + id_hex(id);
    std::string out;
    for (const unsigned char c : name)
        out += (std::isalnum(c) || c == '_' || c == '-') ? char(c) : '_';
    if (std::isdigit(static_cast<unsigned char>(out[0])) || out[0] == '-')
        out.insert(out.begin(), '_');
    return out;
}

// `rename` of each name (and its index), a repeat of an earlier result made unique with "_2",
// "_3", ...
template<class Rename>
std::vector<std::string> unique_names(const std::vector<std::string>& names, Rename rename)
{
    std::vector<std::string> out;
    std::set<std::string> taken;
    for (size_t i = 0; i < names.size(); ++i) {
        const std::string base = rename(names[i], i);
        std::string unique = base;
        for (int n = 2; taken.count(unique); ++n)
            unique = base + "_" + std::to_string(n);
        taken.insert(unique);
        out.push_back(std::move(unique));
    }
    return out;
}

}  // namespace

std::vector<std::string> file_names(const std::vector<std::string>& names)
{
    return unique_names(names, [](const std::string& name, size_t) { return file_name(name); });
}

std::vector<std::string> channel_names(const std::vector<std::string>& names,
                                       const std::vector<uint32_t>& ids)
{
    if (ids.size() != names.size())
        throw Error(ErrorKind::Usage, "channel_names", std::to_string(names.size()) + " names but "
                                                           + std::to_string(ids.size()) + " ids");
    return unique_names(names, [&](const std::string& name, size_t i) {
        return channel_name(name, ids[i]);
    });
}

}  // namespace idmatte
