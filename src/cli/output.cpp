// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Writing results: format checks, metadata, the display transform, and the registry of the
// temporary files the core's atomic writes (output.h) create, which a signal handler removes.
#include "cli.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/strutil.h>
#include <OpenImageIO/sysutil.h>

#include <OpenColorIO/OpenColorIO.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <unistd.h>

namespace fs = std::filesystem;
namespace OCIO = OCIO_NAMESPACE;

namespace idmatte::cli {

namespace {

// ---------------------------------------------------------------------------------------------
// The temp-file registry: the command's one global.
//
// A SIGINT or SIGTERM in the middle of a batch must leave no partial file. Finished files are
// safe (the core renames them into place whole); what must go are the temporary files being
// written at that moment, by any thread. The core reports them through TemporaryFileHooks. A
// signal handler may only read lock-free state and call async-signal-safe functions, so the
// registry is a fixed array of slots, each with an atomic state and the path stored inline (no
// allocation), and the handler removes the files with unlink.

constexpr int kSlots = 512;
enum SlotState : int { Free = 0, Claimed = 1, Active = 2 };
struct TempSlot {
    std::atomic<int> state { Free };
    char path[4096];
};
TempSlot g_temps[kSlots];

int register_temp(const std::string& path)
{
    if (path.size() >= sizeof(g_temps[0].path))
        throw Error(ErrorKind::Output, path, "path too long");
    for (int i = 0; i < kSlots; ++i) {
        int expected = Free;
        if (g_temps[i].state.compare_exchange_strong(expected, Claimed)) {
            std::memcpy(g_temps[i].path, path.c_str(), path.size() + 1);
            g_temps[i].state.store(Active);
            return i;
        }
    }
    throw Error(ErrorKind::Output, path, "too many files written at once");
}

void unregister_temp(int slot) { g_temps[slot].state.store(Free); }

extern "C" void on_fatal_signal(int sig)
{
    for (TempSlot& slot : g_temps)
        if (slot.state.load() == Active)
            ::unlink(slot.path);
    ::signal(sig, SIG_DFL);
    ::raise(sig);
}

// Every temporary file the core writes for us goes through the registry.
TemporaryFileHooks registry_hooks() { return { register_temp, unregister_temp }; }

// ---------------------------------------------------------------------------------------------
// Formats

std::string extension_of(const std::string& path)
{
    return OIIO::Strutil::lower(fs::path(path).extension().string());
}

// OIIO's format name for a path ("openexr", "png", ...), or "" when it cannot write it.
std::string format_for(const std::string& path)
{
    auto out = OIIO::ImageOutput::create(path);
    OIIO::geterror();  // clear the error a failed create leaves behind
    return out ? std::string(out->format_name()) : std::string();
}

OIIO::TypeDesc output_type(const std::string& format, const std::string& requested)
{
    if (requested == "float")
        return OIIO::TypeDesc::FLOAT;
    if (requested == "half")
        return OIIO::TypeDesc::HALF;
    if (requested == "uint8")
        return OIIO::TypeDesc::UINT8;
    if (requested == "uint16")
        return OIIO::TypeDesc::UINT16;
    if (format == "openexr")
        return OIIO::TypeDesc::FLOAT;
    if (format == "png" || format == "tiff")
        return OIIO::TypeDesc::UINT16;
    return OIIO::TypeDesc::UINT8;
}

// ---------------------------------------------------------------------------------------------
// OpenColorIO

std::string shipped_config()
{
    const fs::path exe_dir = fs::path(OIIO::Sysutil::this_program_path()).parent_path();
    const fs::path candidates[] = {
        exe_dir / "ocio" / "config.ocio",
        exe_dir / ".." / "share" / "idmatte" / "ocio" / "config.ocio",
        fs::path(IDMATTE_SOURCE_OCIO_CONFIG),
    };
    for (const fs::path& c : candidates)
        if (fs::exists(c))
            return c.string();
    return {};
}

OCIO::ConstConfigRcPtr ocio_config()
{
    static std::once_flag once;
    static OCIO::ConstConfigRcPtr config;
    static std::string error;
    std::call_once(once, [] {
        try {
            const char* env = std::getenv("OCIO");
            if (env && *env) {
                config = OCIO::Config::CreateFromEnv();
            } else {
                const std::string path = shipped_config();
                if (path.empty())
                    error = "no OCIO config: set $OCIO (the shipped config ocio/config.ocio is "
                            "not next to the binary)";
                else
                    config = OCIO::Config::CreateFromFile(path.c_str());
            }
        } catch (const OCIO::Exception& e) {
            error = std::string("cannot load the OCIO config: ") + e.what();
        }
    });
    if (!config)
        throw Error(ErrorKind::Output, "OCIO", error);
    return config;
}

// Processors are immutable and thread-safe: one per target, shared by every frame.
OCIO::ConstCPUProcessorRcPtr display_processor(const std::string& colorspace)
{
    static std::mutex mutex;
    static std::map<std::string, OCIO::ConstCPUProcessorRcPtr> cache;
    std::lock_guard<std::mutex> lock(mutex);
    auto it = cache.find(colorspace);
    if (it != cache.end())
        return it->second;
    OCIO::ConstConfigRcPtr config = ocio_config();
    try {
        OCIO::ConstProcessorRcPtr proc;
        if (colorspace.empty()) {
            const char* display = config->getDefaultDisplay();
            const char* view = config->getDefaultView(display);
            OCIO::DisplayViewTransformRcPtr t = OCIO::DisplayViewTransform::Create();
            t->setSrc(OCIO::ROLE_SCENE_LINEAR);
            t->setDisplay(display);
            t->setView(view);
            proc = config->getProcessor(t);
        } else {
            proc = config->getProcessor(OCIO::ROLE_SCENE_LINEAR, colorspace.c_str());
        }
        return cache[colorspace] = proc->getDefaultCPUProcessor();
    } catch (const OCIO::Exception& e) {
        throw Error(ErrorKind::Output, "OCIO", std::string("colour space '") + colorspace + "': " + e.what());
    }
}

// ---------------------------------------------------------------------------------------------
// Writing one image

// The layer's cryptomatte/<key>/* attributes; a sidecar manifest becomes inline, because the
// sidecar's relative path would not resolve next to the output.
void add_crypto_metadata(OIIO::ParamValueList& attributes, const Layer& layer)
{
    const LayerInfo& info = layer.info();
    const std::string prefix = "cryptomatte/" + info.key + "/";
    attributes.attribute(prefix + "name", info.name);
    if (!info.hash_name.empty())
        attributes.attribute(prefix + "hash", info.hash_name);
    if (!info.conversion.empty())
        attributes.attribute(prefix + "conversion", info.conversion);
    const Manifest& manifest = layer.manifest();
    if (!manifest.empty())
        attributes.attribute(prefix + "manifest", manifest.to_json());
}

// The display transform and layout a picture format needs, then the core's atomic write.
bool write_image(const OIIO::ImageBuf& image, const std::string& path, bool colour,
                 const WriteSettings& settings, const OIIO::ParamValueList& attributes,
                 int nthreads)
{
    std::error_code ec;
    if (settings.kept && fs::exists(path, ec)) {
        settings.kept->push_back(path);
        return false;
    }
    const std::string format = format_for(path);
    if (format.empty())
        throw Error(ErrorKind::Output, path, "cannot write this format");
    const OIIO::ImageBuf* src = &image;
    OIIO::ImageBuf expanded;
    if (format != "openexr") {
        // No data window in these formats: show the display window, black outside the data.
        expanded = OIIO::ImageBufAlgo::crop(image, image.roi_full(), nthreads);
        if (expanded.has_error())
            throw Error(ErrorKind::Output, path, expanded.geterror());
        src = &expanded;
    }
    const OIIO::TypeDesc type = output_type(format, settings.type);
    const bool display_referred = type != OIIO::TypeDesc::FLOAT && type != OIIO::TypeDesc::HALF;
    if (colour && display_referred && settings.colorspace != "none") {
        if (src != &expanded) {
            expanded.copy(image);
            src = &expanded;
        }
        auto cpu = display_processor(settings.colorspace);
        const OIIO::ImageSpec& s = expanded.spec();
        try {
            OCIO::PackedImageDesc desc(expanded.localpixels(), s.width, s.height, s.nchannels);
            cpu->apply(desc);
        } catch (const OCIO::Exception& e) {
            throw Error(ErrorKind::Output, path, std::string("colour transform: ") + e.what());
        }
    }
    WriteImageOptions options;
    options.type = type;
    if (!settings.compression.empty())
        options.compression = settings.compression;
    options.attributes = attributes;
    options.temporary_hooks = registry_hooks();
    idmatte::write_image(*src, path, options);
    return true;
}

// "a.exr" + name -> "a.<name>.exr", or the {name} token replaced.
std::string split_path(const std::string& pattern, const std::string& safe)
{
    const size_t token = pattern.find("{name}");
    if (token != std::string::npos)
        return pattern.substr(0, token) + safe + pattern.substr(token + 6);
    const fs::path p(pattern);
    return (p.parent_path() / (p.stem().string() + "." + safe + p.extension().string())).string();
}

}  // namespace

// ---------------------------------------------------------------------------------------------

void install_signal_handlers()
{
    struct sigaction sa {};
    sa.sa_handler = on_fatal_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    sigaction(SIGHUP, &sa, nullptr);
}

std::string safe_name(const std::string& name, std::map<std::string, int>& used)
{
    std::string s;
    for (unsigned char c : name)
        s += (isalnum(c) || c == '_' || c == '-') ? char(c) : '_';
    if (s.empty())
        s = "unnamed";
    if (isdigit((unsigned char)s[0]) || s[0] == '-')
        s = "_" + s;
    std::string unique = s;
    for (int n = used[s]; used.count(unique) && used[unique] > 0;)
        unique = s + "_" + std::to_string(++n);
    used[s]++;
    used[unique]++;
    return unique;
}

void check_output_path(const std::string& path, ResultKind kind, bool split, bool folder_known)
{
    const std::string ext = extension_of(path);
    const std::string format = format_for(path);
    if (format.empty())
        throw Error(ErrorKind::Usage, path, "cannot write '" + ext
                                   + "' files (use .exr, or .png/.tif/.jpg for pictures)");
    if (kind == ResultKind::Render && format != "openexr")
        throw Error(ErrorKind::Usage, path, "a render is written as .exr");
    if (kind == ResultKind::Decrypt && !split && format != "openexr")
        throw Error(ErrorKind::Usage, path, "--decrypt writes one channel per name: use .exr (or :split=1)");
    if (folder_known) {
        const fs::path folder = fs::path(path).parent_path();
        const std::string shown = folder.empty() ? "." : folder.string();
        std::error_code ec;
        if (!fs::is_directory(folder.empty() ? "." : folder, ec))
            throw Error(ErrorKind::Usage, path, "folder '" + shown + "' does not exist");
        if (::access(shown.c_str(), W_OK | X_OK) != 0)
            throw Error(ErrorKind::Usage, path, "folder '" + shown + "' is not writable");
    }
}

std::string output_format(const std::string& path) { return format_for(path); }

void check_colorspace(const std::string& name)
{
    if (name == "none")
        return;
    try {
        display_processor(name);
    } catch (const Error& e) {
        throw Error(ErrorKind::Usage, "-o:colorspace", e.what());
    }
}

std::vector<std::string> write_result(const Result& r, const std::string& path,
                                      const WriteSettings& settings, int nthreads)
{
    // The header of every output: the core's convention for mattes (or any output of a
    // layer), then what only the command writes.
    const auto header = [&](const std::string* list_text) {
        OIIO::ParamValueList a;
        if (list_text && r.layer)
            set_matte_metadata(a, *r.layer, *list_text);
        else
            set_output_metadata(a, r.layer.get());
        if (settings.keep_metadata && r.layer)
            add_crypto_metadata(a, *r.layer);
        return a;
    };
    switch (r.kind) {
    case ResultKind::Matte:
    case ResultKind::Rgba: {
        OIIO::ParamValueList a = header(&r.list_text);
        if (r.inverted)
            a.attribute("idmatte/inverted", 1);
        if (r.kind == ResultKind::Rgba)
            a.attribute("idmatte/image", "premult");
        if (!write_image(r.image, path, r.kind == ResultKind::Rgba, settings, a, nthreads))
            return {};
        return { path };
    }
    case ResultKind::Color:
        if (!write_image(r.image, path, true, settings, header(nullptr), nthreads))
            return {};
        return { path };
    case ResultKind::Decrypt: break;
    default: throw Error(ErrorKind::Output, path, "nothing to write");
    }

    std::map<std::string, int> used;
    std::vector<std::string> safe;
    for (const SparseMatte& m : r.mattes)
        safe.push_back(safe_name(m.name, used));

    if (r.split) {
        // One matte file per name, each with the entry that selects exactly that name.
        // File names keep UTF-8 names; only channel names need Nuke's ASCII.
        std::vector<std::string> names;
        for (const SparseMatte& m : r.mattes)
            names.push_back(m.name);
        const std::vector<std::string> files = file_names(names);
        std::vector<std::string> written;
        for (size_t i = 0; i < r.mattes.size(); ++i) {
            const std::string out = split_path(path, files[i]);
            const OIIO::ImageBuf img = expand(r.mattes[i], r.region, r.display);
            const std::string entry = format_list({ escape_name(r.mattes[i].name) });
            if (write_image(img, out, false, settings, header(&entry), nthreads))
                written.push_back(out);
        }
        return written;
    }

    // All mattes as channels of one image: cropped mattes are placed into their channels.
    const size_t npixels = size_t(r.region.width()) * size_t(r.region.height());
    const size_t bytes = npixels * r.mattes.size() * sizeof(float);
    if (bytes > (size_t(8) << 30))
        throw Error(ErrorKind::Output, path, std::to_string(r.mattes.size()) + " names x "
                                    + std::to_string(npixels)
                                    + " pixels do not fit in one image; use --decrypt:split=1");
    OIIO::ImageSpec spec(r.region.width(), r.region.height(), int(r.mattes.size()),
                         OIIO::TypeDesc::FLOAT);
    spec.x = r.region.xbegin, spec.y = r.region.ybegin;
    spec.full_x = r.display.xbegin, spec.full_y = r.display.ybegin;
    spec.full_width = r.display.width(), spec.full_height = r.display.height();
    spec.channelnames = safe;
    spec.alpha_channel = -1;
    OIIO::ImageBuf all(spec, OIIO::InitializePixels::Yes);
    for (size_t i = 0; i < r.mattes.size(); ++i) {
        const SparseMatte& m = r.mattes[i];
        if (m.pixels.empty())
            continue;
        OIIO::ROI roi = m.bbox;
        roi.chbegin = int(i), roi.chend = int(i) + 1;
        if (!all.set_pixels(roi, OIIO::TypeDesc::FLOAT, m.pixels.data()))
            throw Error(ErrorKind::Output, path, "cannot assemble channel " + safe[i] + ": " + all.geterror());
    }
    nlohmann::ordered_json channels, manifest;
    for (size_t i = 0; i < r.mattes.size(); ++i) {
        channels[safe[i]] = r.mattes[i].name;
        manifest[r.mattes[i].name] = id_hex(r.mattes[i].id);
    }
    const auto dump = [](const nlohmann::ordered_json& j) {
        return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    };
    OIIO::ParamValueList a = header(nullptr);
    a.attribute("idmatte/channel_names", dump(channels));
    a.attribute("idmatte/manifest", dump(manifest));
    if (!write_image(all, path, false, settings, a, nthreads))
        return {};
    return { path };
}

std::vector<std::string> write_render_output(const Scene& scene, const std::string& path,
                                             int nthreads)
{
    // The sampler writes a set of files (split layers, sidecars), each through a temporary
    // file the registry knows, so a signal removes them all.
    WriteOptions options;
    options.temporary_hooks = registry_hooks();
    try {
        return render_to_file(scene, path, nthreads, options);
    } catch (const Error& e) {
        if (e.kind() == ErrorKind::Output)
            throw;
        throw Error(e.kind(), path, std::string("render failed: ") + e.what());
    }
}

}  // namespace idmatte::cli
