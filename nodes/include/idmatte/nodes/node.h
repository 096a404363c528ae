// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file node.h
/// The one node interface every idmatte node implements, for hosts that wire nodes into their
/// own graph (a viewer, a compositor, a timeline, a farm).
///
/// Shared rules of every node:
/// - Named inputs (other nodes) and typed parameters with defaults. A parameter's type is the
///   JSON type of its default (string, boolean, number, array, object); set_param() refuses any
///   other type with an idmatte::Error (kind Usage) naming "node.parameter". params() /
///   set_params() round trip through JSON exactly.
/// - Every evaluation runs in a Context: the frame, the region, the thread count and any named
///   variables a host adds. Nodes hold no frame or region of their own, so one graph is
///   evaluated for two frames (or two regions) at once from two threads, each with its own
///   context.
/// - evaluate(ctx) returns a float ImageBuf covering ctx.roi (undefined: everything the node
///   can produce), with the display window of its source. It never throws: an error is put on
///   the returned ImageBuf (has_error() / geterror()), its text starting with the name of the
///   node that failed, as OpenImageIO hosts expect. A bad parameter or a missing input is an
///   error of kind Usage (Result::error_kind).
/// - layout(ctx) gives the windows, channel names and pixel type evaluate(ctx) would give,
///   without computing pixels (headers are read; no pixel is decoded).
/// - A fingerprint of (type, parameters, the inputs' fingerprints, file identity) names what a
///   node computes. It is computed once per evaluation (memoised in the context's evaluation,
///   so a deep graph is not walked again per node) and a file's identity is checked once per
///   evaluation. Results live in the one shared ResultCache (result_cache.h) under
///   (fingerprint, region), so frames and regions switched back and forth are not recomputed.
///   Decoded ranks and parsed manifests live in the core's cache.
/// - A node asks each input only for the region it needs (its own region), down to the file.
/// - Results are immutable once made and shared (result()); nodes are safe to evaluate from
///   several threads, and parameters may be edited between evaluations.
/// - `nthreads = 0` uses OpenImageIO's thread setting; the work runs on OIIO's thread pool.

#include <idmatte/error.h>

#include <nlohmann/json.hpp>

#include <OpenImageIO/imagebuf.h>

#include <atomic>
#include <map>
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
class Evaluation;

/// What one evaluation is for. A host makes one per request (a frame of a timeline, a viewer's
/// region); nodes read it and never keep it.
struct Context {
    int frame = 1;     ///< the frame a `####` token in a CryptoSource file stands for
    OIIO::ROI roi;     ///< the region wanted; undefined: all of it
    int nthreads = 0;  ///< 0: OpenImageIO's thread setting
    std::map<std::string, Value> variables;  ///< named values a host adds (shot, view, ...)

    Context() = default;
    explicit Context(int frame, OIIO::ROI roi = {}, int nthreads = 0,
                     std::map<std::string, Value> variables = {})
        : frame(frame), roi(roi), nthreads(nthreads), variables(std::move(variables))
    {
    }
    /// This context for another region (an input asked for what a node needs), in the same
    /// evaluation.
    Context with_roi(OIIO::ROI region) const;
    /// The evaluation this context belongs to (fingerprints and file identities memoised for
    /// it); null until a node starts one. Hosts need not set it.
    std::shared_ptr<Evaluation> evaluation;
};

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
    ErrorKind error_kind = ErrorKind::Input;  ///< Usage for a bad parameter or missing input
    std::string fingerprint;                  ///< of the node state that made it
    bool ok() const { return image != nullptr; }
};

/// What an image will be, without its pixels.
struct Layout {
    OIIO::ROI data_window;
    OIIO::ROI display_window;
    std::vector<std::string> channels;
    OIIO::TypeDesc format = OIIO::TypeDesc::FLOAT;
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
    /// Whether `input` must be connected now: its spec's `required`, unless a node's
    /// parameters decide it (a MatteGrade without a matte needs `whole_image`). A graph and
    /// the fingerprint refuse an unconnected required input as a usage error naming the node.
    virtual bool input_required(const InputSpec& input) const { return input.required; }

    const std::vector<ParamSpec>& param_specs() const { return m_params; }
    /// A parameter's value. Throws Error for an unknown name.
    Value param(std::string_view name) const;
    /// Set a parameter. Throws Error (Usage) naming "node.parameter" for an unknown name, a
    /// value of another type than the default's, or a value the node cannot use (an unknown
    /// output mode, bad list text, an incomplete transform).
    void set_param(std::string_view name, const Value& value);
    /// Every parameter as a JSON object {name: value}.
    Value params() const;
    /// Set the parameters named in a JSON object (others keep their values); checked as
    /// set_param, all before any is changed.
    void set_params(const Value& object);

    /// The fingerprint of what evaluate(ctx) would compute now: type, parameters, the inputs'
    /// fingerprints and, for file nodes, the file's identity (path, size, mtime, inode) for
    /// ctx's frame. Memoised in ctx's evaluation. Throws Error when an input is missing or a
    /// file cannot be found.
    std::string fingerprint(const Context& ctx = {}) const;

    /// The node's image over ctx.roi. Never throws; see the file comment.
    OIIO::ImageBuf evaluate(const Context& ctx = {});
    /// The same, as the shared cached result (no copy of the pixels). The image may cover more
    /// than ctx.roi (a cached whole image answers any region inside it).
    Result result(const Context& ctx = {});
    /// What evaluate(ctx) would give, without computing pixels. Throws Error as evaluate() fails.
    Layout layout(const Context& ctx = {}) const;

    /// How many times this node computed an image (results served from the cache not counted).
    uint64_t compute_count() const { return m_computes.load(); }

protected:
    Node(std::string name, std::vector<InputSpec> inputs, std::vector<ParamSpec> params);

    /// Compute the image over ctx.roi (defined, or undefined for everything). Inputs are asked
    /// with input_image(input, ctx.with_roi(region)) for only the region needed. May throw;
    /// evaluate() catches and names the node.
    virtual OIIO::ImageBuf compute(const Context& ctx) = 0;
    /// The layout compute(ctx) gives. May throw, as compute.
    virtual Layout compute_layout(const Context& ctx) const = 0;
    /// Extra state the fingerprint covers (a file's identity, for ctx's frame). A host's node
    /// whose image depends on anything its parameters do not hold must return it here, or it
    /// shares cached results with another node of the same type and parameters.
    virtual std::string identity(const Context&) const { return {}; }
    /// Check a value for a parameter (its JSON type is already checked); throw Error to refuse.
    virtual void check_param(const std::string& name, const Value& value) const;

    /// The result of an input, throwing its error text when it failed (so it reaches the host
    /// unchanged, naming the node that failed, with its kind). Throws Error (Usage) naming this
    /// node when the input is not connected.
    std::shared_ptr<const OIIO::ImageBuf> input_image(std::string_view input,
                                                      const Context& ctx) const;
    /// The layout of an input, its failures passed on as input_image's.
    Layout input_layout(std::string_view input, const Context& ctx) const;
    /// The connected node, or throws Error naming this node and the input.
    NodeRef required_input(std::string_view input) const;

    /// Parameter values for the implementations (types are guaranteed by set_param); each a
    /// copy taken under the node's lock, so an edit from another thread is never half-read.
    Value value(std::string_view name) const;
    std::string string_param(std::string_view name) const;
    bool bool_param(std::string_view name) const;

    /// "node 'name'" or the type when unnamed: the prefix of this node's errors.
    std::string context() const;

    /// Held while a node's parameters, inputs or name are read or changed (never while it
    /// computes); recursive so implementations may call their own helpers.
    mutable std::recursive_mutex m_mutex;

private:
    const ParamSpec& spec(std::string_view name) const;
    size_t input_index(std::string_view input) const;
    std::string own_fingerprint(const Context& ctx) const;

    std::string m_name;
    std::vector<InputSpec> m_inputs;
    std::vector<NodeRef> m_connected;
    std::vector<ParamSpec> m_params;
    std::vector<Value> m_values;
    std::atomic<uint64_t> m_computes{ 0 };
};

/// Make a node of a type graph files name ("CryptoSource", "Keyer", "Keyable", "Preview",
/// "Decrypt", "MatteGrade", "ColorConvert", "Merge", "CryptoMerge", "Encrypt"). Throws Error
/// for an unknown type.
NodeRef make_node(std::string_view type, std::string name = {});
/// The type names make_node knows, sorted.
std::vector<std::string> node_types();

/// The JSON type name of a value as messages spell it ("string", "number", "object", ...).
const char* value_type_name(const Value& value);

}  // namespace idmatte::nodes
