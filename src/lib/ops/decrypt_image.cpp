// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// A decrypt as one image: each cropped matte placed into its own channel.
#include <idmatte/decrypt.h>
#include <idmatte/error.h>
#include <idmatte/file_names.h>

#include <nlohmann/json.hpp>

namespace idmatte {

OIIO::ImageBuf decrypt_image(const std::vector<SparseMatte>& mattes, OIIO::ROI region,
                             OIIO::ROI display, std::string_view context)
{
    const size_t npixels = size_t(region.width()) * size_t(region.height());
    if (npixels * mattes.size() * sizeof(float) > (size_t(8) << 30))
        throw Error(ErrorKind::Resource, context,
                    std::to_string(mattes.size()) + " names x " + std::to_string(npixels)
                        + " pixels do not fit in one image; write one file per name (split)");
    std::vector<std::string> names;
    std::vector<uint32_t> ids;
    for (const SparseMatte& m : mattes) {
        names.push_back(m.name);
        ids.push_back(m.id);
    }
    OIIO::ImageSpec spec(region.width(), region.height(), int(mattes.size()),
                         OIIO::TypeDesc::FLOAT);
    spec.x = region.xbegin, spec.y = region.ybegin;
    spec.full_x = display.xbegin, spec.full_y = display.ybegin;
    spec.full_width = display.width(), spec.full_height = display.height();
    spec.channelnames = channel_names(names, ids);
    spec.alpha_channel = -1;
    nlohmann::ordered_json real_names;
    for (size_t i = 0; i < names.size(); ++i)
        real_names[spec.channelnames[i]] = names[i];
    // Names come from files and need not be UTF-8: invalid bytes become U+FFFD, not an error.
    spec.attribute("idmatte/channel_names",
                   real_names.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
    OIIO::ImageBuf all(spec, OIIO::InitializePixels::Yes);
    for (size_t i = 0; i < mattes.size(); ++i) {
        const SparseMatte& m = mattes[i];
        if (m.pixels.empty())
            continue;
        OIIO::ROI roi = m.bbox;  // within region: decrypt() made the mattes over it
        roi.chbegin = int(i), roi.chend = int(i) + 1;
        if (!all.set_pixels(roi, OIIO::TypeDesc::FLOAT, m.pixels.data()))
            throw Error(ErrorKind::Usage, context, "matte '" + m.name + "' lies outside the region: "
                                                       + all.geterror());
    }
    return all;
}

}  // namespace idmatte
