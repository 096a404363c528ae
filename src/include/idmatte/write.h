// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file write.h
/// Writing idmatte's results, once for every front end (the CLI, Python, the nodes): a matte,
/// a colour image made from a layer, a premultiplied beauty, a decrypt (every name's matte, as
/// channels of one EXR or one file per name). Each gets the same header whoever writes it
/// (metadata.h), goes through the atomic, reproducible write_image (output.h), and takes the
/// layout its format needs: EXR keeps the data and display windows and float pixels; PNG, TIFF
/// and JPEG show the display window (black outside the data) and colour images go through the
/// display transform (color.h) because those files hold display colour. Errors are
/// idmatte::Error naming the output path.

#include <idmatte/decrypt.h>
#include <idmatte/layer.h>
#include <idmatte/output.h>

#include <OpenImageIO/imagebuf.h>

#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

/// How a result is written: write_image's options (type UNKNOWN picks the format's default:
/// float for EXR, uint16 for PNG and TIFF, uint8 for the rest) plus what only results need.
struct OutputOptions : WriteImageOptions {
    OutputOptions() = default;
    OutputOptions(const WriteImageOptions& base) : WriteImageOptions(base) {}
    /// Colour images written with an integer type (display-referred files): "" the config's
    /// default display and view, "none" no transform, anything else an OCIO colour space that
    /// scene-linear colour is converted to. Float and half files always hold scene-linear.
    std::string colorspace;
    /// Declare the source layer in the output too (set_cryptomatte_metadata(attributes,
    /// layer)), so that the output is itself a Cryptomatte file of that layer.
    bool keep_metadata = false;
    /// No clobbering: when set, an output file that exists already is left alone (not written)
    /// and its path is added here.
    std::vector<std::string>* kept = nullptr;
    /// The writers of a layer's results (write_matte, write_colour, write_keyable,
    /// write_premultiplied, write_decrypt) add the layer's own file to `protect`: true lets
    /// them replace it (an explicit request, by this name).
    bool overwrite_input = false;
    int nthreads = 0;
};

/// Write `image` to `path` in the layout and type its format needs, colour through the display
/// transform when the file is display-referred, with `options.attributes` in the header, after
/// check_output(path, role, options) (so data is never written with a lossy EXR compression,
/// nor over a file of `options.protect`).
/// Returns false when `options.kept` is set and `path` exists (left alone, added to kept).
bool write_output(const OIIO::ImageBuf& image, ImageRole role, const std::string& path,
                  const OutputOptions& options = {});

/// Write a matte (one channel) made from `layer` with the list `list_text`: the matte header
/// (set_matte_metadata) and `options.attributes` (which win over it). Data: no transform.
/// These three return write_output's answer.
bool write_matte(const OIIO::ImageBuf& matte, const Layer& layer, std::string_view list_text,
                 const std::string& path, const OutputOptions& options = {});

/// Write a colour image made from `layer` (preview): set_output_metadata(layer).
bool write_colour(const OIIO::ImageBuf& image, const Layer& layer, const std::string& path,
                  const OutputOptions& options = {});

/// Write a colour image of no single layer (a node graph's output, whoever runs the graph):
/// set_output_metadata without a layer, then write_output as premultiplied colour when the
/// image has an alpha channel (the nodes keep the beauty's premultiplication), else as colour.
/// Returns write_output's answer.
bool write_unlayered_colour(const OIIO::ImageBuf& image, const std::string& path,
                            const OutputOptions& options = {});

/// Write a keyable image of `layer` (keyable()): as write_colour, but as ImageRole::Ids, since
/// its B channel holds id bits: only a float, losslessly compressed EXR.
bool write_keyable(const OIIO::ImageBuf& image, const Layer& layer, const std::string& path,
                   const OutputOptions& options = {});

/// Write the beauty premultiplied by the matte of `list_text` (beauty.h premultiply): the matte
/// header plus `idmatte/image` = "premult"; premultiplied colour.
bool write_premultiplied(const OIIO::ImageBuf& rgba, const Layer& layer,
                         std::string_view list_text, const std::string& path,
                         const OutputOptions& options = {});

/// The file of one name of a split decrypt: `{name}` in `pattern` replaced by `safe` (a
/// file_names() name), else ".<safe>" inserted before the extension ("a.exr" -> "a.<safe>.exr").
std::string split_path(const std::string& pattern, const std::string& safe);

/// Write a decrypt of `layer` (decrypt.h: `mattes` over `region`, display window `display`).
/// One EXR (split false): one float channel per name, named channel_names() of the names (file_names.h), with
/// `idmatte/channel_names` (JSON channel -> name) and `idmatte/manifest` (Manifest::to_json of
/// the decrypted names, byte for byte) in the header. Split: one matte file per name at
/// split_path(path, file name) (file_names.h: UTF-8 kept), each with the matte header of the entry selecting exactly that
/// name (escape_name). Returns the paths written, in name order (without those kept).
std::vector<std::string> write_decrypt(const std::vector<SparseMatte>& mattes, OIIO::ROI region,
                                       OIIO::ROI display, const Layer& layer,
                                       const std::string& path, bool split,
                                       const OutputOptions& options = {});

}  // namespace idmatte
