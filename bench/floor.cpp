// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The benchmark's floor: decode only one layer's rank channels (<layer>NN.R/G/B/A) of a file
// into one interleaved float buffer with OpenEXR's C++ API, nothing else (no metadata parsing,
// no id checks). Built twice: against Debian's OpenEXR (floor_debian) and against the private
// OpenEXR the rank decoder uses (floor_fast). Prints one JSON line: seconds, peak RSS, channels.
//   floor FILE LAYER [threads]
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfThreading.h>
#include <OpenEXRConfig.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <string>
#include <vector>

namespace {

long status_kb(const char* field)
{
    std::ifstream f("/proc/self/status");
    std::string line;
    while (std::getline(f, line))
        if (line.rfind(field, 0) == 0)
            return std::stol(line.substr(std::strlen(field)));
    return 0;
}

// "<layer>NN.<c>": the layer's rank channels, whatever the component spelling.
bool is_rank_channel(const std::string& name, const std::string& layer)
{
    return name.size() > layer.size() + 3 && name.compare(0, layer.size(), layer) == 0
           && std::isdigit((unsigned char)name[layer.size()])
           && std::isdigit((unsigned char)name[layer.size() + 1]) && name[layer.size() + 2] == '.';
}

}  // namespace

int main(int argc, char** argv)
{
    if (argc < 3) {
        std::fprintf(stderr, "usage: %s FILE LAYER [threads]\n", argv[0]);
        return 2;
    }
    try {
        const auto t0 = std::chrono::steady_clock::now();
        Imf::setGlobalThreadCount(argc > 3 ? std::atoi(argv[3]) : 2);
        Imf::InputFile in(argv[1]);
        const Imf::Header& h = in.header();
        const Imath::Box2i dw = h.dataWindow();
        const size_t w = size_t(dw.max.x - dw.min.x + 1), ht = size_t(dw.max.y - dw.min.y + 1);
        std::vector<std::string> names;
        for (auto it = h.channels().begin(); it != h.channels().end(); ++it)
            if (is_rank_channel(it.name(), argv[2]))
                names.push_back(it.name());
        const size_t nch = names.size();
        if (nch == 0) {
            std::fprintf(stderr, "%s: no channels of layer %s\n", argv[1], argv[2]);
            return 1;
        }
        std::vector<float> buf(w * ht * nch);
        Imf::FrameBuffer fb;
        const size_t xs = nch * sizeof(float), ys = w * xs;
        for (size_t c = 0; c < nch; ++c) {
            char* origin = reinterpret_cast<char*>(buf.data() + c) - size_t(dw.min.x) * xs
                           - size_t(dw.min.y) * ys;
            fb.insert(names[c], Imf::Slice(Imf::FLOAT, origin, xs, ys));
        }
        in.setFrameBuffer(fb);
        in.readPixels(dw.min.y, dw.max.y);
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        double check = 0;  // keep the decode observable
        for (size_t i = 0; i < buf.size(); i += 4099)
            check += double(buf[i] == buf[i]);
        std::printf("{\"seconds\": %.5f, \"vmhwm_kb\": %ld, \"channels\": %zu, \"openexr\": \"%s\", "
                    "\"check\": %.0f}\n",
                    s, status_kb("VmHWM:"), nch, OPENEXR_VERSION_STRING, check);
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", argv[1], e.what());
        return 1;
    }
}
