// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Shared helpers of the fuzz targets. A target fails (abort -> libFuzzer "crash") when
//   - an invariant it checks does not hold (FUZZ_CHECK), or
//   - anything but idmatte::Error escapes the library: the core promises one exception type
//     whose message names the context, so a std::bad_alloc, nlohmann or OIIO exception
//     escaping is a bug (the CLI would print a meaningless message or terminate).

#include <idmatte/error.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>
#include <vector>

namespace fuzz {

[[noreturn]] inline void fail(const char* file, int line, const std::string& what)
{
    std::fprintf(stderr, "FUZZ CHECK FAILED at %s:%d: %s\n", file, line, what.c_str());
    std::fflush(stderr);
    std::abort();
}

#define FUZZ_CHECK(cond, msg)                                                  \
    do {                                                                       \
        if (!(cond))                                                           \
            ::fuzz::fail(__FILE__, __LINE__, std::string(#cond " -- ") + (msg)); \
    } while (0)

// Run f(); an idmatte::Error is an accepted outcome (returns false), any other exception is a
// bug. An Error must carry a message with the "context: problem" form. (One line is checked by the
// corpus tests, not here: names from files may hold newlines, see tests/reliability.)
template<class F> bool expect_ok_or_error(const char* what, F&& f)
{
    try {
        f();
        return true;
    } catch (const idmatte::Error& e) {
        const std::string m = e.what();
        if (m.empty() || m.find(": ") == std::string::npos)
            fail(__FILE__, __LINE__, std::string(what) + ": idmatte::Error without context: " + m);
        return false;
    } catch (const std::exception& e) {
        fail(__FILE__, __LINE__,
             std::string(what) + ": non-idmatte exception escaped: " + e.what());
    } catch (...) {
        fail(__FILE__, __LINE__, std::string(what) + ": unknown exception escaped");
    }
}

// Split fuzz bytes at '\0' into strings (a cheap way to fuzz vectors of entries).
inline std::vector<std::string> split_nul(std::string_view data)
{
    std::vector<std::string> out;
    size_t start = 0;
    for (size_t i = 0; i <= data.size(); ++i)
        if (i == data.size() || data[i] == '\0') {
            out.emplace_back(data.substr(start, i - start));
            start = i + 1;
        }
    return out;
}

inline std::string printable(std::string_view s, size_t max = 200)
{
    std::string out;
    for (unsigned char c : s.substr(0, max)) {
        if (c >= 0x20 && c < 0x7f && c != '\\') {
            out += char(c);
        } else {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\x%02x", c);
            out += buf;
        }
    }
    if (s.size() > max)
        out += "...";
    return out;
}

}  // namespace fuzz
