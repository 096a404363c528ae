// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file error.h
/// The one exception type of idmatte. Every error has a kind (what went wrong, for programs: the
/// CLI's exit code and the Python exception class come from it) and a context (the file, layer,
/// list entry or option at fault). Its message starts with the context, so that the CLI can
/// print it as a single line and Python can raise it unchanged.

#include <atomic>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <string_view>

namespace idmatte {

/// What kind of failure an Error reports. Front ends decide by kind, never by message text.
enum class ErrorKind {
    Usage,    ///< bad arguments: a malformed list, option, parameter or frame list
    Input,    ///< a file that cannot be found, opened or read
    Output,   ///< a file that cannot be written
    Format,   ///< a file that is readable but corrupt or invalid (half ids, a bad header)
    Resource  ///< too large for this machine (memory)
};

/// "usage", "input", "output", "format" or "resource".
inline const char* error_kind_name(ErrorKind kind)
{
    switch (kind) {
    case ErrorKind::Usage: return "usage";
    case ErrorKind::Input: return "input";
    case ErrorKind::Output: return "output";
    case ErrorKind::Format: return "format";
    case ErrorKind::Resource: return "resource";
    }
    return "input";
}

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
    /// A message that already names what is at fault; kind Input, no separate context.
    explicit Error(std::string_view message) : Error(ErrorKind::Input, {}, message) {}
    /// "context: message", kind Input.
    Error(std::string_view context, std::string_view message)
        : Error(ErrorKind::Input, context, message)
    {
    }
    /// "context: message" (just "message" when context is empty).
    Error(ErrorKind kind, std::string_view context, std::string_view message)
        : std::runtime_error(compose(context, message)), m_kind(kind), m_context(one_line(context))
    {
    }

    ErrorKind kind() const { return m_kind; }
    /// The file, layer, entry or option at fault ("" when the message alone says it).
    const std::string& context() const { return m_context; }
    /// What is wrong, without the context (what() is "context: message").
    std::string message() const
    {
        const std::string_view all = what();
        return std::string(m_context.empty() ? all : all.substr(m_context.size() + 2));
    }

private:
    static std::string compose(std::string_view context, std::string_view message)
    {
        if (context.empty())
            return one_line(message);
        std::string text(context);
        text += ": ";
        text += message;
        return one_line(text);
    }

    ErrorKind m_kind;
    std::string m_context;
};

/// The first exception thrown by the tasks of a parallel loop, kept to be rethrown after it:
/// an exception must never escape an OIIO::parallel_for / parallel_image worker (it would
/// terminate the process or be lost in the pool). Once one task has failed, later tasks are
/// skipped, so a failing loop ends quickly.
///
///     FirstException first;
///     OIIO::parallel_for(0, n, [&](int64_t i) { first.run([&] { work(i); }); });
///     first.rethrow();
class FirstException {
public:
    /// Run `task` unless an earlier task failed; keep its exception if it is the first.
    template<class F> void run(F&& task) noexcept
    {
        if (failed())
            return;
        try {
            task();
        } catch (...) {
            std::lock_guard<std::mutex> lock(m_mutex);
            if (!m_first)
                m_first = std::current_exception();
            m_failed = true;
        }
    }
    bool failed() const { return m_failed.load(std::memory_order_relaxed); }
    /// Rethrow the kept exception, if any (call after the loop has joined).
    void rethrow() const
    {
        if (m_first)
            std::rethrow_exception(m_first);
    }

private:
    std::mutex m_mutex;
    std::exception_ptr m_first;
    std::atomic<bool> m_failed { false };
};

}  // namespace idmatte
