// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file file_names.h
/// Manifest names as file names (one file per name, as a split decrypt writes) and as EXR
/// channel names (one channel per name, as a decrypt image holds). A file name can hold any
/// UTF-8: `равнина` stays `равнина`; only what a file name cannot hold, or would hide or
/// misplace the file, is replaced. Channel names are ASCII, because Nuke needs them so.

#include <cstdint>
#include <string>
#include <vector>

namespace idmatte {

/// One file name per name, in order: UTF-8 kept; '/', '\', control characters, bytes that are
/// not UTF-8 and a leading '.' (hidden files, "..") each become '_'; trailing spaces and dots
/// are dropped (Windows drops them too); "unnamed" for nothing;
/// longer than 200 bytes cut at a character boundary (file systems hold 255, and a pattern
/// adds to it). Unique among `names`: a repeat gets "_2", "_3", ...
std::vector<std::string> file_names(const std::vector<std::string>& names);

/// One EXR channel name per name, in order: [A-Za-z0-9_-] kept, every other byte '_', "_"
/// before a leading digit or '-'; a name without an ASCII letter (`равнина`, `12`, or nothing)
/// is "id_" and the hex of its id, `ids[i]` (hash.h id_hex). Unique among `names` as above.
/// Throws Error when `ids` and `names` differ in size.
std::vector<std::string> channel_names(const std::vector<std::string>& names,
                                       const std::vector<uint32_t>& ids);

}  // namespace idmatte
