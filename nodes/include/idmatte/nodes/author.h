// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file author.h
/// The authoring nodes: CryptoMerge (two crypto layers merged, the core's merge_layers) and
/// Encrypt (a matte added as a new named id, the core's encrypt). Both are CryptoNodes, so a
/// Keyer, Keyable, Preview or Decrypt downstream works on the layer they make, and a graph
/// whose output is one of them writes that layer with its beauty (`idmatte --graph -o`).
/// Shared rules as in node.h, and:
/// - The layer is made whole (whatever ctx.roi asks; as a CryptoSource's layer is the file's
///   whole layer), once per fingerprint: the last few fingerprints' layers (frames) are kept by
///   the node, and two threads asking for the same one wait for one computation.
/// - The node's image is its beauty over ctx.roi: A over B (or A + B for `plus`) for a merge,
///   the source's image for Encrypt. Evaluating it makes the layer too, so a bad list, a
///   name collision or different windows are reported on the image.
/// - Errors name the node: an unconnected input, a bad mode or depth, a name collision are of
///   kind Usage; inputs that cannot be combined (display windows, hashes) of kind Input.

#include <idmatte/nodes/crypto.h>

#include <future>
#include <list>
#include <mutex>

namespace idmatte::nodes {

/// A CryptoNode that makes its crypto layer (rather than reading one): the layer is computed
/// by make_layer() once per fingerprint and shared.
class AuthoringNode : public CryptoNode {
public:
    /// The layer make_layer() gives for ctx (computed once per fingerprint), with its own
    /// manifest. Throws Error naming the node.
    CryptoLayer crypto_layer(const Context& ctx = {}) const final;

protected:
    using CryptoNode::CryptoNode;
    /// Make the layer for ctx (ctx.roi is undefined: the whole layer). May throw.
    virtual LayerRef make_layer(const Context& ctx) const = 0;

private:
    // The layers of the last few fingerprints, most recent first; a future so that a second
    // thread waits for the first one's computation instead of repeating it.
    mutable std::mutex m_layers_mutex;
    mutable std::list<std::pair<std::string, std::shared_future<LayerRef>>> m_layers;
};

/// Two crypto layers merged per pixel (the core's merge_layers): inputs `a` (the foreground)
/// and `b` (the background), each a CryptoNode. Parameters: `mode` (`over`: c = c_A +
/// (1 - alpha_A) c_B; `plus`: c = c_A + c_B, exact for renders split by holdouts), `depth`
/// (ranks kept; 0: the larger input depth), `drop_a` / `drop_b` (lists, FORMAT.md grammar, of
/// ids removed from that input first: their coverage becomes the null id). The manifest is the
/// union; the layer is named as a's. Output: the beauty, A over B (A + B for `plus`).
class CryptoMerge : public AuthoringNode {
public:
    explicit CryptoMerge(std::string name = {});
    const char* type() const override { return "CryptoMerge"; }

protected:
    LayerRef make_layer(const Context& ctx) const override;
    OIIO::ImageBuf compute(const Context& ctx) override;
    Layout compute_layout(const Context& ctx) const override;
    void check_param(const std::string& name, const Value& value) const override;
};

/// A matte added to a crypto layer as the id of a name (the core's encrypt, Psyop's
/// Encryptomatte): input `source` (a CryptoNode) and `matte` (any node: its `channel`).
/// Parameters: `name` (the new id's name, hashed with the layer's hash; empty: the matte
/// node's name, as the gizmo defaults), `mode` (`over`: the matte over the existing ids, which
/// are scaled by 1 - a; `under`: a * (1 - the existing coverage); `plus`: a, the others kept),
/// `channel` (the matte's channel; empty: A, else Y, else its only one). A name whose id the
/// manifest gives to another name is a Usage error naming both. Output: the source's image.
class Encrypt : public AuthoringNode {
public:
    explicit Encrypt(std::string name = {});
    const char* type() const override { return "Encrypt"; }

protected:
    LayerRef make_layer(const Context& ctx) const override;
    OIIO::ImageBuf compute(const Context& ctx) override;
    Layout compute_layout(const Context& ctx) const override;
    void check_param(const std::string& name, const Value& value) const override;

private:
    std::string id_name() const;
};

}  // namespace idmatte::nodes
