// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Atomic, reproducible image output and the header convention of idmatte's outputs.
#include "output_pvt.h"

#include <idmatte/error.h>
#include <idmatte/file.h>
#include <idmatte/idmatte.h>
#include <idmatte/output.h>
#include <idmatte/sequence.h>
#include <idmatte/suggest.h>

#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <memory>
#include <unistd.h>

namespace idmatte {

namespace fs = std::filesystem;

namespace {

std::string temporary_name(const std::string& final_path)
{
    // The pid keeps concurrent processes apart, the counter concurrent writes of one.
    static std::atomic<unsigned> counter { 0 };
    const fs::path p(final_path);
    const std::string tag = ".tmp-" + std::to_string(long(::getpid())) + "-"
                            + std::to_string(counter++);
    return (p.parent_path() / ("." + p.stem().string() + tag + p.extension().string()))
        .string();
}

// The folder a file goes into must exist and be writable. A folder that changes per frame or
// per name ("out.####/", "{name}/") is checked by the write of each file, where it is known.
void check_folder(const std::string& path)
{
    const fs::path folder = fs::path(path).parent_path();
    const std::string shown = folder.empty() ? "." : folder.string();
    if (PathPattern(shown).has_frame() || shown.find("{name}") != std::string::npos)
        return;
    std::error_code ec;
    if (!fs::is_directory(shown, ec))
        throw Error(ErrorKind::Output, path, fs::exists(shown, ec)
                                                 ? "'" + shown + "' is not a folder"
                                                 : "folder '" + shown + "' does not exist");
    if (::access(shown.c_str(), W_OK | X_OK) != 0)
        throw Error(ErrorKind::Output, path, "folder '" + shown + "' is not writable");
}

// The type and codec the role needs. Ids are float bits: any conversion (half, integers) or a
// lossy codec turns them into other ids; coverage must come back as written too.
void check_role(const std::string& path, ImageRole role, const std::string& format,
                const WriteImageOptions& options)
{
    const OIIO::TypeDesc type = options.type;
    const bool integer = type == OIIO::TypeDesc::UINT8 || type == OIIO::TypeDesc::UINT16;
    if (format == "openexr" && integer)
        throw Error(ErrorKind::Output, path, std::string("EXR holds no ") + type.c_str()
                                                 + ": use float or half (or a .png/.tif output)");
    if (role == ImageRole::Ids) {
        if (format != "openexr")
            throw Error(ErrorKind::Output, path, "holds ids (a keyable image keeps the id in channel "
                                                 "B): only a float .exr keeps them; for a "
                                                 "picture, write a preview");
        if (type != OIIO::TypeDesc::UNKNOWN && type != OIIO::TypeDesc::FLOAT)
            throw Error(ErrorKind::Output, path, std::string("holds ids (a keyable image keeps the id "
                                                             "in channel B), which ")
                                                     + type.c_str() + " cannot hold: write float");
    }
    if (format == "openexr" && !options.compression.empty()) {
        if (role == ImageRole::Data || role == ImageRole::Ids)
            exact_exr_compression(options.compression, path);
        else
            parse_exr_compression(options.compression, path);
    }
}

}  // namespace

TemporaryFile::TemporaryFile(std::string final_path, TemporaryFileHooks hooks)
    : m_final(std::move(final_path)), m_temp(temporary_name(m_final)), m_hooks(std::move(hooks))
{
    if (m_hooks.track)
        m_token = m_hooks.track(m_temp);
    m_live = true;
}

TemporaryFile::~TemporaryFile()
{
    if (m_live) {
        std::error_code ec;
        fs::remove(m_temp, ec);
        forget();
    }
}

void TemporaryFile::forget()
{
    m_live = false;
    if (m_hooks.forget)
        m_hooks.forget(m_token);
}

std::string TemporaryFile::final_named(std::string message) const
{
    return OIIO::Strutil::replace(message, m_temp, m_final, true);
}

void TemporaryFile::commit()
{
    std::error_code ec;
    fs::rename(m_temp, m_final, ec);
    if (ec)
        throw Error(ErrorKind::Output, m_final, "cannot rename the finished file into place: " + ec.message());
    forget();
}

ExrCompression parse_exr_compression(std::string_view text, std::string_view context)
{
    static const std::vector<std::string> lossless = { "none", "rle", "zips", "zip", "piz" };
    static const std::vector<std::string> lossy = { "pxr24", "b44", "b44a", "dwaa", "dwab" };
    const size_t colon = text.find(':');
    ExrCompression c;
    c.name = OIIO::Strutil::lower(text.substr(0, colon));
    c.level = colon == std::string_view::npos ? std::string() : std::string(text.substr(colon + 1));
    c.lossy = std::count(lossy.begin(), lossy.end(), c.name) > 0;
    if (!c.lossy && !std::count(lossless.begin(), lossless.end(), c.name)) {
        std::vector<std::string> all = lossless;
        all.insert(all.end(), lossy.begin(), lossy.end());
        throw Error(ErrorKind::Usage, context, "unknown EXR compression '" + c.name + "'"
                                                   + did_you_mean(c.name, all) + " (known: "
                                                   + OIIO::Strutil::join(all, ", ") + ")");
    }
    if (colon != std::string_view::npos) {
        // A level OpenImageIO would ignore (or misread) must not pass silently.
        const bool zlib = c.name == "zip" || c.name == "zips";
        const bool dwa = c.name == "dwaa" || c.name == "dwab";
        const bool ok = zlib ? OIIO::Strutil::string_is_int(c.level)
                                   && OIIO::Strutil::stoi(c.level) >= 1
                                   && OIIO::Strutil::stoi(c.level) <= 9
                             : dwa && OIIO::Strutil::string_is_float(c.level)
                                   && OIIO::Strutil::stof(c.level) > 0.f;
        if (!ok)
            throw Error(ErrorKind::Usage, context,
                        zlib  ? "the zip level is 1 to 9 (1: fastest to write)"
                        : dwa ? "the dwa level is a positive number (default 45)"
                              : "'" + c.name + "' takes no level");
    }
    return c;
}

ExrCompression exact_exr_compression(std::string_view text, std::string_view context)
{
    ExrCompression c = parse_exr_compression(text, context);
    if (c.lossy)
        throw Error(ErrorKind::Usage, context, "compression '" + std::string(text)
                                                   + "' is lossy: ids and coverage must stay "
                                                     "exact (use zip, zips, piz, rle or none)");
    return c;
}

std::string output_format(const std::string& path)
{
    auto out = OIIO::ImageOutput::create(path);
    OIIO::geterror();  // clear the error a failed create leaves behind
    return out ? std::string(out->format_name()) : std::string();
}

void check_output(const std::string& path, ImageRole role, const WriteImageOptions& options)
{
    std::error_code ec;
    if (fs::is_directory(path, ec))
        throw Error(ErrorKind::Output, path, "is a directory: give a file name in it (e.g. "
                                             + (fs::path(path) / "matte.exr").string() + ")");
    const std::string format = output_format(path);
    if (format.empty()) {
        const std::string ext = OIIO::Strutil::lower(fs::path(path).extension().string());
        throw Error(ErrorKind::Output, path,
                    (ext.empty() ? std::string("has no extension")
                                 : "cannot write '" + ext + "' files")
                        + " (use .exr, or .png/.tif/.jpg for pictures)");
    }
    check_role(path, role, format, options);
    check_folder(path);
    for (const std::string& input : options.protect)
        if (!input.empty() && same_file(path, input))
            throw Error(ErrorKind::Output, path,
                        "is also an input: refusing to overwrite the input file");
}

void check_output_channels(const std::string& path, int nchannels)
{
    if (nchannels <= 4)
        return;
    const std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(path);
    if (out && !out->supports("nchannels"))
        throw Error(ErrorKind::Output, path,
                    "a " + std::string(out->format_name()) + " file holds at most 4 channels "
                        "(R, G, B, A), the image has " + std::to_string(nchannels) + ": use .exr");
}

void write_image(const OIIO::ImageBuf& image, const std::string& path,
                 const WriteImageOptions& options)
{
    check_output(path, ImageRole::Colour, options);
    check_output_channels(path, image.nchannels());
    pvt::write_checked_image(image, path, options);
}

void pvt::write_checked_image(const OIIO::ImageBuf& image, const std::string& path,
                              const WriteImageOptions& options)
{
    std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(path);
    if (!out)
        throw Error(ErrorKind::Output, path, "cannot write this format: " + OIIO::geterror());

    OIIO::ImageSpec spec = image.spec();
    if (options.type != OIIO::TypeDesc::UNKNOWN)
        spec.set_format(options.type);
    if (!options.compression.empty() && std::string(out->format_name()) == "openexr") {
        // Checked here too (a host may call this directly), and spelled as OpenImageIO reads it.
        spec.attribute("compression", parse_exr_compression(options.compression, path).text());
    }
    for (const OIIO::ParamValue& p : options.attributes)
        spec.extra_attribs.add_or_replace(p, false);
    // OpenEXR and TIFF writers stamp the current time unless DateTime is set; an empty one
    // writes none.
    if (!options.stamp_datetime && !spec.find_attribute("DateTime"))
        spec.attribute("DateTime", "");

    TemporaryFile temp(path, options.temporary_hooks);  // outlives `out`: closed, then removed
    bool ok = out->open(temp.path(), spec);
    if (ok)
        ok = image.write(out.get());
    if (ok)
        ok = out->close();
    if (!ok) {
        std::string message = out->geterror();
        if (message.empty())
            message = image.geterror();
        throw Error(ErrorKind::Output, path, "cannot write: "
                                                 + (message.empty() ? "unknown error"
                                                                    : temp.final_named(message)));
    }
    out.reset();
    temp.commit();
}

}  // namespace idmatte
