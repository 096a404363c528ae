// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Level 1 of the list grammar (list text <-> entries) and level 2 (entry <-> name pattern).
// The reader behaves as Python's csv module does with the settings Nuke's Cryptomatte uses
// (quotechar '"', escapechar '\', no doubled quotes, skipinitialspace), so lists paste
// between tools unchanged.
#include <idmatte/error.h>
#include <idmatte/matte_list.h>

#include <algorithm>
#include <cctype>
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
                    throw Error(ErrorKind::Usage, "matte list", "unclosed quote in entry starting at column "
                                                  + std::to_string(open + 1) + ": "
                                                  + std::string(text.substr(open)));
                if (text[i] == '\\') {
                    if (i + 1 >= n)
                        throw Error(ErrorKind::Usage, "matte list", "dangling backslash at the end of the list");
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
                    throw Error(ErrorKind::Usage, "matte list", "dangling backslash at the end of the list");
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
    // A leading '<' would read back as a raw id.
    if (!name.empty() && name.front() == '<')
        out += '\\';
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

namespace {
bool eight_hex_digits(std::string_view s)
{
    return s.size() == 8 && std::all_of(s.begin(), s.end(), [](char c) {
               return std::isxdigit(static_cast<unsigned char>(c)) != 0;
           });
}
}  // namespace

bool parse_raw_id_entry(std::string_view entry, uint32_t& id)
{
    // An unescaped '<' starts a raw id; anything else after it is a mistake to report, not a
    // name to hash (it would select nothing and pass silently).
    if (entry.empty() || entry.front() != '<')
        return false;
    const auto malformed = [&](const std::string& why) {
        return Error(ErrorKind::Usage, "matte list entry '" + std::string(entry) + "'",
                     why + ": a raw id is <number>, e.g. <0.25>, or <0x> and 8 hex "
                                        "digits, e.g. <0x3f800000> (escape the '<' of a name "
                                        "that starts with one)");
    };
    if (entry.size() < 2 || entry.back() != '>')
        throw malformed("unclosed raw id");
    const std::string number(entry.substr(1, entry.size() - 2));
    if (number.empty())
        throw malformed("empty raw id");
    // <0x> and 8 hex digits: the id with those bits, as --info prints ids. strtod would read
    // the same text (or "-0x...") as a hexadecimal float, a different id: no float has an x.
    if (number.find_first_of("xX") != std::string::npos) {
        if (number.size() != 10 || number[0] != '0' || !eight_hex_digits(number.substr(2)))
            throw malformed("a hex id is 0x and 8 hex digits");
        id = uint32_t(std::strtoul(number.c_str() + 2, nullptr, 16));
        return true;
    }
    char* end = nullptr;
    const double value = std::strtod(number.c_str(), &end);
    const float as_float = static_cast<float>(value);
    if (end == number.c_str() || *end != '\0' || std::isspace(static_cast<unsigned char>(number[0]))) {
        if (eight_hex_digits(number))  // an id as --info prints it: say how to write one
            throw malformed("not a number; the id with the bits " + number + " is <0x" + number
                            + ">");
        throw malformed("not a number");
    }
    if (!std::isfinite(value) || !std::isfinite(as_float))
        throw malformed("not a finite float");
    id = float_to_id(as_float);
    return true;
}

}  // namespace idmatte
