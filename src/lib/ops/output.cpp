// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Atomic, reproducible image output and the header convention of idmatte's outputs.
#include <idmatte/error.h>
#include <idmatte/file.h>
#include <idmatte/idmatte.h>
#include <idmatte/output.h>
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

}  // namespace

bool same_file(const std::string& a, const std::string& b)
{
    std::error_code ec;
    return fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec);
}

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

void write_image(const OIIO::ImageBuf& image, const std::string& path,
                 const WriteImageOptions& options)
{
    if (!options.protect.empty() && same_file(path, options.protect))
        throw Error(ErrorKind::Output, path, "refusing to overwrite the input file");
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
        throw Error(ErrorKind::Output, path, "cannot write: " + (message.empty() ? "unknown error" : message));
    }
    out.reset();
    temp.commit();
}

}  // namespace idmatte
