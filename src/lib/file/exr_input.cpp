// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Opening EXR files: the OpenEXR-only reader and the up-front check of channel types.
#include "exr_input_pvt.h"

#include <idmatte/error.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfMultiPartInputFile.h>

#include <cstring>

namespace idmatte::pvt {

std::string in_quotes(std::string_view s) { return "'" + one_line(s) + "'"; }


std::unique_ptr<OIIO::ImageInput> open_exr(const std::string& path, std::string& error)
{
    auto in = OIIO::ImageInput::create("openexr");
    if (!in) {
        error = OIIO::geterror();
        return nullptr;
    }
    OIIO::ImageSpec spec;
    if (!in->open(path, spec)) {
        error = in->geterror();
        return nullptr;
    }
    return in;
}

// OpenImageIO 2.4 aborts (an assertion in TypeDesc_from_ImfPixelType) on a channel whose pixel
// type OpenEXR's multi-part reader lets through but does not define. Read the headers with
// OpenEXR first and refuse such a file with a message; any other problem is left for OIIO to
// report as it always has.
void refuse_undefined_channel_types(const std::string& path)
{
    std::string bad;
    try {
        Imf::MultiPartInputFile in(path.c_str());
        for (int part = 0; part < in.parts() && bad.empty(); ++part)
            for (auto it = in.header(part).channels().begin();
                 it != in.header(part).channels().end(); ++it) {
                // Copied as bits: loading an enum outside its values is itself undefined.
                static_assert(sizeof(Imf::PixelType) == sizeof(int), "PixelType is an int");
                int t;
                std::memcpy(&t, &it.channel().type, sizeof t);
                if (t != Imf::UINT && t != Imf::HALF && t != Imf::FLOAT) {
                    bad = "part " + std::to_string(part) + ", channel " + in_quotes(it.name())
                          + " has undefined pixel type " + std::to_string(int(t))
                          + " (the file is corrupt)";
                    break;
                }
            }
    } catch (const std::exception&) {
        return;  // OIIO's open reports it
    }
    if (!bad.empty())
        throw Error(ErrorKind::Format, path, bad);
}

}  // namespace idmatte::pvt
