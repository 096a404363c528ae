// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Contexts and the per-evaluation memo.
#include "evaluation_pvt.h"
#include "source_io_pvt.h"

namespace idmatte::nodes {

Context Context::with_roi(OIIO::ROI region) const
{
    Context out = *this;
    out.roi = region;
    return out;
}

Context in_evaluation(const Context& ctx)
{
    if (ctx.evaluation)
        return ctx;
    Context out = ctx;
    out.evaluation = std::make_shared<Evaluation>();
    return out;
}

std::string Evaluation::fingerprint(const Node* node, const std::function<std::string()>& make)
{
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        auto it = m_fingerprints.find(node);
        if (it != m_fingerprints.end())
            return it->second;
    }
    std::string fp = make();  // unlocked: it asks the inputs, which come back here
    std::lock_guard<std::mutex> lock(m_mutex);
    return m_fingerprints.emplace(node, std::move(fp)).first->second;
}

std::string Evaluation::identity(const std::string& path)
{
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        auto it = m_identities.find(path);
        if (it != m_identities.end())
            return it->second;
    }
    std::string id = file_identity(path);
    std::lock_guard<std::mutex> lock(m_mutex);
    return m_identities.emplace(path, std::move(id)).first->second;
}

FileRef Evaluation::file(const std::string& path)
{
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        auto it = m_files.find(path);
        if (it != m_files.end())
            return it->second;
    }
    FileRef f = open_source_file(path);
    std::lock_guard<std::mutex> lock(m_mutex);
    return m_files.emplace(path, std::move(f)).first->second;
}

}  // namespace idmatte::nodes
