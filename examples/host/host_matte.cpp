// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// A host application's use of idmatte: the same matte three ways, which must agree bit for bit.
//   host_matte IN.exr LAYER LIST
//   (a) from the file:            File::open -> Layer -> ranks() -> matte()
//   (b) from pixels it holds:     its own OIIO::ImageBuf of the file -> Layer::from_imagebuf
//   (c) into its own buffer:      matte(dst, ranks, sel, roi) over a ROI that crosses the layer's
//                                 data window; the pixels and channels outside it stay untouched
// Each is also checked against the matte summed straight from the ImageBuf's rank channels.
// Exit 0 when all agree, 1 on a mismatch (printed), 2 on an error.
#include <idmatte/idmatte.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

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

        // (b) from the pixels it holds
        idmatte::LayerRef mem = idmatte::Layer::from_imagebuf(held, layer->name());
        idmatte::Selection mem_sel = mem->select(list);
        OIIO::ImageBuf from_memory = idmatte::matte(*mem->ranks(), mem_sel);
        if (from_memory.roi() != data) {
            std::fprintf(stderr, "MISMATCH (b): a matte over another window than (a)'s\n");
            return 1;
        }

        // (c) into its own two-channel buffer over the display window, pre-filled with a marker.
        // The ROI starts left of the data window (where the layer has no pixels: 0 is written)
        // and ends in its middle; it runs from 1/8 of its height down past its bottom (clipped to
        // the display window).
        const OIIO::ROI display = layer->display_window();
        OIIO::ImageSpec dspec(display.width(), display.height(), 2, OIIO::TypeDesc::FLOAT);
        dspec.x = display.xbegin;
        dspec.y = display.ybegin;
        OIIO::ImageBuf dst(dspec);
        const float marker[2] = { -7.25f, 42.0f };
        OIIO::ImageBufAlgo::fill(dst, marker);
        OIIO::ROI roi(data.xbegin - data.width() / 4, data.xbegin + data.width() / 2,
                      data.ybegin + data.height() / 8, data.yend + 3);
        roi = OIIO::roi_intersection(roi, display);
        if (!idmatte::matte(dst, *layer->ranks(), sel, roi)) {
            std::fprintf(stderr, "matte into dst: %s\n", dst.geterror().c_str());
            return 2;
        }

        double total = 0.0;
        for (int y = display.ybegin; y < display.yend; ++y) {
            for (int x = display.xbegin; x < display.xend; ++x) {
                const bool in_data = data.contains(x, y);
                const float a = in_data ? from_file.getchannel(x, y, 0, 0) : 0.0f;
                if (in_data) {
                    const float want = direct_matte(held, channels, sel, x, y);
                    if (bits(a) != bits(want))
                        fail("(a) file vs direct", x, y, a, want);
                    const float b = from_memory.getchannel(x, y, 0, 0);
                    if (bits(b) != bits(a))
                        fail("(b) memory vs file", x, y, b, a);
                    total += a;
                }
                const float c0 = dst.getchannel(x, y, 0, 0), c1 = dst.getchannel(x, y, 0, 1);
                if (bits(c1) != bits(marker[1]))
                    fail("(c) channel 1 touched", x, y, c1, marker[1]);
                if (roi.contains(x, y)) {
                    if (bits(c0) != bits(a))
                        fail("(c) dst inside roi vs file", x, y, c0, a);
                } else if (bits(c0) != bits(marker[0])) {
                    fail("(c) dst outside roi touched", x, y, c0, marker[0]);
                }
            }
        }
        if (total <= 0.0) {
            std::fprintf(stderr, "MISMATCH: '%s' selects nothing with coverage in %s\n", argv[3],
                         argv[1]);
            return 1;
        }
        std::printf("%s: layer %s, %zu id(s), matte sum %.4f; file, memory and dst over roi "
                    "[%d,%d)x[%d,%d): %s\n",
                    path.c_str(), layer->name().c_str(), sel.size(), total, roi.xbegin, roi.xend,
                    roi.ybegin, roi.yend, g_failures ? "MISMATCHES (above)" : "agree");
    } catch (const idmatte::Error& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 2;
    }
    return g_failures ? 1 : 0;
}
