// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file manifest.h
/// A layer's manifest: the map from names to ids that lets a compositor show names instead of
/// bits. It is only a dictionary: extraction by name works without it (names are hashed).
/// A Manifest is immutable after construction and safe to share between threads.

#include <cstdint>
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

    Manifest() = default;
    /// From entries in any order; a name given twice keeps its first id.
    explicit Manifest(std::vector<Entry> entries);

    /// Parse manifest JSON (an object name -> "%08x"). Invalid JSON as Blender 3.x writes it
    /// (unescaped quotes and tabs in names) goes through a tolerant scanner that recovers the
    /// names. Everything recoverable is kept; what is not is described in `warnings`, each
    /// prefixed with `context`. Throws only when nothing at all can be read from the text.
    static Manifest parse(std::string_view json, std::string_view context,
                          std::vector<std::string>* warnings = nullptr);

    /// Read and parse a manifest file (a sidecar, or a user's override): `path` must be a
    /// regular file (a FIFO or a device would block or never end) of at most 1 GiB. Throws
    /// Error of kind Input naming `path` when it is missing, not a regular file, too large or
    /// unreadable; otherwise as parse(), with `path` as the context.
    static Manifest read_file(const std::string& path, std::vector<std::string>* warnings = nullptr);

    /// Serialize as a JSON object name -> "%08x", names sorted.
    std::string to_json() const;

    size_t size() const { return m_by_name.size(); }
    bool empty() const { return m_by_name.empty(); }
    /// All entries, sorted by name.
    const std::vector<Entry>& entries() const { return m_by_name; }
    /// The id stored for exactly this name, if any.
    std::optional<uint32_t> find_id(std::string_view name) const;
    /// The first name (in name order) that maps to `id`, or null.
    const std::string* find_name(uint32_t id) const;
    /// Groups of two or more names sharing one id (hash collisions), each sorted.
    std::vector<std::vector<std::string>> collisions() const;

    bool operator==(const Manifest& o) const { return m_by_name == o.m_by_name; }

private:
    std::vector<Entry> m_by_name;     // sorted by name, unique names
    std::vector<uint32_t> m_by_id;    // indices into m_by_name, sorted by (id, name)
};

}  // namespace idmatte
