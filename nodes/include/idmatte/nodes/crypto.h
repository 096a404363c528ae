// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file crypto.h
/// The Cryptomatte nodes: a source (a file's beauty and one crypto layer), the Keyer with its
/// eyedropper, and the images built for artists (keyable, preview, decrypt). Thin wrappers over
/// the core: File / Layer / Selection and the kernels of matte.h and decrypt.h.
/// Shared rules as in node.h.

#include <idmatte/file.h>
#include <idmatte/matte.h>
#include <idmatte/nodes/node.h>

#include <optional>

namespace idmatte::nodes {

/// A layer with the manifest that names its ids (the layer's own, or an override).
struct CryptoLayer {
    LayerRef layer;
    std::shared_ptr<const Manifest> manifest;
};

/// The crypto layer of `source` as `node` sees it in `ctx`; throws Error naming `node` when
/// `source` is no CryptoNode.
CryptoLayer source_layer(const Node& node, const NodeRef& source, const Context& ctx);

/// Nodes that carry a crypto layer downstream (a CryptoSource; a Keyer passes its source's on).
class CryptoNode : public Node {
public:
    /// The layer and manifest this node's image comes from in `ctx` (its frame's file).
    /// Throws Error naming the node.
    virtual CryptoLayer crypto_layer(const Context& ctx = {}) const = 0;

protected:
    using Node::Node;
};

/// A file's RGBA beauty and one of its crypto layers.
/// Parameters: `file` (a path; may hold a frame token such as `####`: the context's frame),
/// `layer`
/// (a name or unambiguous suffix; empty for the only layer), `manifest` (a sidecar JSON
/// manifest that overrides the file's, empty for none).
/// Output: the beauty RGBA over the data window (float; zeros when the file has no RGB).
/// The file is opened through the core's shared cache and its identity (path, size, mtime,
/// inode) is part of the fingerprint: a file re-rendered on disk is read again.
class CryptoSource : public CryptoNode {
public:
    explicit CryptoSource(std::string name = {});
    const char* type() const override { return "CryptoSource"; }

    CryptoLayer crypto_layer(const Context& ctx = {}) const override;
    /// The open file of ctx's frame (opened once per evaluation, through the core's cache: a
    /// file changed on disk is read again). Throws Error.
    FileRef file(const Context& ctx = {}) const;
    /// The path the `file` parameter names for `frame`: relative paths joined to base_dir(),
    /// the frame token replaced by the frame.
    std::string resolved_path(int frame = 1) const;

    /// The folder relative `file` paths are relative to (a graph file's folder); empty: the
    /// current directory.
    void set_base_dir(std::string dir);
    const std::string& base_dir() const { return m_base_dir; }

protected:
    OIIO::ImageBuf compute(const Context& ctx) override;
    Layout compute_layout(const Context& ctx) const override;
    std::string identity(const Context& ctx) const override;

private:
    CryptoLayer open_crypto_layer(const Context& ctx) const;
    std::string manifest_path(int frame) const;

    std::string m_base_dir;
    // The override manifest last read (a cache: the newest file identity it was read for).
    mutable std::string m_manifest_key;
    mutable std::shared_ptr<const Manifest> m_manifest_override;
};

/// A matte from a list of names, with the eyedropper of the reference tools.
/// Input `source` (a CryptoSource, or another Keyer whose source is used).
/// Parameters: `matte_list` (FORMAT.md list text), `single_selection` (each pick replaces the
/// list), `output` (`rgba`: source RGB with A = matte; `matte_only`: the matte in R, G, B and
/// A; `premult`: source RGB times the matte, A = matte), `unpremult` (divide the source's RGB
/// by its alpha first, so `rgba` carries straight colour and `premult` is straight colour times
/// the matte).
class Keyer : public CryptoNode {
public:
    explicit Keyer(std::string name = {});
    const char* type() const override { return "Keyer"; }

    CryptoLayer crypto_layer(const Context& ctx = {}) const override;
    /// The list resolved against the source's layer in `ctx` (cached per list and layer).
    Selection selection(const Context& ctx = {}) const;
    /// The list as entries.
    std::vector<std::string> entries() const;
    /// What the list selects, as the 3D side names it: each selected id's manifest name, else
    /// its raw id entry (`<float>`), in the order of the selection's ids.
    std::vector<std::string> selected_names(const Context& ctx = {}) const;

    /// Eyedropper add at pixel (x, y): the highest-ranked id there that is not 0, has coverage
    /// > 0 and is not yet in the list is appended (by its manifest name, else as a raw id);
    /// with single_selection the list is replaced by it. Repeated picks on an edge walk down
    /// the ranks. Nothing found (background, 0 coverage, outside): the list is unchanged.
    /// Returns the core's record of the pick (pick.h; pick.found false when nothing). Throws
    /// Error naming the node.
    PickRecord pick(int x, int y, const Context& ctx = {});
    /// Eyedropper remove at (x, y): the highest-ranked id there that the list selects is
    /// removed: every entry naming it (by name, by a name that hashes to it, or as a raw id).
    PickRecord unpick(int x, int y, const Context& ctx = {});

protected:
    OIIO::ImageBuf compute(const Context& ctx) override;
    Layout compute_layout(const Context& ctx) const override;
    void check_param(const std::string& name, const Value& value) const override;

private:
    PickRecord edit(int x, int y, PickMode mode, const Context& ctx);
    // The last resolved list (a cache keyed by list text and layer, not evaluation state).
    mutable std::string m_selection_key;
    mutable Selection m_selection;
    mutable CryptoLayer m_selection_layer;  // keeps the objects the key's addresses name alive
};

/// The keyable image: R, G the coverage-weighted id colours, B the rank-0 id (bit-exact, so an
/// eyedropper sample of B is an id), A = 1. Input `source`.
class Keyable : public Node {
public:
    explicit Keyable(std::string name = {});
    const char* type() const override { return "Keyable"; }

protected:
    OIIO::ImageBuf compute(const Context& ctx) override;
    Layout compute_layout(const Context& ctx) const override;
};

/// The colour preview artists know from Nuke. Input `source`, optional `highlight` (a Keyer:
/// its selection is lifted towards white). Parameter `mode`: `colors` or `edges`. A = 1.
class Preview : public Node {
public:
    explicit Preview(std::string name = {});
    const char* type() const override { return "Preview"; }

protected:
    OIIO::ImageBuf compute(const Context& ctx) override;
    Layout compute_layout(const Context& ctx) const override;
    void check_param(const std::string& name, const Value& value) const override;
};

/// Every manifest name's matte as one channel each (the core's decrypt_image): channel names
/// ASCII and unique (channel_names()), the real names in the spec's `idmatte/channel_names`
/// attribute (JSON channel -> name), as a decrypt EXR written by the CLI holds them.
/// Input `source`.
class Decrypt : public Node {
public:
    explicit Decrypt(std::string name = {});
    const char* type() const override { return "Decrypt"; }

protected:
    OIIO::ImageBuf compute(const Context& ctx) override;
    Layout compute_layout(const Context& ctx) const override;
};

}  // namespace idmatte::nodes
