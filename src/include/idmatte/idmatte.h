// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file idmatte.h
/// Everything idmatte offers, in stages resolved once:
///   File (headers, layers) -> Layer (channels, manifest) -> Selection (a list resolved to
///   sorted id bits) -> kernels that compare integers (matte, keyable, preview, pick).
/// Authoring makes layers in memory (merge, encrypt) and writes them (author.h).
/// Around them: validate (a layer against FORMAT.md) and the operations every front end
/// shares: the beauty, display colour, writing results and their headers, describing a file.
/// Errors are idmatte::Error, whose message names the file, layer or entry at fault.

#include <idmatte/author.h>
#include <idmatte/beauty.h>
#include <idmatte/color.h>
#include <idmatte/decrypt.h>
#include <idmatte/error.h>
#include <idmatte/file.h>
#include <idmatte/file_identity.h>
#include <idmatte/file_names.h>
#include <idmatte/hash.h>
#include <idmatte/info.h>
#include <idmatte/layer.h>
#include <idmatte/list_check.h>
#include <idmatte/manifest.h>
#include <idmatte/name_search.h>
#include <idmatte/name_tree.h>
#include <idmatte/matte.h>
#include <idmatte/matte_list.h>
#include <idmatte/metadata.h>
#include <idmatte/output.h>
#include <idmatte/picture.h>
#include <idmatte/pick.h>
#include <idmatte/rank_image.h>
#include <idmatte/sequence.h>
#include <idmatte/suggest.h>
#include <idmatte/validate.h>
#include <idmatte/version.h>
#include <idmatte/write.h>

namespace idmatte {
/// The version of the library the program runs with, "major.minor.patch"; IDMATTE_VERSION_STRING
/// (version.h) is the version of the headers it was compiled against.
const char* version();
}  // namespace idmatte
