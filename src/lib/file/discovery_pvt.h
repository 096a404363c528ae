// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Header interpretation, shared by File::open (specs of a file's parts) and Layer::from_imagebuf
// (the spec of a buffer in memory): the cryptomatte/<key>/* metadata, the rank channels it
// declares, and looking a layer up by name. One set of rules, whatever the pixels come from.

#include "exr_input_pvt.h"

#include <idmatte/layer.h>

#include <string>
#include <string_view>
#include <vector>

namespace idmatte::pvt {

/// The layers `specs` declare (spec i is subimage i), sorted by name; a layer whose metadata is
/// repeated in several parts is kept once, in the part that holds its channels. `path` names
/// the source in messages and is the folder sidecars are looked for in. Problems go to
/// `warnings`. `bulk` are attributes read from the file past OIIO (the manifests), taken as if
/// they were in their part's spec. Throws Error when no layer is declared.
std::vector<LayerRef> discover_layers(const std::string& path,
                                      const std::vector<OIIO::ImageSpec>& specs,
                                      const FileIdentity& identity,
                                      std::vector<std::string>& warnings,
                                      std::vector<BulkString> bulk = {});

/// Layers matching `name`: exactly, else those whose name ends in "." + name; all when empty.
std::vector<LayerRef> matching_layers(const std::vector<LayerRef>& layers, std::string_view name);

/// The one layer `name` finds, else an Error naming `context` and listing the layers there are.
LayerRef find_one_layer(const std::vector<LayerRef>& layers, std::string_view name,
                        const std::string& context);

}  // namespace idmatte::pvt
