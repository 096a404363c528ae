// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// One evaluation's memo: what is asked many times while a graph evaluates and cannot change
// meanwhile as far as that evaluation is concerned (fingerprints, file identities, open files).
#include <idmatte/file.h>
#include <idmatte/nodes/node.h>

#include <functional>
#include <map>
#include <mutex>
#include <string>

namespace idmatte::nodes {

class Evaluation {
public:
    /// The fingerprint of `node` in this evaluation: made by `make` the first time (not
    /// memoised when it throws).
    std::string fingerprint(const Node* node, const std::function<std::string()>& make);
    /// The identity of the file at `path` (FileIdentity's fingerprint), checked once in this
    /// evaluation. Throws Error when the file cannot be found.
    std::string identity(const std::string& path);
    /// The file at `path`, through the core's shared cache, opened once in this evaluation.
    FileRef file(const std::string& path);

private:
    std::mutex m_mutex;
    std::map<const Node*, std::string> m_fingerprints;
    std::map<std::string, std::string> m_identities;
    std::map<std::string, FileRef> m_files;
};

/// `ctx` in an evaluation: itself when it has one, else a copy with a new one.
Context in_evaluation(const Context& ctx);

}  // namespace idmatte::nodes
