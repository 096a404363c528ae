// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// CryptoSource: a file's beauty and one crypto layer, through the core's shared cache.
#include <idmatte/error.h>
#include <idmatte/nodes/crypto.h>

#include "node_pvt.h"
#include "source_io_pvt.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebufalgo.h>

#include <filesystem>

namespace idmatte::nodes {

namespace fs = std::filesystem;

CryptoSource::CryptoSource(std::string name)
    : CryptoNode(std::move(name), {},
                 {
                     { "file", "", "the EXR (relative to the graph's folder; #### for frames)" },
                     { "layer", "", "the crypto layer: a name or unambiguous suffix" },
                     { "manifest", "", "a sidecar JSON manifest overriding the file's" },
                 })
{
}

void CryptoSource::set_base_dir(std::string dir)
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    m_base_dir = std::move(dir);
}

void CryptoSource::set_frame(int frame)
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    m_frame = frame;
}

std::string CryptoSource::resolved_path() const
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    const std::string text = string_param("file");
    if (text.empty())
        throw Error(ErrorKind::Usage, context(), "parameter 'file' is empty");
    return resolve_source_path(text, m_base_dir, m_frame);
}

std::string CryptoSource::identity() const
{
    std::string id = file_identity(resolved_path()) + "\n" + std::to_string(m_frame);
    const std::string manifest = string_param("manifest");
    if (!manifest.empty())
        id += "\n" + file_identity(resolve_source_path(manifest, m_base_dir, m_frame));
    return id;
}

FileRef CryptoSource::file() const
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    const std::string path = resolved_path();
    const std::string id = file_identity(path);
    if (!m_file || id != m_file_identity) {
        m_file = open_source_file(path);
        m_file_identity = id;
    }
    return m_file;
}

CryptoLayer CryptoSource::crypto_layer() const
{
    // Read by properties as well as by compute(): the node names itself in every failure.
    try {
        return open_crypto_layer();
    } catch (const Error& e) {
        throw Error(e.kind(), {}, named(context(), e.what()));
    }
}

CryptoLayer CryptoSource::open_crypto_layer() const
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    CryptoLayer out;
    out.layer = file()->layer(string_param("layer"));
    const std::string manifest = string_param("manifest");
    if (manifest.empty()) {
        // Aliasing pointer: the manifest lives as long as its layer.
        out.manifest = std::shared_ptr<const Manifest>(out.layer, &out.layer->manifest());
        return out;
    }
    const std::string path = resolve_source_path(manifest, m_base_dir, m_frame);
    const std::string key = file_identity(path);
    if (!m_manifest_override || key != m_manifest_key) {
        m_manifest_override = std::make_shared<const Manifest>(Manifest::read_file(path));
        m_manifest_key = key;
    }
    out.manifest = m_manifest_override;
    return out;
}

OIIO::ImageBuf CryptoSource::compute(OIIO::ROI roi, int nthreads)
{
    const CryptoLayer cl = crypto_layer();  // the layer must exist, even for the beauty
    return read_source_beauty(*file(), *cl.layer, roi, nthreads);
}

}  // namespace idmatte::nodes
