// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Display colour through OpenImageIO's ColorConfig (OpenColorIO underneath) and the shipped
// config's lookup.
#include <idmatte/color.h>
#include <idmatte/error.h>

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/sysutil.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>

#include <dlfcn.h>

namespace fs = std::filesystem;

namespace idmatte {

namespace {

// The colour space of everything idmatte makes: the config's scene-linear role.
constexpr const char* k_scene_linear = "scene_linear";

// Folders the shipped config may sit beside: the module this code is linked into (the Python
// extension, a host's shared library) and the running program (the idmatte command).
std::vector<fs::path> binary_folders()
{
    std::vector<fs::path> out;
    Dl_info info {};
    if (::dladdr(reinterpret_cast<void*>(&default_ocio_config), &info) && info.dli_fname
        && *info.dli_fname) {
        std::error_code ec;
        const fs::path module = fs::canonical(info.dli_fname, ec);
        if (!ec)
            out.push_back(module.parent_path());
    }
    const std::string program = OIIO::Sysutil::this_program_path();
    if (!program.empty())
        out.push_back(fs::path(program).parent_path());
    return out;
}

OIIO::string_view view(std::string_view s) { return OIIO::string_view(s.data(), s.size()); }

OIIO::ImageBuf checked(OIIO::ImageBuf out, std::string_view what)
{
    if (out.has_error())
        throw Error(ErrorKind::Output, "OCIO", std::string(what) + ": " + out.geterror());
    return out;
}

}  // namespace

std::string default_ocio_config()
{
    if (const char* env = std::getenv("OCIO"); env && *env)
        return env;
    std::vector<fs::path> candidates;
    for (const fs::path& dir : binary_folders()) {
        candidates.push_back(dir / "ocio" / "config.ocio");
        candidates.push_back(dir / ".." / "share" / "idmatte" / "ocio" / "config.ocio");
    }
    candidates.push_back(fs::path(IDMATTE_INSTALLED_OCIO_CONFIG));
    candidates.push_back(fs::path(IDMATTE_SOURCE_OCIO_CONFIG));
    for (const fs::path& c : candidates) {
        std::error_code ec;
        if (fs::is_regular_file(c, ec))
            return fs::weakly_canonical(c, ec).string();
    }
    return {};
}

OIIO::ColorConfig& color_config()
{
    // Loading a config is expensive: one ColorConfig per config path, kept for the process.
    static std::mutex mutex;
    static std::map<std::string, std::unique_ptr<OIIO::ColorConfig>> configs;
    const std::string path = default_ocio_config();
    if (path.empty())
        throw Error(ErrorKind::Output, "OCIO", "no OCIO config: set $OCIO (the shipped config ocio/config.ocio is "
                            "not installed next to idmatte)");
    std::lock_guard<std::mutex> lock(mutex);
    auto it = configs.find(path);
    if (it == configs.end()) {
        auto config = std::make_unique<OIIO::ColorConfig>(path);
        if (config->has_error() || config->getNumColorSpaces() == 0)
            throw Error(ErrorKind::Output, "OCIO", "cannot load the OCIO config '" + path
                                    + "': " + config->geterror());
        it = configs.emplace(path, std::move(config)).first;
    }
    return *it->second;
}

OIIO::ImageBuf to_display(const OIIO::ImageBuf& src, std::string_view display,
                          std::string_view view_name, bool premultiplied, OIIO::ROI roi,
                          int nthreads)
{
    OIIO::ColorConfig& config = color_config();
    const std::string d = display.empty() ? std::string(config.getDefaultDisplayName())
                                          : std::string(display);
    const std::string v = view_name.empty() ? std::string(config.getDefaultViewName(d))
                                            : std::string(view_name);
    // OIIO divides the colour channels by alpha before the transform and multiplies after
    // (unpremult = true); without an alpha channel it leaves the image as it is.
    return checked(OIIO::ImageBufAlgo::ociodisplay(src, d, v, k_scene_linear, "", premultiplied,
                                                   "", "", &config, roi, nthreads),
                   "display '" + d + "', view '" + v + "'");
}

OIIO::ImageBuf to_colorspace(const OIIO::ImageBuf& src, std::string_view colorspace,
                             bool premultiplied, OIIO::ROI roi, int nthreads)
{
    OIIO::ColorConfig& config = color_config();
    check_colorspace(colorspace);
    return checked(OIIO::ImageBufAlgo::colorconvert(src, k_scene_linear, view(colorspace),
                                                    premultiplied, "", "", &config, roi,
                                                    nthreads),
                   "colour space '" + std::string(colorspace) + "'");
}

void check_colorspace(std::string_view colorspace)
{
    OIIO::ColorConfig& config = color_config();
    if (colorspace.empty())
        return;
    if (!config.createColorProcessor(k_scene_linear, view(colorspace)))
        throw Error(ErrorKind::Output, "OCIO", "colour space '" + std::string(colorspace)
                                + "': " + config.geterror());
}

}  // namespace idmatte
