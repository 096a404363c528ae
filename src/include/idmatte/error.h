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

class Error : public std::runtime_error {
public:
    explicit Error(const std::string& message) : std::runtime_error(message) {}
    /// "context: message", the form every idmatte error takes.
    Error(std::string_view context, std::string_view message)
        : std::runtime_error(std::string(context) + ": " + std::string(message))
    {
    }
};

}  // namespace idmatte
