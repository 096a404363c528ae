// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Writing results: the layout and type a format needs, the display transform of colour, the
// header of each kind of result, decrypts as one file or many.
#include "output_pvt.h"

#include <idmatte/error.h>
#include <idmatte/file_names.h>
#include <idmatte/manifest.h>
#include <idmatte/matte_list.h>
#include <idmatte/metadata.h>
#include <idmatte/picture.h>
#include <idmatte/write.h>

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <nlohmann/json.hpp>

#include <cctype>
#include <filesystem>
#include <map>
#include <set>

namespace fs = std::filesystem;

namespace idmatte {

namespace {

OIIO::TypeDesc default_type(const std::string& format)
{
    if (format == "openexr")
        return OIIO::TypeDesc::FLOAT;
    if (format == "png" || format == "tiff")
        return OIIO::TypeDesc::UINT16;
    return OIIO::TypeDesc::UINT8;
}

// The header of a result of `layer`: the kind's own attributes, then the layer's declaration
// when asked, then the caller's attributes (which win). The layer's file is protected unless
// the caller asked otherwise.
OutputOptions with_header(const OutputOptions& options, const Layer& layer,
                          const OIIO::ParamValueList& own)
{
    OutputOptions out = options;
    if (!options.overwrite_input)
        out.protect.push_back(layer.file_path());
    OIIO::ParamValueList a = own;
    if (options.keep_metadata)
        set_cryptomatte_metadata(a, layer);
    for (const OIIO::ParamValue& p : options.attributes)
        a.add_or_replace(p, false);
    out.attributes = std::move(a);
    return out;
}

OIIO::ParamValueList matte_header(const Layer& layer, std::string_view list_text)
{
    OIIO::ParamValueList a;
    set_matte_metadata(a, layer, list_text);
    return a;
}

OIIO::ParamValueList output_header(const Layer& layer)
{
    OIIO::ParamValueList a;
    set_output_metadata(a, &layer);
    return a;
}

}  // namespace

bool write_output(const OIIO::ImageBuf& image, ImageRole role, const std::string& path,
                  const OutputOptions& options)
{
    std::error_code ec;
    if (options.kept && fs::exists(path, ec)) {
        options.kept->push_back(path);
        return false;
    }
    check_output(path, role, options);  // before any work
    const std::string format = output_format(path);
    WriteImageOptions write = options;
    if (write.type == OIIO::TypeDesc::UNKNOWN)
        write.type = default_type(format);
    if (format == "openexr") {
        pvt::write_checked_image(image, path, write);
        return true;
    }
    // Formats without a data window hold the picture the viewer shows too (picture.h).
    OIIO::ImageBuf shown;
    try {
        shown = display_picture(image, role, write.type, options.colorspace, options.nthreads);
    } catch (const Error& e) {
        throw Error(ErrorKind::Output, path, e.what());
    }
    pvt::write_checked_image(shown, path, write);
    return true;
}

bool write_matte(const OIIO::ImageBuf& matte, const Layer& layer, std::string_view list_text,
                 const std::string& path, const OutputOptions& options)
{
    return write_output(matte, ImageRole::Data, path,
                 with_header(options, layer, matte_header(layer, list_text)));
}

bool write_colour(const OIIO::ImageBuf& image, const Layer& layer, const std::string& path,
                  const OutputOptions& options)
{
    return write_output(image, ImageRole::Colour, path, with_header(options, layer, output_header(layer)));
}

bool write_unlayered_colour(const OIIO::ImageBuf& image, const std::string& path,
                            const OutputOptions& options)
{
    OutputOptions with = options;
    OIIO::ParamValueList header;
    set_output_metadata(header, nullptr);
    for (const OIIO::ParamValue& p : options.attributes)  // the caller's attributes win
        header.add_or_replace(p, false);
    with.attributes = std::move(header);
    const ImageRole role = image.spec().alpha_channel >= 0 ? ImageRole::PremultipliedColour
                                                           : ImageRole::Colour;
    return write_output(image, role, path, with);
}

bool write_keyable(const OIIO::ImageBuf& image, const Layer& layer, const std::string& path,
                   const OutputOptions& options)
{
    return write_output(image, ImageRole::Ids, path, with_header(options, layer, output_header(layer)));
}

bool write_premultiplied(const OIIO::ImageBuf& rgba, const Layer& layer,
                         std::string_view list_text, const std::string& path,
                         const OutputOptions& options)
{
    OIIO::ParamValueList a = matte_header(layer, list_text);
    a.attribute("idmatte/image", "premult");
    return write_output(rgba, ImageRole::PremultipliedColour, path, with_header(options, layer, a));
}

std::string split_path(const std::string& pattern, const std::string& safe)
{
    const size_t token = pattern.find("{name}");
    if (token != std::string::npos)
        return pattern.substr(0, token) + safe + pattern.substr(token + 6);
    const fs::path p(pattern);
    return (p.parent_path() / (p.stem().string() + "." + safe + p.extension().string())).string();
}

std::vector<std::string> write_decrypt(const std::vector<SparseMatte>& mattes, OIIO::ROI region,
                                       OIIO::ROI display, const Layer& layer,
                                       const std::string& path, bool split,
                                       const OutputOptions& options)
{
    std::vector<std::string> names;
    for (const SparseMatte& m : mattes)
        names.push_back(m.name);
    if (split) {
        // One matte file per name, each with the entry that selects exactly that name. File
        // names keep UTF-8 names (file_names.h); only channel names need Nuke's ASCII.
        const std::vector<std::string> files = file_names(names);
        std::vector<std::string> written;
        for (size_t i = 0; i < mattes.size(); ++i) {
            const std::string out = split_path(path, files[i]);
            if (write_matte(expand(mattes[i], region, display), layer,
                            format_list({ escape_name(mattes[i].name) }), out, options))
                written.push_back(out);
        }
        return written;
    }

    if (output_format(path) != "openexr")
        throw Error(ErrorKind::Usage, path, "a decrypt holds one channel per name: write it as .exr, or one file "
                          "per name (split)");
    std::error_code ec;
    if (options.kept && fs::exists(path, ec)) {  // before assembling the whole image
        options.kept->push_back(path);
        return {};
    }
    std::vector<Manifest::Entry> entries;
    for (const SparseMatte& m : mattes)
        entries.push_back({ m.name, m.id });
    const OIIO::ImageBuf all = decrypt_image(mattes, region, display, path);
    OIIO::ParamValueList a = output_header(layer);
    a.attribute("idmatte/channel_names", all.spec().get_string_attribute("idmatte/channel_names"));
    a.attribute("idmatte/manifest", Manifest(std::move(entries)).to_json());
    write_output(all, ImageRole::Data, path, with_header(options, layer, a));
    return { path };
}

}  // namespace idmatte
