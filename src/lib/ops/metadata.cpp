// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The header attributes of idmatte's outputs and the one Cryptomatte metadata writer.
#include <idmatte/layer.h>
#include <idmatte/idmatte.h>
#include <idmatte/manifest.h>
#include <idmatte/metadata.h>

#include <string>

namespace idmatte {

namespace {

OIIO::string_view view(std::string_view s) { return OIIO::string_view(s.data(), s.size()); }

// name, hash and conversion; the manifest (or its sidecar) is the caller's.
std::string declare_layer(OIIO::ParamValueList& attributes, std::string_view layer_name,
                          HashKind hash)
{
    const std::string prefix = "cryptomatte/" + layer_key(layer_name) + "/";
    attributes.attribute(prefix + "name", view(layer_name));
    attributes.attribute(prefix + "hash", hash_kind_name(hash));
    // The only conversion FORMAT.md defines (ids are float32 bit patterns of uint32 hashes).
    attributes.attribute(prefix + "conversion", "uint32_to_float32");
    return prefix;
}

}  // namespace

void set_output_metadata(OIIO::ParamValueList& attributes, const Layer* layer)
{
    attributes.attribute("Software", std::string("idmatte ") + version());
    if (layer) {
        attributes.attribute("idmatte/layer", layer->name());
        attributes.attribute("idmatte/source", layer->file_path());
    }
}

void set_matte_metadata(OIIO::ParamValueList& attributes, const Layer& layer,
                        std::string_view list_text)
{
    set_output_metadata(attributes, &layer);
    attributes.attribute("idmatte/matte_list", view(list_text));
}

void set_cryptomatte_metadata(OIIO::ParamValueList& attributes, std::string_view layer_name,
                              HashKind hash, const Manifest& manifest, std::string_view sidecar)
{
    const std::string prefix = declare_layer(attributes, layer_name, hash);
    if (!sidecar.empty())
        attributes.attribute(prefix + "manif_file", view(sidecar));
    else
        attributes.attribute(prefix + "manifest", manifest.to_json());
}

void set_cryptomatte_metadata(OIIO::ParamValueList& attributes, const Layer& layer)
{
    if (layer.manifest_source() == ManifestSource::None || layer.manifest().empty()) {
        declare_layer(attributes, layer.name(), layer.hash());
        return;
    }
    set_cryptomatte_metadata(attributes, layer.name(), layer.hash(), layer.manifest());
}

}  // namespace idmatte
