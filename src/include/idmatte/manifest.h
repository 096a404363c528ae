// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file manifest.h
/// A layer's manifest: the map from names to ids that lets a compositor show names instead of
/// bits. It is only a dictionary: extraction by name works without it (names are hashed).
/// A Manifest is immutable after construction and safe to share between threads.
///
/// Production scenes list hundreds of thousands of names, and most uses need a few of them. So
/// a manifest parsed from plain JSON (every name printable ASCII without escapes, every value 8
/// hex digits: what renderers write) keeps its text, a flat list of (name, id) in text order and
/// a hash table of it, built in one pass: size(), find_id(), for_each() and collisions() need
/// nothing more. The sorted entries (entries(), find_name(), to_json()) are built on first use,
/// once, whatever the thread. Any other text is parsed eagerly. Both give the same answers.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

class Manifest {
public:
    struct Entry {
        std::string name;
        uint32_t id = 0;  ///< id bits, exponent fix applied
        bool operator==(const Entry& o) const { return name == o.name && id == o.id; }
    };

    Manifest();
    /// From entries in any order; a name given twice keeps its first id.
    explicit Manifest(std::vector<Entry> entries);

    /// Parse manifest JSON (an object name -> "%08x"). Invalid JSON as Blender 3.x writes it
    /// (unescaped quotes and tabs in names) goes through a tolerant scanner that recovers the
    /// names. Everything recoverable is kept; what is not is described in `warnings`, each
    /// prefixed with `context`. Throws only when nothing at all can be read from the text.
    static Manifest parse(std::string_view json, std::string_view context,
                          std::vector<std::string>* warnings = nullptr);
    /// The same, keeping `json` itself (not a copy) when the manifest is plain.
    static Manifest parse(std::shared_ptr<const std::string> json, std::string_view context,
                          std::vector<std::string>* warnings = nullptr);

    /// Read and parse a manifest file (a sidecar, or a user's override): `path` must be a
    /// regular file (a FIFO or a device would block or never end) of at most 1 GiB. Throws
    /// Error of kind Input naming `path` when it is missing, not a regular file, too large or
    /// unreadable; otherwise as parse(), with `path` as the context.
    static Manifest read_file(const std::string& path, std::vector<std::string>* warnings = nullptr);

    /// Serialize as a JSON object name -> "%08x", names sorted.
    std::string to_json() const;

    /// Number of distinct names.
    size_t size() const;
    bool empty() const;
    /// All entries, sorted by name.
    const std::vector<Entry>& entries() const;
    /// The id stored for exactly this name, if any (its first occurrence in the text).
    std::optional<uint32_t> find_id(std::string_view name) const;
    /// Call `visit(name, id)` for each distinct name, in no promised order (a plain manifest:
    /// text order, without sorting). What a wildcard matches with.
    void for_each(const std::function<void(std::string_view name, uint32_t id)>& visit) const;
    /// The first name (in name order) that maps to `id`, or null.
    const std::string* find_name(uint32_t id) const;
    /// Groups of two or more names sharing one id (hash collisions), each sorted.
    std::vector<std::vector<std::string>> collisions() const;

    bool operator==(const Manifest& o) const { return entries() == o.entries(); }

private:
    struct Sorted;
    /// One name of a plain manifest: where it is in the JSON, and its id.
    struct PlainEntry {
        uint64_t offset = 0;
        uint32_t length = 0;
        uint32_t id = 0;
    };
    static std::optional<Manifest> parse_plain(const std::shared_ptr<const std::string>& json,
                                               std::string_view context,
                                               std::vector<std::string>* warnings);
    struct Plain;
    const PlainEntry* find_plain(std::string_view name) const;
    const Sorted& sorted() const;

    // A plain manifest's JSON and index (shared by copies: immutable), else null.
    std::shared_ptr<const Plain> m_plain;
    std::shared_ptr<Sorted> m_sorted;  // always set; built lazily from m_plain
};

}  // namespace idmatte
