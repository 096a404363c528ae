// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// --graph and --set: run a node graph file (nodes/include/idmatte/nodes/graph.h) per frame.
#include "cli.h"

#include <idmatte/nodes.h>

namespace idmatte::cli {

namespace {

// The graph of a --graph step with its --set assignments applied, for one frame.
nodes::Graph load_graph(const Step& step, int frame)
{
    nodes::Graph g = nodes::Graph::load(step.arg);
    for (const std::string& assignment : step.entries)
        g.set_from_text(assignment);
    g.set_frame(frame);
    return g;
}

}  // namespace

void plan_graph(PlanState& ps, Step& step)
{
    try {
        nodes::Graph g = nodes::Graph::load(step.arg);
        // A CryptoSource file with a frame token makes the run a sequence over its frames.
        step.path = PathPattern(g.frame_pattern());
    } catch (const Error& e) {
        throw Error(ErrorKind::Usage, {}, e.what());
    }
    ps.graph = &step;
    ps.has_input = false;
    ps.kind = ResultKind::Color;
    ps.keyable = false;
    ps.inputs.push_back(step.arg);
}

void plan_set(PlanState& ps, Step& step)
{
    if (!ps.graph)
        throw Error(ErrorKind::Usage, step.name, "needs --graph before it");
    ps.graph->entries.push_back(step.arg);
    try {
        load_graph(*ps.graph, 1);  // check the assignments now, before any work
    } catch (const Error& e) {
        throw Error(ErrorKind::Usage, {}, e.what());
    }
}

void run_graph(FrameState& st, const Step& step)
{
    nodes::Graph g = load_graph(step, st.frame);
    for (const nodes::NodeRef& n : g.nodes())
        if (auto src = std::dynamic_pointer_cast<nodes::CryptoSource>(n))
            st.inputs_seen.push_back(src->resolved_path());
    OIIO::ImageBuf out = g.evaluate({}, {}, st.options->threads);
    if (out.has_error())
        throw Error(ErrorKind::Input, step.arg, out.geterror());
    // What the output was made from, as a matte records its list.
    out.specmod().attribute("idmatte/graph", g.provenance().dump());
    Result r;
    r.kind = ResultKind::Color;
    r.image = std::move(out);
    st.result = std::move(r);
}

}  // namespace idmatte::cli
