// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// A host application's use of idmatte's nodes: load a graph file and evaluate it.
//   host_graph GRAPH.json KEYER
// Evaluates the graph's output node and the Keyer named KEYER, and checks the Keyer's alpha
// against the core's matte of the same list on the same layer, bit for bit.
// Exit 0 when all agree, 1 on a mismatch (printed), 2 on an error.
#include <idmatte/idmatte.h>
#include <idmatte/nodes.h>

#include <OpenImageIO/imagebuf.h>

#include <cstdio>
#include <cstring>

int main(int argc, char** argv)
{
    if (argc != 3) {
        std::fprintf(stderr, "usage: %s GRAPH.json KEYER\n", argv[0]);
        return 2;
    }
    try {
        idmatte::nodes::Graph g = idmatte::nodes::Graph::load(argv[1]);
        OIIO::ImageBuf out = g.evaluate();  // the graph's "output" node
        if (out.has_error()) {
            std::fprintf(stderr, "%s\n", out.geterror().c_str());
            return 2;
        }
        OIIO::ImageBuf key = g.evaluate(argv[2]);
        if (key.has_error()) {
            std::fprintf(stderr, "%s\n", key.geterror().c_str());
            return 2;
        }
        auto keyer = std::dynamic_pointer_cast<idmatte::nodes::Keyer>(g.node(argv[2]));
        if (!keyer) {
            std::fprintf(stderr, "%s: not a Keyer\n", argv[2]);
            return 2;
        }
        const idmatte::nodes::CryptoLayer cl = keyer->crypto_layer();
        const OIIO::ImageBuf m = idmatte::matte(*cl.layer->ranks(), keyer->selection());
        int failures = 0;
        const OIIO::ROI r = m.roi();
        for (int y = r.ybegin; y < r.yend; ++y)
            for (int x = r.xbegin; x < r.xend; ++x) {
                const float a = key.getchannel(x, y, 0, 3), b = m.getchannel(x, y, 0, 0);
                if (std::memcmp(&a, &b, sizeof a) != 0 && ++failures <= 10)
                    std::fprintf(stderr, "MISMATCH at (%d, %d): %.9g, want %.9g\n", x, y, a, b);
            }
        std::printf("%s: output '%s' %dx%d, %d channels; keyer '%s' = '%s' (%zu ids)%s\n",
                    argv[1], g.output().c_str(), out.spec().width, out.spec().height,
                    out.nchannels(), argv[2], keyer->param("matte_list").get<std::string>().c_str(),
                    keyer->selection().size(), failures ? "" : ", matches the core");
        return failures ? 1 : 0;
    } catch (const idmatte::Error& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 2;
    }
}
