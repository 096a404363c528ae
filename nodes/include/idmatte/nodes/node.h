// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file node.h
/// The one node interface every idmatte node implements, for hosts that wire nodes into their
/// own graph (a viewer, a compositor, a batch graph).
///
/// Shared rules of every node:
/// - Named inputs (other nodes) and typed parameters with defaults. A parameter's type is the
///   JSON type of its default (string, boolean, number, array, object); set_param() refuses any
///   other type with an idmatte::Error naming "node.parameter". params() / set_params() round
///   trip through JSON exactly.
/// - evaluate(roi) returns a float ImageBuf covering `roi` (default: everything the node can
///   produce), with the display window of its source. It never throws: an error is put on the
///   returned ImageBuf (has_error() / geterror()), its text starting with the name of the node
///   that failed, as OpenImageIO hosts expect.
/// - A fingerprint of (type, parameters, the inputs' fingerprints, file identity) decides what
///   is recomputed: a node whose fingerprint did not change since its last evaluation returns
///   its cached result. Decoded ranks and parsed manifests live in the core's cache, so changing
///   a Keyer's list re-runs only the matte kernel, and changing a grade re-runs only the grade.
/// - Results are immutable once made and shared (result()); nodes are safe to evaluate from
///   several threads (each node serialises its own evaluation and parameter edits).
/// - `nthreads = 0` uses OpenImageIO's thread setting; the work runs on OIIO's thread pool.

#include <idmatte/error.h>

#include <nlohmann/json.hpp>

#include <OpenImageIO/imagebuf.h>

#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace idmatte::nodes {

/// A parameter value: JSON data (string, boolean, number, array or object).
using Value = nlohmann::json;

class Node;
using NodeRef = std::shared_ptr<Node>;

/// A parameter a node type declares: its name, its default (whose JSON type is the
/// parameter's type) and what it does.
struct ParamSpec {
    std::string name;
    Value default_value;
    std::string help;
};

/// An input a node type declares.
struct InputSpec {
    std::string name;
    bool required = true;
    std::string help;
};

/// An evaluated result: the image, or the error text that replaces it. Shared and immutable.
struct Result {
    std::shared_ptr<const OIIO::ImageBuf> image;  ///< null when `error` is set
    std::string error;
    ErrorKind error_kind = ErrorKind::Input;  ///< usage for a bad parameter or missing input
    std::string fingerprint;  ///< of the node state that made it
    bool ok() const { return image != nullptr; }
};

class Node {
public:
    virtual ~Node();
    Node(const Node&) = delete;
    Node& operator=(const Node&) = delete;

    /// The type name, as graph files spell it ("Keyer").
    virtual const char* type() const = 0;

    const std::string& name() const { return m_name; }
    void set_name(std::string name);

    const std::vector<InputSpec>& input_specs() const { return m_inputs; }
    /// Connect (or, with null, disconnect) an input. Throws Error for an unknown input name.
    void set_input(std::string_view input, NodeRef node);
    /// The node connected to `input`, or null. Throws Error for an unknown input name.
    NodeRef input(std::string_view input) const;

    const std::vector<ParamSpec>& param_specs() const { return m_params; }
    /// A parameter's value. Throws Error for an unknown name.
    Value param(std::string_view name) const;
    /// Set a parameter. Throws Error naming "node.parameter" for an unknown name, a value of
    /// another type than the default's, or a value the node cannot use (an unknown output
    /// mode, bad list text, an incomplete transform).
    void set_param(std::string_view name, const Value& value);
    /// Every parameter as a JSON object {name: value}.
    Value params() const;
    /// Set the parameters named in a JSON object (others keep their values); checked as
    /// set_param, all before any is changed.
    void set_params(const Value& object);

    /// The fingerprint of what evaluate() would compute now: type, parameters, the inputs'
    /// fingerprints and, for file nodes, the file's identity (path, size, mtime, inode).
    /// Throws Error when an input is missing or a file cannot be found.
    std::string fingerprint() const;

    /// The node's image over `roi` (default: all of it). Never throws; see the file comment.
    OIIO::ImageBuf evaluate(OIIO::ROI roi = {}, int nthreads = 0);
    /// The same, as the shared cached result (no copy of the pixels).
    Result result(OIIO::ROI roi = {}, int nthreads = 0);

    /// How many times this node computed its image (not counting cached evaluations).
    uint64_t compute_count() const;

protected:
    Node(std::string name, std::vector<InputSpec> inputs, std::vector<ParamSpec> params);

    /// Compute the image over `roi` (already defaulted to roi() of the node when it was
    /// undefined). May throw; evaluate() catches and names the node.
    virtual OIIO::ImageBuf compute(OIIO::ROI roi, int nthreads) = 0;
    /// Extra state the fingerprint covers (a file's identity). Called with the node locked.
    virtual std::string identity() const { return {}; }
    /// Check a value for a parameter (its JSON type is already checked); throw Error to refuse.
    virtual void check_param(const std::string& name, const Value& value) const;

public:
    /// Whether `input` must be connected now: its spec's `required`, unless a node's
    /// parameters decide it (a MatteGrade without a matte needs `whole_image`). A graph and
    /// the fingerprint refuse an unconnected required input as a usage error naming the node.
    virtual bool input_required(const InputSpec& input) const { return input.required; }

protected:

    /// The result of an input, throwing its error text when it failed (so it reaches the host
    /// unchanged, naming the node that failed). Throws Error naming this node when the input
    /// is not connected.
    std::shared_ptr<const OIIO::ImageBuf> input_image(std::string_view input, OIIO::ROI roi,
                                                      int nthreads) const;
    /// The connected node, or throws Error naming this node and the input.
    NodeRef required_input(std::string_view input) const;
    /// An image of `spec` for compute() to fill completely (its pixels are not initialised):
    /// this node's previous image when nobody holds it any more and it has this layout, else
    /// a new one. An edit re-evaluates at the same size, so an eyedropper click reuses the
    /// memory instead of faulting in a fresh one (a 1080p RGBA float image is 33 MB).
    /// `reused`, when given, says which it was: a reused image still holds the previous
    /// pixels, which a node may keep where they cannot have changed.
    OIIO::ImageBuf output_buffer(const OIIO::ImageSpec& spec, bool* reused = nullptr);

    /// Parameter access for the implementations (types are guaranteed by set_param).
    const Value& value(std::string_view name) const;
    std::string string_param(std::string_view name) const;
    bool bool_param(std::string_view name) const;

    /// "node 'name'" or the type when unnamed: the prefix of this node's errors.
    std::string context() const;

    /// Held while a node evaluates or changes; recursive so implementations may call
    /// fingerprint() and their own helpers.
    mutable std::recursive_mutex m_mutex;

private:
    const ParamSpec& spec(std::string_view name) const;
    size_t input_index(std::string_view input) const;

    std::string m_name;
    std::vector<InputSpec> m_inputs;
    std::vector<NodeRef> m_connected;
    std::vector<ParamSpec> m_params;
    std::vector<Value> m_values;
    Result m_cache;
    std::shared_ptr<OIIO::ImageBuf> m_cache_owned;  // m_cache.image, writable for reuse
    OIIO::ImageBuf m_spare;                          // the previous image, for output_buffer
    OIIO::ROI m_cache_roi;
    uint64_t m_computes = 0;
};

/// Make a node of a type graph files name ("CryptoSource", "Keyer", "Keyable", "Preview",
/// "Decrypt", "MatteGrade", "ColorConvert", "Merge"). Throws Error for an unknown type.
NodeRef make_node(std::string_view type, std::string name = {});
/// The type names make_node knows, sorted.
std::vector<std::string> node_types();

/// The JSON type name of a value as messages spell it ("string", "number", "object", ...).
const char* value_type_name(const Value& value);

}  // namespace idmatte::nodes
