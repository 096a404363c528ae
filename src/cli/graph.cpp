// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// --graph and --set: a node graph file (nodes/include/idmatte/nodes/graph.h), loaded once when
// the run is planned and evaluated per frame, each frame in its own context.
#include "steps.h"

#include <idmatte/nodes.h>

namespace idmatte::cli {

namespace {

// The graph's output node when it makes a crypto layer (CryptoMerge, Encrypt), else null.
std::shared_ptr<nodes::AuthoringNode> authoring_output(const nodes::Graph& g)
{
    return std::dynamic_pointer_cast<nodes::AuthoringNode>(g.find(g.output()));
}

}  // namespace

void plan_graph(PlanState& ps, Step& step)
{
    if (ps.layer_before_input)
        throw layer_with_graph(step);
    try {
        step.graph = std::make_shared<nodes::Graph>(nodes::Graph::load(step.arg));
        // A CryptoSource file with a frame token makes the run a sequence over its frames.
        step.path = PathPattern(step.graph->frame_pattern());
    } catch (const Error& e) {
        throw Error(ErrorKind::Usage, {}, e.what());
    }
    ps.graph = &step;
    ps.has_input = false;
    // An authoring node's output is its crypto layer and beauty (one EXR); any other node's is
    // its image.
    ps.kind = authoring_output(*step.graph) ? ResultKind::Layers : ResultKind::Color;
    ps.authoring = nullptr;
    ps.keyable = false;
    ps.inputs.push_back(step.arg);
}

void plan_set(PlanState& ps, Step& step)
{
    if (!ps.graph)
        throw Error(ErrorKind::Usage, step.name, "needs --graph before it");
    ps.graph->entries.push_back(step.arg);
    try {
        ps.graph->graph->set_from_text(step.arg);  // checked now, before any work
        // The frame pattern may come from a file set here.
        ps.graph->path = PathPattern(ps.graph->graph->frame_pattern());
    } catch (const Error& e) {
        throw Error(ErrorKind::Usage, {}, e.what());
    }
}

void plan_export_looks(PlanState& ps, Step& step)
{
    if (!ps.graph)
        throw Error(ErrorKind::Usage, step.name, "needs --graph before it");
    step.graph = ps.graph->graph;
    step.path = PathPattern(step.arg);
}

void run_export_looks(FrameState& st, const Step& step)
{
    const std::string path = step.path.at(st.frame);
    step.graph->export_looks(path, nodes::Context(st.frame, {}, st.options->threads));
    st.written.push_back(path);
    st.written.push_back(nodes::looks_json_path(path));
}

void check_graph_outputs(const CommandLine& cl, int frame)
{
    const nodes::Context ctx(frame, {}, cl.options.threads);
    const Step* graph = nullptr;  // the --graph whose result the -o steps that follow write
    for (const Step& s : cl.chain) {
        if (s.name == "--graph")
            graph = &s;
        else if (s.name != "-o" && s.name != "--set" && s.name != "--export-looks")
            graph = nullptr;
        if (!graph || s.name != "-o")
            continue;
        WriteImageOptions options;
        if (auto type = s.mods.find("type"); type != s.mods.end() && type->second != "default")
            options.type = OIIO::TypeDesc(type->second);
        try {
            graph->graph->check_write(s.path.at(frame), {}, ctx, options);
        } catch (const Error& e) {
            if (e.kind() == ErrorKind::Usage || e.kind() == ErrorKind::Output)
                throw Error(ErrorKind::Usage, {}, e.what());  // found while planning: exit 2
        }
    }
}

void run_graph(FrameState& st, const Step& step)
{
    const nodes::Graph& g = *step.graph;
    const nodes::Context ctx(st.frame, {}, st.options->threads);
    for (const nodes::NodeRef& n : g.nodes())
        if (auto src = std::dynamic_pointer_cast<nodes::CryptoSource>(n))
            st.inputs_seen.push_back(src->resolved_path(st.frame));
    Result r;
    try {
        r.image = g.output_image({}, ctx);  // with what it was made from, as a matte its list
        if (const auto author = authoring_output(g)) {
            // The image of an authoring node is the beauty of its layer: one EXR holds both.
            r.kind = ResultKind::Layers;
            r.layers = { author->crypto_layer(ctx).layer };  // made with the image already
            r.attributes.attribute("idmatte/graph", r.image.spec().get_string_attribute("idmatte/graph"));
            r.beauty = std::move(r.image);
            r.image = OIIO::ImageBuf();
        } else {
            r.kind = ResultKind::Color;
        }
    } catch (const Error& e) {
        throw Error(e.kind(), step.arg, e.what());
    }
    st.result = std::move(r);
}

}  // namespace idmatte::cli
