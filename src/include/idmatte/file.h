// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file file.h
/// The first stage: a File, the headers of every subimage and the layers they declare
/// (layer.h). Opening reads headers only. A File is immutable and safe to share between
/// threads. Errors are idmatte::Error naming the file.

#include <idmatte/file_identity.h>
#include <idmatte/layer.h>

#include <OpenImageIO/imageio.h>

#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

class File;
using FileRef = std::shared_ptr<const File>;

class File {
public:
    /// Read the headers of every subimage of `path` and discover its layers.
    /// Throws Error when the file cannot be opened or has no crypto layer metadata.
    static FileRef open(const std::string& path);

    const std::string& path() const { return m_path; }
    /// The file's identity when its headers were read (its layers decode only that file).
    const FileIdentity& identity() const { return m_identity; }
    const std::vector<OIIO::ImageSpec>& specs() const { return m_specs; }
    const std::vector<LayerRef>& layers() const { return m_layers; }
    std::vector<std::string> layer_names() const;
    /// Exact name, or an unambiguous suffix after a '.' ("CryptoObject" finds
    /// "ViewLayer.CryptoObject"); empty finds the only layer. Null when none or ambiguous.
    LayerRef find_layer(std::string_view name) const;
    /// Like find_layer, but throws an Error that lists the layers there are.
    LayerRef layer(std::string_view name) const;
    /// Problems found in the headers (layers declared without channels, ...).
    const std::vector<std::string>& warnings() const { return m_warnings; }

private:
    File() = default;
    std::string m_path;
    FileIdentity m_identity;
    std::vector<OIIO::ImageSpec> m_specs;
    std::vector<LayerRef> m_layers;
    std::vector<std::string> m_warnings;
};

}  // namespace idmatte
