// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Layer: one crypto layer of a file, its manifest (inline or sidecar, under the sidecar path
// rules) and the one place that reads rank pixels from disk.
#include "../file/exr_input_pvt.h"

#include <idmatte/error.h>
#include <idmatte/file.h>

#include <OpenImageIO/imagebufalgo_util.h>
#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

namespace fs = std::filesystem;

namespace idmatte {

using pvt::in_quotes;
using pvt::open_exr;

const char* manifest_source_name(ManifestSource source)
{
    switch (source) {
    case ManifestSource::Inline: return "inline";
    case ManifestSource::Sidecar: return "sidecar";
    default: return "none";
    }
}

namespace {

// Sidecar manifests are named by files we may have been sent: only a plain relative path to a
// .json inside the EXR's folder is followed, never anything that could reach elsewhere.
std::string check_sidecar_path(std::string_view rel)
{
    if (rel.empty())
        return "sidecar manifest path is empty";
    if (rel.find('\\') != std::string_view::npos)
        return "sidecar manifest path " + in_quotes(rel) + " contains a backslash; refused";
    if (rel.front() == '/')
        return "sidecar manifest path " + in_quotes(rel) + " is absolute; refused";
    if (rel.size() < 5 || rel.substr(rel.size() - 5) != ".json")
        return "sidecar manifest path " + in_quotes(rel) + " is not a .json file; refused";
    for (std::string_view part : OIIO::Strutil::splitsv(rel, "/")) {
        if (part == "..")
            return "sidecar manifest path " + in_quotes(rel) + " contains '..'; refused";
        if (part == ".")
            return "sidecar manifest path " + in_quotes(rel) + " contains './'; refused";
    }
    return {};
}

}  // namespace

// --------------------------------------------------------------------------------------------
// Layer

Layer::Layer(std::string file_path, OIIO::ImageSpec spec, LayerInfo info)
    : m_path(std::move(file_path)), m_spec(std::move(spec)), m_info(std::move(info))
{
    const std::string ctx = context();
    try {
        m_hash = parse_hash_kind(m_info.hash_name.empty() ? "MurmurHash3_32" : m_info.hash_name,
                                 ctx);
    } catch (const Error& e) {
        m_problem = e.what();
    }
    if (m_info.hash_name.empty())
        m_header_warnings.push_back(ctx + ": no hash metadata; assuming MurmurHash3_32");
    if (!m_info.conversion.empty() && m_info.conversion != "uint32_to_float32" && m_problem.empty())
        m_problem = ctx + ": unsupported conversion " + in_quotes(m_info.conversion)
                    + " (expected uint32_to_float32)";
    if (m_info.ranks.empty() && m_problem.empty())
        m_problem = ctx + ": declared in metadata but the file has no channels " + in_quotes(name() + "00.r")
                    + " etc.";
    for (const RankChannels& r : m_info.ranks) {
        const OIIO::TypeDesc t = m_spec.channelformat(r.id);
        if (t != OIIO::TypeDesc::FLOAT && m_problem.empty())
            m_problem = ctx + ": id channel " + in_quotes(m_spec.channelnames[r.id]) + " is "
                        + t.c_str()
                        + "; ids are 32-bit float bit patterns and do not survive other types"
                          " (the file is corrupt)";
    }
    if (!m_problem.empty())
        m_header_warnings.push_back(m_problem);
}

std::string Layer::context() const { return m_path + ": layer " + in_quotes(m_info.name); }

OIIO::ROI Layer::data_window() const
{
    return OIIO::ROI(m_spec.x, m_spec.x + m_spec.width, m_spec.y, m_spec.y + m_spec.height);
}

OIIO::ROI Layer::display_window() const
{
    return OIIO::ROI(m_spec.full_x, m_spec.full_x + m_spec.full_width, m_spec.full_y,
                     m_spec.full_y + m_spec.full_height);
}

std::vector<std::string> Layer::channel_names() const
{
    std::vector<std::string> names;
    for (const RankChannels& r : m_info.ranks) {
        names.push_back(m_spec.channelnames[r.id]);
        names.push_back(m_spec.channelnames[r.coverage]);
    }
    return names;
}

std::string Layer::id_channel_type() const
{
    if (m_info.ranks.empty())
        return "none";
    return m_spec.channelformat(m_info.ranks.front().id).c_str();
}

ManifestSource Layer::manifest_source() const
{
    if (!m_info.sidecar.empty())
        return ManifestSource::Sidecar;
    if (!m_info.inline_manifest.empty())
        return ManifestSource::Inline;
    return ManifestSource::None;
}

std::string Layer::sidecar_path() const
{
    if (m_info.sidecar.empty())
        return {};
    const fs::path folder = fs::path(m_path).parent_path();
    return (folder / m_info.sidecar).string();
}

void Layer::load_manifest() const
{
    const std::string ctx = context();
    std::string text;
    if (!m_info.sidecar.empty()) {
        if (std::string why = check_sidecar_path(m_info.sidecar); !why.empty()) {
            m_manifest_error = ctx + ": " + why;
            return;
        }
        const fs::path folder = fs::path(m_path).parent_path();
        const fs::path full = folder / m_info.sidecar;
        std::error_code ec;
        const fs::path real = fs::weakly_canonical(full, ec);
        const fs::path real_folder = fs::weakly_canonical(folder.empty() ? "." : folder, ec);
        const auto rel = real.lexically_relative(real_folder);
        if (rel.empty() || *rel.begin() == "..") {
            m_manifest_error = ctx + ": sidecar manifest " + in_quotes(m_info.sidecar)
                               + " resolves outside the file's folder (symlink); refused";
            return;
        }
        // Only a regular file (a FIFO would block forever, a device never ends), read through the
        // path just checked (no window for a symlink swap), and of a size a manifest can have.
        constexpr uintmax_t max_sidecar_bytes = uintmax_t(1) << 30;
        if (!fs::is_regular_file(real, ec)) {
            m_manifest_warnings.push_back(ctx + ": sidecar manifest " + full.string()
                                          + " is missing or not a regular file; names are still hashed");
            return;
        }
        if (fs::file_size(real, ec) > max_sidecar_bytes) {
            m_manifest_warnings.push_back(ctx + ": sidecar manifest " + full.string()
                                          + " is larger than 1 GiB; ignored, names are still hashed");
            return;
        }
        std::ifstream in(real, std::ios::binary);
        if (!in) {
            m_manifest_warnings.push_back(ctx + ": sidecar manifest " + full.string()
                                          + " cannot be read; names are still hashed");
            return;
        }
        std::ostringstream ss;
        ss << in.rdbuf();
        text = ss.str();
    } else if (!m_info.inline_manifest.empty()) {
        text = m_info.inline_manifest;
    } else {
        return;
    }
    try {
        m_manifest = Manifest::parse(text, ctx, &m_manifest_warnings);
    } catch (const Error& e) {
        m_manifest_warnings.push_back(std::string(e.what()) + "; names are still hashed");
    }
    for (const auto& group : m_manifest.collisions())
        m_manifest_warnings.push_back(ctx + ": manifest names "
                                      + OIIO::Strutil::join(group, ", ")
                                      + " share one id (hash collision): their mattes are equal");
}

const Manifest& Layer::manifest() const
{
    std::call_once(m_manifest_once, [this] { load_manifest(); });
    if (!m_manifest_error.empty())
        throw Error(m_manifest_error);
    return m_manifest;
}

std::vector<std::string> Layer::warnings() const
{
    std::call_once(m_manifest_once, [this] { load_manifest(); });
    std::vector<std::string> all = m_header_warnings;
    if (!m_manifest_error.empty())
        all.push_back(m_manifest_error);
    all.insert(all.end(), m_manifest_warnings.begin(), m_manifest_warnings.end());
    return all;
}

void Layer::check_decodable() const
{
    if (!m_problem.empty())
        throw Error(m_problem);
}

std::shared_ptr<const RankImage> Layer::ranks(int nthreads) const
{
    std::lock_guard<std::mutex> lock(m_ranks_mutex);
    if (m_ranks)
        return m_ranks;
    check_decodable();
    const std::string ctx = context();

    // One contiguous channel range covers every rank channel (OIIO reads ranges only).
    int chbegin = m_spec.nchannels, chend = 0;
    for (const RankChannels& r : m_info.ranks) {
        chbegin = std::min({ chbegin, r.id, r.coverage });
        chend = std::max({ chend, r.id + 1, r.coverage + 1 });
    }
    const int nch = chend - chbegin;
    const OIIO::ROI roi = data_window();
    const size_t npixels = size_t(roi.width()) * size_t(roi.height());
    const int depth = this->depth();

    // A header can claim any size. Refuse more than the machine's memory up front (Linux would
    // grant it and kill the process on first touch), and turn any other failed allocation into
    // an error that names the layer (std::bad_alloc names nothing).
    const size_t needed = npixels * (size_t(nch) * sizeof(float) + size_t(depth) * sizeof(RankSample));
    const auto too_large = [&] {
        return Error(ctx, "data window " + std::to_string(roi.width()) + "x"
                              + std::to_string(roi.height()) + " is too large to decode ("
                              + std::to_string(needed >> 20) + " MiB)");
    };
    const long pages = ::sysconf(_SC_PHYS_PAGES), page_size = ::sysconf(_SC_PAGE_SIZE);
    if (pages > 0 && page_size > 0 && needed / size_t(page_size) > size_t(pages))
        throw too_large();
    std::vector<float> raw;
    std::vector<RankSample> samples;
    try {
        raw.resize(npixels * size_t(nch));
        samples.resize(npixels * size_t(depth));
    } catch (const std::bad_alloc&) {
        throw too_large();
    }
    std::string open_error;
    auto in = open_exr(m_path, open_error);
    if (!in)
        throw Error(m_path, "cannot open: " + open_error);
    // Floats read as float are bit copies, so ids come through intact; only coverage channels
    // stored as half are converted, which is what we want for them.
    const bool ok = in->read_image(m_info.subimage, 0, chbegin, chend, OIIO::TypeDesc::FLOAT,
                                   raw.data());
    std::string err = in->geterror();
    if (!ok)
        throw Error(ctx, "cannot read pixels: "
                             + (err.empty() ? std::string("unknown error") : err));

    std::vector<std::pair<int, int>> offsets;
    for (const RankChannels& r : m_info.ranks)
        offsets.emplace_back(r.id - chbegin, r.coverage - chbegin);
    OIIO::parallel_for(int64_t(0), int64_t(roi.height()), [&](int64_t row) {
        const size_t first = size_t(row) * size_t(roi.width());
        for (size_t p = first, end = first + size_t(roi.width()); p < end; ++p) {
            const float* src = raw.data() + p * size_t(nch);
            RankSample* dst = samples.data() + p * size_t(depth);
            for (int k = 0; k < depth; ++k) {
                dst[k].id = float_to_id(src[offsets[size_t(k)].first]);
                dst[k].coverage = src[offsets[size_t(k)].second];
            }
        }
    }, OIIO::paropt(nthreads));
    m_ranks = std::make_shared<const RankImage>(roi, display_window(), depth, std::move(samples));
    return m_ranks;
}

Selection Layer::select(const std::vector<std::string>& entries,
                        std::vector<std::string>* unmatched) const
{
    check_decodable();
    return Selection::resolve(entries, manifest(), m_hash, unmatched);
}

Selection Layer::select(std::string_view list_text, std::vector<std::string>* unmatched) const
{
    return select(parse_list(list_text), unmatched);
}

}  // namespace idmatte
