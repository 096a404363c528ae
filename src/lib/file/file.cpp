// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// File: a file's headers, read once with its identity, and layer lookup by name (the header
// interpretation itself is discovery.cpp, shared with layers from memory).
#include "discovery_pvt.h"
#include "exr_input_pvt.h"

#include <idmatte/error.h>
#include <idmatte/file.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/strutil.h>

#include <unistd.h>


namespace idmatte {

using pvt::in_quotes;
using pvt::open_exr;

// --------------------------------------------------------------------------------------------
// File

FileRef File::open(const std::string& path)
{
    if (!OIIO::Filesystem::exists(path))
        throw Error(ErrorKind::Input, path, "no such file");
    if (OIIO::Filesystem::is_directory(path))
        throw Error(ErrorKind::Input, path, "is a directory, not an image");
    std::shared_ptr<File> file(new File);
    file->m_path = path;
    // The identity is taken before and after the headers are read: when they differ, the file
    // was being replaced meanwhile and the headers may belong to either version, so read again.
    // The manifests are read by the header walk, in one read each, and hidden from OIIO's reader
    // (exr_input_pvt.h says why).
    pvt::ExrHeaderScan scan;
    for (int attempt = 0;; ++attempt) {
        file->m_identity = FileIdentity::of(path);
        file->m_specs.clear();
        file->m_warnings.clear();
        scan = pvt::scan_exr_headers(path, true);
        std::string err;
        auto in = open_exr(path, scan, err);
        if (!in)
            throw Error(::access(path.c_str(), R_OK) == 0 ? ErrorKind::Format : ErrorKind::Input, path, "cannot open: "
                                  + (err.empty() ? std::string("not an OpenEXR file") : err));
        for (int s = 0; in->seek_subimage(s, 0); ++s)
            file->m_specs.push_back(in->spec());
        in->geterror();  // seeking past the last subimage sets an error we expect
        if (file->m_specs.empty())
            throw Error(ErrorKind::Format, path, "cannot read the header");
        in.close();  // before the offset tables are read: one header in memory at a time
        if (std::string cut = pvt::truncation_problem(path, scan.table); !cut.empty())
            file->m_warnings.push_back(path + ": " + cut);
        if (FileIdentity::of(path) == file->m_identity)
            break;
        if (attempt == 2)
            throw Error(ErrorKind::Input, path, "keeps changing while its headers are read; try again");
    }

    file->m_layers = pvt::discover_layers(path, file->m_specs, file->m_identity, file->m_warnings,
                                           std::move(scan.manifests));
    return file;
}

std::vector<std::string> File::layer_names() const
{
    std::vector<std::string> names;
    for (const LayerRef& l : m_layers)
        names.push_back(l->name());
    return names;
}

LayerRef File::find_layer(std::string_view name) const
{
    auto found = pvt::matching_layers(m_layers, name);
    return found.size() == 1 ? found.front() : nullptr;
}

LayerRef File::layer(std::string_view name) const
{
    return pvt::find_one_layer(m_layers, name, m_path);
}

}  // namespace idmatte
