// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file metadata.h
/// The header attributes idmatte writes, once for every writer (the CLI, Python, the nodes and
/// the sampler): what made an output, the list a matte was made from, and the Cryptomatte
/// declaration of a layer (FORMAT.md: `cryptomatte/<key>/name`, `hash`, `conversion` and
/// `manifest` or `manif_file`).

#include <idmatte/hash.h>

#include <OpenImageIO/paramlist.h>

#include <string_view>

namespace idmatte {

class Layer;
class Manifest;

/// The header of every idmatte output made from a layer: `Software` ("idmatte <version>") and,
/// when `layer` is given, `idmatte/layer` (its name) and `idmatte/source` (its file's path).
void set_output_metadata(OIIO::ParamValueList& attributes, const Layer* layer);

/// The header of a matte: set_output_metadata plus `idmatte/matte_list`, the list text it was
/// made from (format_list of the entries), so the file says how to make it again.
void set_matte_metadata(OIIO::ParamValueList& attributes, const Layer& layer,
                        std::string_view list_text);

/// Declare a Cryptomatte layer: `cryptomatte/<key>/name`, `/hash`, `/conversion`
/// ("uint32_to_float32") and either `/manifest` (the manifest's JSON, Manifest::to_json, byte
/// for byte) or, when `sidecar` is given, `/manif_file` naming that sidecar instead. The key is
/// layer_key(layer_name), as writers derive it.
void set_cryptomatte_metadata(OIIO::ParamValueList& attributes, std::string_view layer_name,
                              HashKind hash, const Manifest& manifest,
                              std::string_view sidecar = {});

/// Declare `layer` again in another file's header (an output that keeps the input's metadata):
/// its name and hash, and its manifest inline, because a sidecar's relative path would not
/// resolve next to the output. A layer without a manifest gets none.
void set_cryptomatte_metadata(OIIO::ParamValueList& attributes, const Layer& layer);

}  // namespace idmatte
