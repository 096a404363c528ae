// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The node interface: parameters, connections, fingerprints, and results through the shared
// cache.
#include <idmatte/error.h>
#include <idmatte/nodes/node.h>
#include <idmatte/nodes/result_cache.h>

#include "evaluation_pvt.h"
#include "node_pvt.h"

#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <cstdio>

namespace idmatte::nodes {

namespace {

// FNV-1a, 64 bits: fingerprints only need to differ when their text differs, within a process.
uint64_t fnv1a(std::string_view text, uint64_t h = 1469598103934665603ull)
{
    for (unsigned char c : text) {
        h ^= c;
        h *= 1099511628211ull;
    }
    return h;
}

bool same_kind(const Value& def, const Value& v)
{
    if (def.is_string())
        return v.is_string();
    if (def.is_boolean())
        return v.is_boolean();
    if (def.is_number_integer())
        return v.is_number_integer();
    if (def.is_number())
        return v.is_number();
    if (def.is_array())
        return v.is_array();
    if (def.is_object())
        return v.is_object();
    return true;
}

bool contains(const OIIO::ROI& outer, const OIIO::ROI& inner)
{
    return inner.xbegin >= outer.xbegin && inner.xend <= outer.xend
           && inner.ybegin >= outer.ybegin && inner.yend <= outer.yend;
}

// An input's failure (a missing file, a bad parameter) as that node's own error.
[[noreturn]] void rethrow_as_input(const Node& input)
{
    try {
        throw;
    } catch (const InputFailed&) {
        throw;
    } catch (const std::exception& e) {
        throw InputFailed(error_kind(e),
                          named(input.name().empty() ? input.type() : input.name(), e.what()));
    }
}

std::string input_fingerprint(const Node& input, const Context& ctx)
{
    try {
        return input.fingerprint(ctx);
    } catch (...) {
        rethrow_as_input(input);
    }
}

std::string roi_key(const OIIO::ROI& roi)
{
    if (!roi.defined())
        return "all";
    return std::to_string(roi.xbegin) + "," + std::to_string(roi.ybegin) + ","
           + std::to_string(roi.xend) + "," + std::to_string(roi.yend);
}

}  // namespace

std::string named(const std::string& name, const std::string& message)
{
    const bool has_name = message.compare(0, name.size(), name) == 0
                          && message.size() > name.size()
                          && (message[name.size()] == ':' || message[name.size()] == '.');
    return has_name ? message : Error(name, message).what();
}

ErrorKind error_kind(const std::exception& e)
{
    const auto* error = dynamic_cast<const Error*>(&e);
    return error ? error->kind() : ErrorKind::Input;
}

const char* value_type_name(const Value& value)
{
    if (value.is_number_integer())
        return "integer";
    return value.type_name();
}

Node::Node(std::string name, std::vector<InputSpec> inputs, std::vector<ParamSpec> params)
    : m_name(std::move(name))
    , m_inputs(std::move(inputs))
    , m_connected(m_inputs.size())
    , m_params(std::move(params))
{
    for (const ParamSpec& p : m_params)
        m_values.push_back(p.default_value);
}

Node::~Node() = default;

void Node::set_name(std::string name)
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    m_name = std::move(name);
}

std::string Node::context() const { return m_name.empty() ? std::string(type()) : m_name; }

size_t Node::input_index(std::string_view input) const
{
    for (size_t i = 0; i < m_inputs.size(); ++i)
        if (m_inputs[i].name == input)
            return i;
    std::string known;
    for (const InputSpec& s : m_inputs)
        known += (known.empty() ? "" : ", ") + s.name;
    throw Error(ErrorKind::Usage, context(), std::string(type()) + " has no input '" + std::string(input)
                               + "' (inputs: " + (known.empty() ? "none" : known) + ")");
}

void Node::set_input(std::string_view input, NodeRef node)
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    m_connected[input_index(input)] = std::move(node);
}

NodeRef Node::input(std::string_view input) const
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    return m_connected[input_index(input)];
}

NodeRef Node::required_input(std::string_view input) const
{
    NodeRef n = this->input(input);
    if (!n)
        throw Error(ErrorKind::Usage, context(),
                    "input '" + std::string(input) + "' is not connected");
    return n;
}

const ParamSpec& Node::spec(std::string_view name) const
{
    for (const ParamSpec& p : m_params)
        if (p.name == name)
            return p;
    std::string known;
    for (const ParamSpec& p : m_params)
        known += (known.empty() ? "" : ", ") + p.name;
    throw Error(ErrorKind::Usage, context(), std::string(type()) + " has no parameter '" + std::string(name)
                               + "' (parameters: " + (known.empty() ? "none" : known) + ")");
}

Value Node::value(std::string_view name) const
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    const ParamSpec& s = spec(name);
    return m_values[size_t(&s - m_params.data())];
}

Value Node::param(std::string_view name) const { return value(name); }

std::string Node::string_param(std::string_view name) const
{
    return value(name).get<std::string>();
}

bool Node::bool_param(std::string_view name) const { return value(name).get<bool>(); }

void Node::check_param(const std::string&, const Value&) const {}

void Node::set_param(std::string_view name, const Value& v)
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    const ParamSpec& s = spec(name);
    if (!same_kind(s.default_value, v))
        throw Error(ErrorKind::Usage, context() + "." + s.name,
                    std::string("expected ") + value_type_name(s.default_value) + " ("
                        + s.help + "), got "
                        + (v.is_null() ? std::string("null (None in Python)")
                                       : value_type_name(v) + std::string(" ") + v.dump()));
    check_param(s.name, v);
    m_values[size_t(&s - m_params.data())] = v;
}

Value Node::params() const
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    Value out = Value::object();
    for (size_t i = 0; i < m_params.size(); ++i)
        out[m_params[i].name] = m_values[i];
    return out;
}

void Node::set_params(const Value& object)
{
    std::lock_guard<std::recursive_mutex> lock(m_mutex);
    if (!object.is_object())
        throw Error(ErrorKind::Usage, context(), std::string("parameters must be an object, got ")
                                   + value_type_name(object));
    // Check everything first, so a refused set leaves the node as it was.
    const std::vector<Value> saved = m_values;
    try {
        for (auto it = object.begin(); it != object.end(); ++it)
            set_param(it.key(), it.value());
    } catch (...) {
        m_values = saved;
        throw;
    }
}

std::string Node::own_fingerprint(const Context& ctx) const
{
    uint64_t h = fnv1a(type());
    std::vector<std::pair<std::string, NodeRef>> inputs;
    {
        std::lock_guard<std::recursive_mutex> lock(m_mutex);
        for (size_t i = 0; i < m_params.size(); ++i)
            h = fnv1a(m_params[i].name + "=" + m_values[i].dump() + "\n", h);
        for (size_t i = 0; i < m_inputs.size(); ++i) {
            if (m_connected[i])
                inputs.emplace_back(m_inputs[i].name, m_connected[i]);
            else if (input_required(m_inputs[i]))
                throw Error(ErrorKind::Usage, context(),
                            "input '" + m_inputs[i].name + "' is not connected");
        }
    }
    h = fnv1a(identity(ctx), h);
    for (const auto& [name, node] : inputs)
        h = fnv1a(name + "<" + input_fingerprint(*node, ctx) + "\n", h);
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
    return text;
}

std::string Node::fingerprint(const Context& ctx) const
{
    const Context c = in_evaluation(ctx);
    return c.evaluation->fingerprint(this, [&] { return own_fingerprint(c); });
}

Result Node::result(const Context& ctx)
{
    const Context c = in_evaluation(ctx);
    const std::shared_ptr<ResultCache>& cache = ResultCache::shared();
    Result r;
    try {
        r.fingerprint = fingerprint(c);
        // A whole image already made answers any region inside it.
        if (c.roi.defined())
            if (auto all = cache->find(r.fingerprint + "@all"); all && contains(all->roi(), c.roi)) {
                r.image = all;
                return r;
            }
        // Else the region's own result; a thread asking for one being computed waits for it.
        r.image = cache->get(r.fingerprint + "@" + roi_key(c.roi), [&] {
            ++m_computes;
            OIIO::ImageBuf image = compute(c);
            if (image.has_error())
                throw Error(context(), image.geterror());
            return std::make_shared<const OIIO::ImageBuf>(std::move(image));
        });
    } catch (const InputFailed& e) {
        r.error = e.what();  // an input's own error, already naming the node that failed
        r.error_kind = e.kind();
    } catch (const Error& e) {
        r.error = named(context(), e.what());
        r.error_kind = e.kind();
    } catch (const std::exception& e) {
        r.error = named(context(), e.what());
    }
    return r;
}

OIIO::ImageBuf Node::evaluate(const Context& ctx)
{
    Result r = result(ctx);
    OIIO::ImageBuf out;
    if (!r.ok()) {
        out.errorfmt("{}", r.error);
        return out;
    }
    if (ctx.roi.defined() && r.image->roi() != ctx.roi)
        out = OIIO::ImageBufAlgo::crop(*r.image, ctx.roi, ctx.nthreads);
    else
        out.copy(*r.image);
    return out;
}

Layout Node::layout(const Context& ctx) const
{
    const Context c = in_evaluation(ctx);
    try {
        fingerprint(c);  // the same refusals as evaluate (a missing input, a missing file)
        return compute_layout(c);
    } catch (const InputFailed&) {
        throw;
    } catch (const Error& e) {
        throw Error(e.kind(), {}, named(context(), e.what()));
    } catch (const std::exception& e) {
        throw Error(named(context(), e.what()));
    }
}

std::shared_ptr<const OIIO::ImageBuf> Node::input_image(std::string_view input,
                                                        const Context& ctx) const
{
    NodeRef n = required_input(input);
    Result r = n->result(ctx);
    if (!r.ok())
        throw InputFailed(r.error_kind, r.error);
    return r.image;
}

Layout Node::input_layout(std::string_view input, const Context& ctx) const
{
    NodeRef n = required_input(input);
    try {
        return n->layout(ctx);
    } catch (...) {
        rethrow_as_input(*n);
    }
}

}  // namespace idmatte::nodes
