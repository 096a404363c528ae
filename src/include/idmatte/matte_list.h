// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file matte_list.h
/// Matte lists exactly as Nuke's and Fusion's Cryptomatte tools read and write them, and their
/// resolution into a Selection of ids. Two levels of escaping (FORMAT.md):
///   list text <-> entries   CSV: commas, optional double quotes, backslash makes the next
///                           character literal;
///   entry     <-> name      a pattern: unescaped `*`, `?`, `[...]` are wildcards matched against
///                           manifest names, `\x` is x literally; `<number>` is a raw float id
///                           and `<0x` + 8 hex digits + `>` the id with those bits (as --info
///                           prints ids: `<0x5def0d04>`). Nuke's gizmo refuses the hex form, so
///                           no list written by Nuke changes meaning; a hex id without `0x`
///                           (`<5def0d04>`) is refused with that hint.
/// A Selection is resolved once (hashing, wildcard matching) so that pixel kernels compare only
/// integers. It is immutable and safe to share between threads.

#include <idmatte/hash.h>
#include <idmatte/manifest.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

/// List text -> entries. Throws Error on an unclosed quote or a dangling backslash.
std::vector<std::string> parse_list(std::string_view text);
/// Entries -> list text, quoting and escaping only where needed; parse_list inverts it.
std::string format_list(const std::vector<std::string>& entries);

/// The entry that matches exactly `name`: a backslash before each of `\ * ? [ ]`, and before
/// a leading `<` (which would read as a raw id).
std::string escape_name(std::string_view name);
/// The entry for a raw id: `<%.12g>` of its float.
std::string raw_id_entry(uint32_t id);
/// The entry an id is picked as: its escaped manifest name, or the raw form without one.
std::string entry_for_id(uint32_t id, const Manifest& manifest);

/// An entry compiled once for matching many names: unescaped `*`, `?` and closed `[...]`
/// (`[!...]` or `[^...]` negated, `a-z` ranges) are wildcards, `\x` is x literally, an unclosed
/// `[` is a literal (as in Python's fnmatch). Case-sensitive and UTF-8 aware: `?` and classes
/// match one character, not one byte. Matching is O(pattern x name) whatever the pattern, so a
/// hostile entry cannot stall a resolve over a large manifest.
class Pattern {
public:
    explicit Pattern(std::string_view entry);
    bool has_wildcards() const { return m_wildcards; }
    bool matches(std::string_view name) const;

private:
    struct Token {
        enum Kind : uint8_t { Byte, AnyChar, Star, Class } kind;
        uint32_t value;  // the byte, or the index of the class
    };
    struct CharClass {
        bool negate = false;
        std::vector<std::pair<uint32_t, uint32_t>> ranges;  // code points, inclusive
        bool contains(uint32_t cp) const;
    };
    std::vector<Token> m_tokens;
    std::vector<CharClass> m_classes;
    bool m_wildcards = false;
};

/// True if the entry has an unescaped wildcard (`*`, `?` or a closed `[...]`).
bool has_wildcards(std::string_view entry);
/// The literal name of an entry without wildcards (escapes removed).
std::string unescape_entry(std::string_view entry);
/// If the entry is `<number>`, its id bits: the float's bits, or for `<0x` + 8 hex digits + `>`
/// those bits themselves (any bits, even those of no finite float). An entry that starts with an
/// unescaped `<` but is neither (`<zzz>`, `<>`, `<0.25`, `<0x5def>`, `<5def0d04>`) throws Error
/// naming the entry: it is a mistyped raw id, and hashing it as a name would silently select
/// nothing.
bool parse_raw_id_entry(std::string_view entry, uint32_t& id);
/// Pattern(pattern).matches(name), for one-off matches.
bool match_entry(std::string_view pattern, std::string_view name);

/// A list resolved against one layer: the sorted set of ids it selects.
class Selection {
public:
    Selection() = default;
    /// From id bits directly.
    explicit Selection(std::vector<uint32_t> ids);

    /// Resolve entries: raw ids as given; wildcard patterns against manifest names; plain names
    /// by the manifest's id when it has the name, else by hashing with `hash`. `unmatched` gets the
    /// entries that name nothing in the manifest: patterns that match no name (they select
    /// nothing) and, when the manifest is not empty, plain names it lacks (still hashed).
    /// Throws Error for a malformed raw id (parse_raw_id_entry).
    static Selection resolve(const std::vector<std::string>& entries, const Manifest& manifest,
                             HashKind hash = HashKind::Murmur3,
                             std::vector<std::string>* unmatched = nullptr);

    const std::vector<uint32_t>& ids() const { return m_ids; }
    bool contains(uint32_t id) const;
    bool empty() const { return m_ids.empty(); }
    size_t size() const { return m_ids.size(); }

private:
    std::vector<uint32_t> m_ids;  // sorted, unique
};

}  // namespace idmatte
