// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file error.h
/// The one exception type of idmatte. Every message starts with the context at fault (a file,
/// a layer, a list entry) so that the CLI can print it as a single line and Python can raise it
/// unchanged.

#include <stdexcept>
#include <string>
#include <string_view>

namespace idmatte {

/// `text` with control characters escaped as \xNN: names and paths come from files, and a
/// message printed from them must stay one line (a '\n' in a layer name must neither split an
/// error nor forge a second one).
inline std::string one_line(std::string_view text)
{
    static constexpr char hex[] = "0123456789abcdef";
    std::string out;
    out.reserve(text.size());
    for (const char ch : text) {
        const auto c = static_cast<unsigned char>(ch);
        if (c < 0x20 || c == 0x7f) {
            out += "\\x";
            out += hex[c >> 4];
            out += hex[c & 15];
        } else {
            out += ch;
        }
    }
    return out;
}

class Error : public std::runtime_error {
public:
    explicit Error(std::string_view message) : std::runtime_error(one_line(message)) {}
    /// "context: message", the form every idmatte error takes.
    Error(std::string_view context, std::string_view message)
        : std::runtime_error(one_line(std::string(context) + ": " + std::string(message)))
    {
    }
};

}  // namespace idmatte
