// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Writing results through the core (write.h), the checks of output paths made while planning,
// and the registry of the temporary files the core's atomic writes (output.h) create, which a
// signal handler removes.
#include "cli.h"

#include <atomic>
#include <csignal>
#include <filesystem>
#include <cstring>
#include <unistd.h>

namespace idmatte::cli {
namespace fs = std::filesystem;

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

ImageRole output_role(ResultKind kind, bool keyable)
{
    switch (kind) {
    case ResultKind::Color: return keyable ? ImageRole::Ids : ImageRole::Colour;
    case ResultKind::Rgba: return ImageRole::PremultipliedColour;
    case ResultKind::Render: return ImageRole::Ids;
    case ResultKind::Layers: return ImageRole::Ids;  // authored crypto layers
    default: return ImageRole::Data;
    }
}

void check_output_path(const PlanState& ps, const Step& step, const std::string& type)
{
    const std::string& path = step.arg;
    const bool split = ps.kind == ResultKind::Decrypt && ps.split;
    WriteImageOptions options;
    options.type = type == "default" ? OIIO::TypeDesc::UNKNOWN : OIIO::TypeDesc(type);
    if (auto it = step.mods.find("compression"); it != step.mods.end())
        options.compression = it->second;
    options.protect = ps.inputs;
    try {
        // A split decrypt writes a matte per name: the pattern is checked as one of them.
        check_output(split ? split_path(path, "name") : path,
                     output_role(ps.kind, ps.keyable), options);
    } catch (const Error& e) {
        throw Error(ErrorKind::Usage, e.context(), e.message());  // found while planning
    }
    const std::string format = output_format(path);
    if (ps.kind == ResultKind::Render && format != "openexr")
        throw Error(ErrorKind::Usage, path, "a render is written as .exr");
    if (ps.kind == ResultKind::Decrypt && !split && format != "openexr")
        throw Error(ErrorKind::Usage, path, "--decrypt writes one channel per name: use .exr (or :split=1)");
}

void check_colorspace(const std::string& name)
{
    if (name == "none")
        return;
    try {
        idmatte::check_colorspace(name);
    } catch (const Error& e) {
        throw Error(ErrorKind::Usage, "-o:colorspace", e.what());
    }
}

namespace {

// Authored layers (merge, encrypt, pack) and their beauty, as one EXR.
std::vector<std::string> write_authored(const Result& r, const std::string& path,
                                        const WriteSettings& settings, int nthreads)
{
    std::error_code ec;
    if (settings.kept && fs::exists(path, ec)) {
        settings.kept->push_back(path);
        return {};
    }
    WriteLayersOptions options;
    if (!settings.compression.empty())
        options.compression = settings.compression;
    options.temporary_hooks = registry_hooks();
    options.nthreads = nthreads;
    options.names = r.names;
    options.attributes = r.attributes;
    write_layers(path, r.layers, r.beauty, options);
    return { path };
}

}  // namespace

std::vector<std::string> write_result(const Result& r, const std::string& path,
                                      const WriteSettings& settings, int nthreads)
{
    if (r.kind == ResultKind::Layers)
        return write_authored(r, path, settings, nthreads);
    if (r.kind == ResultKind::None || r.kind == ResultKind::Render
        || (!r.layer && r.kind != ResultKind::Color))
        throw Error(ErrorKind::Output, path, "nothing to write");
    OutputOptions options;
    options.keep_metadata = settings.keep_metadata;
    options.colorspace = settings.colorspace;
    options.type = settings.type.empty() ? OIIO::TypeDesc::UNKNOWN : OIIO::TypeDesc(settings.type);
    if (!settings.compression.empty())
        options.compression = settings.compression;
    options.kept = settings.kept;
    options.protect = settings.protect;
    options.temporary_hooks = registry_hooks();
    options.nthreads = nthreads;
    if (r.inverted)
        options.attributes.attribute("idmatte/inverted", 1);
    try {
        bool written = false;
        switch (r.kind) {
        case ResultKind::Matte:
            written = write_matte(r.image, *r.layer, r.list_text, path, options);
            break;
        case ResultKind::Rgba:
            written = write_premultiplied(r.image, *r.layer, r.list_text, path, options);
            break;
        case ResultKind::Color:
            if (r.layer) {
                written = r.ids ? write_keyable(r.image, *r.layer, path, options)
                                : write_colour(r.image, *r.layer, path, options);
            } else {
                written = write_unlayered_colour(r.image, path, options);  // a graph's output
            }
            break;
        default:
            return write_decrypt(r.mattes, r.region, r.display, *r.layer, path, r.split, options);
        }
        return written ? std::vector<std::string> { path } : std::vector<std::string> {};
    } catch (const Error& e) {
        // A failure while writing is an output error, whatever the layer below called it
        // (the colour config, a channel that does not assemble), except for a usage error and
        // a result too large for the machine (resource).
        if (e.kind() == ErrorKind::Output || e.kind() == ErrorKind::Usage
            || e.kind() == ErrorKind::Resource)
            throw;
        throw Error(ErrorKind::Output, e.context(), e.message());
    }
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
