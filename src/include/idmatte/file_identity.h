// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file file_identity.h
/// FileIdentity: what tells a file on disk from the one that was read before at the same path.
/// Layers keep the identity of the file they were read from; caches are keyed on it.

#include <cstdint>
#include <string>

namespace idmatte {

/// What makes a file on disk the same file: a file re-rendered at the same path gets a new
/// identity (a new inode when written through a temporary file and renamed, else a new size or
/// modification time), so nothing decoded from the old one is ever mixed with the new one.
struct FileIdentity {
    std::string path;
    uint64_t size = 0, inode = 0, device = 0;
    int64_t mtime_ns = 0, ctime_ns = 0;

    /// stat() `path` now. Throws Error (naming the path) when it cannot be.
    static FileIdentity of(const std::string& path);
    /// fstat() an open descriptor of `path`.
    static FileIdentity of_descriptor(int fd, const std::string& path);
    bool operator==(const FileIdentity& o) const
    {
        return path == o.path && size == o.size && inode == o.inode && device == o.device
               && mtime_ns == o.mtime_ns && ctime_ns == o.ctime_ns;
    }
    bool operator!=(const FileIdentity& o) const { return !(*this == o); }
    /// All fields as one string, a cache key.
    std::string fingerprint() const;
};

}  // namespace idmatte
