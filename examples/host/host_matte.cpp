// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// A host application's use of idmatte: a matte from a file, checked bit for bit.
//   host_matte IN.exr LAYER LIST
//   (a) from the file:            File::open -> Layer -> ranks() -> matte()
// It is checked against the matte summed straight from the host's own ImageBuf of the file.
// Exit 0 when all agree, 1 on a mismatch (printed), 2 on an error.
#include <idmatte/idmatte.h>

#include <OpenImageIO/imagebuf.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace {

int g_failures = 0;

void fail(const char* what, int x, int y, float got, float want)
{
    if (++g_failures <= 10)
        std::fprintf(stderr, "MISMATCH %s at (%d, %d): %.9g, want %.9g\n", what, x, y, got, want);
}

uint32_t bits(float f)
{
    uint32_t u;
    std::memcpy(&u, &f, 4);
    return u;
}

// The matte as a host could compute it without idmatte's decoder: over the layer's rank
// channels in `buf` (id, coverage, in rank order), the coverage where the id's bits are selected.
float direct_matte(const OIIO::ImageBuf& buf, const std::vector<int>& channels,
                   const idmatte::Selection& sel, int x, int y)
{
    float sum = 0.0f;
    for (size_t r = 0; r + 1 < channels.size(); r += 2)
        if (sel.contains(bits(buf.getchannel(x, y, 0, channels[r]))))
            sum += buf.getchannel(x, y, 0, channels[r + 1]);
    return sum;
}

}  // namespace

int main(int argc, char** argv)
{
    if (argc != 4) {
        std::fprintf(stderr, "usage: %s IN.exr LAYER LIST\n", argv[0]);
        return 2;
    }
    const std::string path = argv[1], layer_name = argv[2], list = argv[3];
    // The headers and the library it runs with are the same release.
    if (std::string(idmatte::version()) != IDMATTE_VERSION_STRING) {
        std::fprintf(stderr, "library %s, headers %s\n", idmatte::version(), IDMATTE_VERSION_STRING);
        return 1;
    }
    try {
        // (a) from the file
        idmatte::FileRef file = idmatte::File::open(path);
        idmatte::LayerRef layer = file->layer(layer_name);
        idmatte::Selection sel = layer->select(list);
        OIIO::ImageBuf from_file = idmatte::matte(*layer->ranks(), sel);
        const OIIO::ROI data = from_file.roi();

        // The host's own copy of the pixels (it would have read them for its own reasons).
        OIIO::ImageBuf held(path, layer->subimage(), 0);
        if (!held.read(layer->subimage(), 0, true, OIIO::TypeDesc::FLOAT)) {
            std::fprintf(stderr, "%s\n", held.geterror().c_str());
            return 2;
        }
        std::vector<int> channels;
        for (const std::string& c : layer->channel_names())
            channels.push_back(held.spec().channelindex(c));
        if (channels.empty() || std::find(channels.begin(), channels.end(), -1) != channels.end()) {
            std::fprintf(stderr, "%s: the ImageBuf lacks channels of layer %s\n", argv[1], argv[2]);
            return 2;
        }

        double total = 0.0;
        for (int y = data.ybegin; y < data.yend; ++y) {
            for (int x = data.xbegin; x < data.xend; ++x) {
                const float a = from_file.getchannel(x, y, 0, 0);
                const float want = direct_matte(held, channels, sel, x, y);
                if (bits(a) != bits(want))
                    fail("(a) file vs direct", x, y, a, want);
                total += a;
            }
        }
        if (total <= 0.0) {
            std::fprintf(stderr, "MISMATCH: '%s' selects nothing with coverage in %s\n", argv[3],
                         argv[1]);
            return 1;
        }
        std::printf("%s: layer %s, %zu id(s), matte sum %.4f%s\n", path.c_str(),
                    layer->name().c_str(), sel.size(), total, g_failures ? ": MISMATCH" : "");
    } catch (const idmatte::Error& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 2;
    }
    return g_failures ? 1 : 0;
}
