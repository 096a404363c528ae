// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file file_names.h
/// Manifest names as file names (one file per name, as a split decrypt writes). Unlike EXR
/// channel names, which Nuke needs in ASCII, a file name can hold any UTF-8: `равнина` stays
/// `равнина`. Only what a file name cannot hold, or would hide or misplace the file, is
/// replaced.

#include <string>
#include <vector>

namespace idmatte {

/// One file name per name, in order: UTF-8 kept; '/', '\', control characters, bytes that are
/// not UTF-8 and a leading '.' (hidden files, "..") each become '_'; "unnamed" for nothing;
/// longer than 200 bytes cut at a character boundary (file systems hold 255, and a pattern
/// adds to it). Unique among `names`: a repeat gets "_2", "_3", ...
std::vector<std::string> file_names(const std::vector<std::string>& names);

}  // namespace idmatte
