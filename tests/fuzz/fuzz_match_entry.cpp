// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Fuzz target: wildcard matching of a pattern entry against a manifest name.
// Input: pattern '\0' name (without a '\0' the whole input is both).
// Properties:
//   1. match_entry never hangs: its CPU time is checked against a quadratic budget
//      (|pattern| * |name| steps), so a cubic or exponential path fails even when it is still
//      fast on small inputs; libFuzzer's -timeout catches outright hangs.
//   2. Without wildcards, matching is exactly equality with the unescaped entry.
//   3. For ASCII patterns without '[', the result equals an independent dynamic-programming
//      matcher over the name's UTF-8 characters (`?` = one character, invalid bytes count as one).
//   4. Selection::resolve of the pattern against a manifest of the names selects exactly the
//      ids of the names that match.
#include "fuzz_common.h"

#include <idmatte/hash.h>
#include <idmatte/manifest.h>
#include <idmatte/matte_list.h>

#include <algorithm>
#include <ctime>

using namespace idmatte;

namespace {

// Units of a name: one UTF-8 character when well formed, else one byte.
std::vector<std::string_view> utf8_units(std::string_view s)
{
    std::vector<std::string_view> units;
    for (size_t i = 0; i < s.size();) {
        const unsigned char c = static_cast<unsigned char>(s[i]);
        size_t len = 1;
        if (c >= 0xc0 && c < 0xe0)
            len = 2;
        else if (c >= 0xe0 && c < 0xf0)
            len = 3;
        else if (c >= 0xf0 && c < 0xf8)
            len = 4;
        if (i + len > s.size())
            len = 1;
        for (size_t k = 1; k < len; ++k)
            if ((static_cast<unsigned char>(s[i + k]) & 0xc0) != 0x80) {
                len = 1;
                break;
            }
        units.push_back(s.substr(i, len));
        i += len;
    }
    return units;
}

// Reference glob for ASCII patterns made of literals, `\x`, `?` and `*` (no classes).
bool reference_match(std::string_view pattern, std::string_view name)
{
    enum Kind { Lit, Any, Star };
    struct Tok {
        Kind kind;
        char c;
    };
    std::vector<Tok> toks;
    for (size_t i = 0; i < pattern.size(); ++i) {
        if (pattern[i] == '\\' && i + 1 < pattern.size())
            toks.push_back({ Lit, pattern[++i] });
        else if (pattern[i] == '*')
            toks.push_back({ Star, 0 });
        else if (pattern[i] == '?')
            toks.push_back({ Any, 0 });
        else
            toks.push_back({ Lit, pattern[i] });
    }
    const std::vector<std::string_view> units = utf8_units(name);
    // prev[j]: tokens[0..t) match units[0..j).
    std::vector<char> prev(units.size() + 1, 0), cur(units.size() + 1, 0);
    prev[0] = 1;
    for (const Tok& t : toks) {
        std::fill(cur.begin(), cur.end(), 0);
        for (size_t j = 0; j <= units.size(); ++j) {
            if (t.kind == Star)
                cur[j] = prev[j] || (j > 0 && cur[j - 1]);
            else if (j > 0)
                cur[j] = prev[j - 1]
                         && (t.kind == Any || (units[j - 1].size() == 1 && units[j - 1][0] == t.c));
        }
        std::swap(prev, cur);
    }
    return prev[units.size()] != 0;
}

// CPU time of this thread: unlike the wall clock it does not grow when a loaded machine (make
// test runs the fuzz smoke beside other jobs) hands the core to another process.
double thread_cpu_ns()
{
    timespec t {};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return double(t.tv_sec) * 1e9 + double(t.tv_nsec);
}

bool is_ascii(std::string_view s)
{
    return std::all_of(s.begin(), s.end(), [](char c) { return static_cast<unsigned char>(c) < 0x80; });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    const size_t nul = text.find('\0');
    const std::string_view pattern = text.substr(0, nul);
    const std::string_view name = nul == std::string_view::npos ? text : text.substr(nul + 1);

    // 1. CPU time against a quadratic budget; re-measure before blaming (a shared machine's
    // caches and frequency still vary).
    bool result = false;
    const double steps = double(pattern.size() + 1) * double(name.size() + 1);
    // 1 us per step: ASan-instrumented; the cubic case of regressions/ costs ~3 us per step at
    // |p| = 400 and grows linearly from there.
    const double budget_ns = 1e7 + 1000.0 * steps;
    double best_ns = 1e300;
    for (int attempt = 0; attempt < 3 && best_ns > budget_ns; ++attempt) {
        const double t0 = thread_cpu_ns();
        result = match_entry(pattern, name);
        best_ns = std::min(best_ns, thread_cpu_ns() - t0);
    }
    FUZZ_CHECK(best_ns <= budget_ns, "match_entry took " + std::to_string(best_ns / 1e6)
                                         + " ms for |p|=" + std::to_string(pattern.size())
                                         + " |s|=" + std::to_string(name.size())
                                         + ": worse than quadratic");

    // 2. No wildcards: equality.
    if (!has_wildcards(pattern))
        FUZZ_CHECK(result == (unescape_entry(pattern) == name),
                   "literal pattern " + fuzz::printable(pattern) + " vs " + fuzz::printable(name));

    // 3. Differential check against the reference matcher.
    if (is_ascii(pattern) && pattern.find('[') == std::string_view::npos
        && pattern.size() * name.size() < 4'000'000)
        FUZZ_CHECK(result == reference_match(pattern, name),
                   "match_entry(" + fuzz::printable(pattern) + ", " + fuzz::printable(name)
                       + ") = " + (result ? "true" : "false") + ", reference disagrees");

    // 4. Resolution against a manifest of the name and a few neighbours.
    if (has_wildcards(pattern)) {
        std::vector<Manifest::Entry> entries;
        std::vector<std::string> names = { std::string(name), std::string(name) + "x",
                                           std::string(name.substr(0, name.size() / 2)), "" };
        for (const std::string& n : names)
            entries.push_back({ n, hash_name(n) });
        const Manifest manifest(entries);
        std::vector<uint32_t> expected;
        for (const Manifest::Entry& e : manifest.entries())
            if (match_entry(pattern, e.name))
                expected.push_back(e.id);
        std::vector<std::string> unmatched;
        Selection sel;
        // An entry that starts with an unescaped '<' is a raw id, and refused when malformed.
        const bool raw = pattern.front() == '<';
        const bool ok = fuzz::expect_ok_or_error("Selection::resolve", [&] {
            sel = Selection::resolve({ std::string(pattern) }, manifest, HashKind::Murmur3, &unmatched);
        });
        FUZZ_CHECK(ok || raw, "a wildcard entry was refused: " + fuzz::printable(pattern));
        if (ok && !raw) {
            FUZZ_CHECK(sel.ids() == Selection(expected).ids(), "resolve disagrees with match_entry");
            FUZZ_CHECK(unmatched.empty() == !expected.empty(), "unmatched report is wrong");
        }
    }
    return 0;
}
