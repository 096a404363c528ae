// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// CryptoSource: a file's beauty and one crypto layer, through the core's shared cache, for the
// context's frame.
#include <idmatte/error.h>
#include <idmatte/nodes/crypto.h>

#include "evaluation_pvt.h"
#include "node_pvt.h"
#include "source_io_pvt.h"

namespace idmatte::nodes {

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

std::string CryptoSource::resolved_path(int frame) const
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    const std::string text = string_param("file");
    if (text.empty())
        throw Error(ErrorKind::Usage, context(), "parameter 'file' is empty");
    return resolve_source_path(text, m_base_dir, frame);
}

std::string CryptoSource::manifest_path(int frame) const
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    const std::string manifest = string_param("manifest");
    return manifest.empty() ? manifest : resolve_source_path(manifest, m_base_dir, frame);
}

std::string CryptoSource::identity(const Context& ctx) const
{
    // The resolved path is in the file's identity: two frames are two results.
    std::string id = ctx.evaluation->identity(resolved_path(ctx.frame));
    if (const std::string manifest = manifest_path(ctx.frame); !manifest.empty())
        id += "\n" + ctx.evaluation->identity(manifest);
    return id;
}

FileRef CryptoSource::file(const Context& ctx) const
{
    const Context c = in_evaluation(ctx);
    return c.evaluation->file(resolved_path(c.frame));
}

CryptoLayer CryptoSource::crypto_layer(const Context& ctx) const
{
    // Read by properties as well as by compute(): the node names itself in every failure.
    try {
        return open_crypto_layer(in_evaluation(ctx));
    } catch (const Error& e) {
        throw Error(e.kind(), {}, named(context(), e.what()));
    }
}

CryptoLayer CryptoSource::open_crypto_layer(const Context& ctx) const
{
    CryptoLayer out;
    out.layer = file(ctx)->layer(string_param("layer"));
    const std::string path = manifest_path(ctx.frame);
    if (path.empty()) {
        // Aliasing pointer: the manifest lives as long as its layer.
        out.manifest = std::shared_ptr<const Manifest>(out.layer, &out.layer->manifest());
        return out;
    }
    const std::string key = ctx.evaluation->identity(path);
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    if (!m_manifest_override || key != m_manifest_key) {
        m_manifest_override = std::make_shared<const Manifest>(Manifest::read_file(path));
        m_manifest_key = key;
    }
    out.manifest = m_manifest_override;
    return out;
}

OIIO::ImageBuf CryptoSource::compute(const Context& ctx)
{
    const CryptoLayer cl = crypto_layer(ctx);  // the layer must exist, even for the beauty
    return read_source_beauty(*file(ctx), *cl.layer, ctx.roi, ctx.nthreads);
}

Layout CryptoSource::compute_layout(const Context& ctx) const
{
    const CryptoLayer cl = crypto_layer(ctx);
    return source_beauty_layout(*file(ctx), *cl.layer, ctx.roi);
}

}  // namespace idmatte::nodes
