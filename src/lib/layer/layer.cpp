// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Layer: one crypto layer of a file, its manifest (inline or sidecar, under the sidecar path
// rules) and its ranks: from memory, or decoded from disk (rank_decode.cpp) through the cache.
#include "../file/discovery_pvt.h"
#include "../file/exr_input_pvt.h"
#include "../memory_pvt.h"
#include "rank_decode_pvt.h"

#include <idmatte/cache.h>
#include <idmatte/error.h>
#include <idmatte/layer.h>

#include <OpenImageIO/imagebufalgo_util.h>
#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <utility>

#include <fcntl.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace idmatte {

using pvt::in_quotes;
using pvt::roi_text;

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

Layer::Layer(std::string file_path, OIIO::ImageSpec spec, LayerInfo info, FileIdentity identity)
    : m_path(std::move(file_path)), m_identity(std::move(identity)), m_spec(std::move(spec)),
      m_info(std::move(info))
{
    const std::string ctx = context();
    try {
        m_hash = parse_hash_kind(m_info.hash_name.empty() ? "MurmurHash3_32" : m_info.hash_name,
                                 ctx);
    } catch (const Error& e) {
        m_problem = e.message();
    }
    if (m_info.hash_name.empty())
        m_header_warnings.push_back(ctx + ": no hash metadata; assuming MurmurHash3_32");
    if (!m_info.conversion.empty() && m_info.conversion != "uint32_to_float32" && m_problem.empty())
        m_problem = "unsupported conversion " + in_quotes(m_info.conversion)
                    + " (expected uint32_to_float32)";
    if (m_info.ranks.empty() && m_problem.empty())
        m_problem = "declared in metadata but the file has no channels " + in_quotes(name() + "00.r")
                    + " etc.";
    for (const RankChannels& r : m_info.ranks) {
        const OIIO::TypeDesc t = m_spec.channelformat(r.id);
        if (t != OIIO::TypeDesc::FLOAT && m_problem.empty())
            m_problem = "id channel " + in_quotes(m_spec.channelnames[r.id]) + " is "
                        + t.c_str()
                        + "; ids are 32-bit float bit patterns and do not survive other types"
                          " (the file is corrupt)";
    }
    if (!m_problem.empty())
        m_header_warnings.push_back(ctx + ": " + m_problem);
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
    if (m_info.inline_manifest && !m_info.inline_manifest->empty())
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
    if (!m_info.sidecar.empty()) {
        if (std::string why = check_sidecar_path(m_info.sidecar); !why.empty()) {
            m_manifest_error = why;
            return;
        }
        const fs::path folder = fs::path(m_path).parent_path();
        const fs::path full = folder / m_info.sidecar;
        std::error_code ec;
        // A missing sidecar (a render copied without it) only costs the names: ids are hashed.
        if (!fs::exists(full, ec)) {
            m_manifest_warnings.push_back(ctx + ": sidecar manifest " + in_quotes(m_info.sidecar)
                                          + " not found; names are still hashed");
            return;
        }
        const fs::path real = fs::canonical(full, ec);
        const fs::path real_folder = fs::canonical(folder.empty() ? "." : folder, ec);
        const auto rel = real.lexically_relative(real_folder);
        if (rel.empty() || *rel.begin() == "..") {
            m_manifest_error = "sidecar manifest " + in_quotes(m_info.sidecar)
                               + " resolves outside the file's folder (symlink); refused";
            return;
        }
        // Read through the path just checked (no window for a symlink swap).
        try {
            m_manifest = Manifest::read_file(real.string(), &m_manifest_warnings);
        } catch (const Error& e) {
            m_manifest_warnings.push_back(ctx + ": sidecar manifest " + full.string() + ": "
                                          + e.message() + "; names are still hashed");
            return;
        }
    } else if (m_info.inline_manifest && !m_info.inline_manifest->empty()) {
        // Through the cache, by content: the frames of a sequence share one parse.
        try {
            auto parsed = Cache::shared()->manifest(m_info.inline_manifest);
            m_manifest = parsed->manifest;
            for (const std::string& w : parsed->warnings)
                m_manifest_warnings.push_back(ctx + w);
        } catch (const Error& e) {
            m_manifest_warnings.push_back(ctx + ": " + e.message() + "; names are still hashed");
        }
    } else {
        return;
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
        throw Error(ErrorKind::Format, context(), m_manifest_error);
    return m_manifest;
}

std::vector<std::string> Layer::warnings() const
{
    std::call_once(m_manifest_once, [this] { load_manifest(); });
    std::vector<std::string> all = m_header_warnings;
    if (!m_manifest_error.empty())
        all.push_back(context() + ": " + m_manifest_error);
    all.insert(all.end(), m_manifest_warnings.begin(), m_manifest_warnings.end());
    return all;
}

void Layer::check_decodable() const
{
    if (!m_problem.empty())
        throw Error(ErrorKind::Format, context(), m_problem);
}

namespace {

// The cache key of a layer's ranks over a region: the part, the name (length-prefixed: names
// may hold any character) and the region.
std::string ranks_key(const Layer& layer, const OIIO::ROI& roi)
{
    return layer.identity().fingerprint() + "\n" + std::to_string(layer.subimage()) + "\n"
           + std::to_string(layer.name().size()) + ":" + layer.name() + "\n"
           + std::to_string(roi.xbegin) + "," + std::to_string(roi.xend) + ","
           + std::to_string(roi.ybegin) + "," + std::to_string(roi.yend);
}

// `roi` of `ranks` (which holds it) as ranks of their own.
std::shared_ptr<const RankImage> crop(const RankImage& ranks, const OIIO::ROI& roi)
{
    const size_t depth = size_t(ranks.depth()), w = size_t(roi.width());
    Plane<uint32_t> ids(size_t(roi.npixels()) * depth);
    Plane<float> coverage(ids.size());
    for (int y = roi.ybegin; y < roi.yend; ++y) {
        const size_t row = size_t(y - roi.ybegin) * w * depth;
        std::copy_n(ranks.ids(roi.xbegin, y), w * depth, ids.data() + row);
        std::copy_n(ranks.coverage(roi.xbegin, y), w * depth, coverage.data() + row);
    }
    return std::make_shared<const RankImage>(roi, ranks.display_window(), ranks.depth(),
                                             std::move(ids), std::move(coverage), ranks.context());
}

// Threads for OpenEXR's decompression when the caller leaves it to us: OpenImageIO's
// "exr_threads" (0 means its "threads", -1 none), so one setting governs every EXR read.
// One thread asked for is the calling thread alone (OpenEXR's 0): a count of 1 would hand
// every block to the process-wide pool's one worker and wait, and frames decoded in parallel,
// each with nthreads 1, would all queue on that worker (the CLI's and jobs' frame loops).
int exr_threads(int nthreads)
{
    if (nthreads == 1)
        return 0;
    if (nthreads > 0)
        return nthreads;
    int n = 0;
    OIIO::getattribute("exr_threads", n);
    if (n < 0)
        return 0;
    if (n == 0)
        OIIO::getattribute("threads", n);
    return std::max(n, 1);
}

struct Descriptor {
    int fd = -1;
    Descriptor() = default;
    Descriptor(Descriptor&& o) noexcept : fd(std::exchange(o.fd, -1)) {}
    Descriptor(const Descriptor&) = delete;
    ~Descriptor()
    {
        if (fd >= 0)
            ::close(fd);
    }
};

// A descriptor whose identity is the one the headers were read with: a file replaced since
// would give pixels that do not match them.
Descriptor open_checked(const std::string& path, const FileIdentity& identity)
{
    Descriptor file;
    file.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (file.fd < 0)
        throw Error(ErrorKind::Input, path, std::string("cannot open: ") + std::strerror(errno));
    if (!identity.path.empty() && FileIdentity::of_descriptor(file.fd, path) != identity)
        throw Error(ErrorKind::Input, path, "changed on disk since it was opened (re-rendered?); open it again");
    return file;
}

// Why the rank decoder failed on `path`: a file cut short says where its offset table points
// past the end (OpenEXR itself says only "Unable to query scanline information"), anything
// else keeps OpenEXR's words.
std::string decode_failure(const std::string& path, const char* what)
{
    std::string cut;
    try {
        cut = pvt::truncation_problem(path, pvt::scan_exr_headers(path, false).table);
    } catch (const std::exception&) {
        // the header cannot be walked either: OpenEXR's words are all there is
    }
    const std::string prefix = "truncated: ";
    if (cut.compare(0, prefix.size(), prefix) == 0)
        return cut.substr(prefix.size());
    return what;
}

// Run `f` (the rank decoder of `path`), turning what OpenEXR throws into an Error naming the
// layer. A std::bad_alloc passes through: the caller knows what it was allocating.
template<class F> auto decoding(const std::string& context, const std::string& path, F f) -> decltype(f())
{
    try {
        return f();
    } catch (const std::bad_alloc&) {
        throw;
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(ErrorKind::Format, context, "cannot read pixels: the file is truncated or corrupt ("
                                                    + decode_failure(path, e.what()) + ")");
    }
}

}  // namespace

LayerRef Layer::from_imagebuf(const OIIO::ImageBuf& buf, std::string_view name)
{
    const std::string path = buf.name().empty() ? std::string("ImageBuf") : std::string(buf.name());
    if (!buf.initialized())
        throw Error(ErrorKind::Usage, path, "the ImageBuf holds no image");
    OIIO::ImageSpec spec = buf.spec();  // reads the header of a buffer backed by a file
    if (buf.has_error())
        throw Error(ErrorKind::Input, path, "cannot read: " + buf.geterror());
    // Ids that were half in the file are gone even if the buffer holds floats: judge the
    // channels by the types they were stored with.
    const OIIO::ImageSpec& native = buf.nativespec();
    if (native.nchannels == spec.nchannels && native.format != OIIO::TypeDesc::UNKNOWN
        && spec.channelformats.empty()) {
        spec.channelformats.clear();
        for (int c = 0; c < native.nchannels; ++c) {
            const OIIO::TypeDesc stored = native.channelformat(c);
            spec.channelformats.push_back(stored.size() < spec.format.size() ? stored : spec.format);
        }
    }
    std::vector<std::string> warnings;
    const std::vector<LayerRef> layers = pvt::discover_layers(path, { spec }, {}, warnings);
    const LayerRef found = pvt::find_one_layer(layers, name, path);
    LayerInfo info = found->info();
    info.subimage = std::max(0, buf.subimage());
    if (buf.name().empty() && !info.sidecar.empty()) {
        warnings.push_back(found->context() + ": sidecar manifest " + in_quotes(info.sidecar)
                           + " not followed: the ImageBuf names no file to find it next to");
        info.sidecar.clear();
    }
    auto layer = std::make_shared<Layer>(path, spec, std::move(info));
    if (!layer->m_problem.empty() && buf.spec().format != OIIO::TypeDesc::FLOAT) {
        // The buffer's own type lost the ids (an image read as half or 8-bit), not the file.
        const std::string shown = layer->context() + ": " + layer->m_problem;
        layer->m_problem = "the ImageBuf holds its pixels as " + std::string(buf.spec().format.c_str())
                           + "; ids are 32-bit float bit patterns and do not survive other types"
                             " (read the image as float, or open the file)";
        std::replace(layer->m_header_warnings.begin(), layer->m_header_warnings.end(), shown,
                     layer->context() + ": " + layer->m_problem);
    }
    layer->m_header_warnings.insert(layer->m_header_warnings.begin(), warnings.begin(),
                                    warnings.end());
    if (!layer->m_problem.empty())
        return layer;  // ranks() throws the reason, as for a file

    // The ranks, copied channel by channel straight into the two planes (float to float is a
    // bit copy, so the ids come through intact).
    const OIIO::ROI dw = layer->data_window();
    const int depth = layer->depth();
    Plane<uint32_t> ids;
    Plane<float> coverage;
    try {
        ids.resize(size_t(dw.npixels()) * size_t(depth));
        coverage.resize(ids.size());
    } catch (const std::bad_alloc&) {
        throw Error(ErrorKind::Resource, layer->context(), "data window " + roi_text(dw) + " is too large to hold");
    }
    const OIIO::stride_t xstride = OIIO::stride_t(depth) * OIIO::stride_t(sizeof(float));
    const OIIO::stride_t ystride = xstride * dw.width();
    for (int k = 0; k < depth; ++k) {
        const RankChannels& r = layer->m_info.ranks[size_t(k)];
        for (const auto& [channel, dest] :
             { std::pair<int, void*>(r.id, ids.data() + k),
               std::pair<int, void*>(r.coverage, coverage.data() + k) }) {
            OIIO::ROI roi = dw;
            roi.chbegin = channel, roi.chend = channel + 1;
            if (!buf.get_pixels(roi, OIIO::TypeDesc::FLOAT, dest, xstride, ystride))
                throw Error(ErrorKind::Format, layer->context(), "cannot read the rank channels: " + buf.geterror());
        }
    }
    layer->m_memory_ranks = std::make_shared<const RankImage>(
        dw, layer->display_window(), depth, std::move(ids), std::move(coverage), layer->context());
    return layer;
}

LayerRef Layer::from_ranks(std::string source, const OIIO::ImageSpec& spec,
                           std::shared_ptr<const RankImage> ranks, std::string_view name)
{
    std::vector<std::string> warnings;
    const std::vector<LayerRef> layers = pvt::discover_layers(source, { spec }, {}, warnings);
    LayerInfo info = pvt::find_one_layer(layers, name, source)->info();
    info.sidecar.clear();  // made in memory: its manifest is inline
    auto layer = std::make_shared<Layer>(std::move(source), spec, std::move(info));
    if (!layer->m_problem.empty())
        throw Error(ErrorKind::Usage, layer->context(), layer->m_problem);
    const OIIO::ROI dw = layer->data_window();
    if (!ranks || ranks->depth() != layer->depth() || ranks->roi().xbegin != dw.xbegin
        || ranks->roi().xend != dw.xend || ranks->roi().ybegin != dw.ybegin
        || ranks->roi().yend != dw.yend)
        throw Error(ErrorKind::Usage, layer->context(),
                    "the ranks do not cover the layer's data window " + roi_text(dw) + " at depth "
                        + std::to_string(layer->depth()));
    layer->m_header_warnings.insert(layer->m_header_warnings.begin(), warnings.begin(),
                                    warnings.end());
    layer->m_memory_ranks = std::move(ranks);
    return layer;
}

std::shared_ptr<const RankImage> Layer::decode(OIIO::ROI roi, int nthreads) const
{
    const std::string ctx = context();
    const size_t npixels = size_t(roi.width()) * size_t(roi.height());
    const int depth = this->depth();

    // A header can claim any size. Refuse more than the machine's memory up front (Linux would
    // grant it and kill the process on first touch), and turn any other failed allocation into
    // an error that names the layer (std::bad_alloc names nothing). The ranks are all we
    // allocate: OpenEXR decodes into them in place.
    const size_t needed = npixels * size_t(depth) * (sizeof(uint32_t) + sizeof(float));
    const auto too_large = [&] {
        return Error(ErrorKind::Resource, ctx, "data window " + std::to_string(roi.width()) + "x"
                              + std::to_string(roi.height()) + " is too large to decode ("
                              + std::to_string(needed >> 20) + " MiB)");
    };
    if (pvt::exceeds_physical_memory(needed))
        throw too_large();
    Plane<uint32_t> ids;
    Plane<float> coverage;
    try {
        ids.resize(npixels * size_t(depth));
        coverage.resize(ids.size());
    } catch (const std::bad_alloc&) {
        throw too_large();
    }

    Descriptor file = open_checked(m_path, m_identity);
    pvt::RankRegion region;
    region.xbegin = roi.xbegin, region.xend = roi.xend;
    region.ybegin = roi.ybegin, region.yend = roi.yend;
    region.id_base = reinterpret_cast<char*>(ids.data());
    region.coverage_base = reinterpret_cast<char*>(coverage.data());
    region.xstride = size_t(depth) * sizeof(float);
    region.ystride = region.xstride * size_t(roi.width());
    try {
        const auto decoder = open_decoder(file.fd, nthreads);
        decoding(ctx, m_path, [&] { decoder->decode(region); });
    } catch (const std::bad_alloc&) {
        throw too_large();
    }
    return std::make_shared<const RankImage>(roi, display_window(), depth, std::move(ids),
                                             std::move(coverage), ctx);
}

std::unique_ptr<pvt::RankDecoder> Layer::open_decoder(int fd, int nthreads) const
{
    pvt::RankSource source;
    source.name = m_path;
    source.part = m_info.subimage;
    for (const RankChannels& r : m_info.ranks)
        source.ranks.push_back({ m_spec.channelnames[size_t(r.id)],
                                 m_spec.channelnames[size_t(r.coverage)] });
    source.nthreads = exr_threads(nthreads);
    return decoding(context(), m_path, [&] { return std::make_unique<pvt::RankDecoder>(fd, source); });
}

std::shared_ptr<const RankImage> Layer::ranks(int nthreads) const
{
    return ranks(data_window(), nthreads);
}

std::shared_ptr<const RankImage> Layer::ranks(OIIO::ROI roi, int nthreads) const
{
    check_decodable();
    const OIIO::ROI dw = data_window();
    OIIO::ROI r = roi.defined() ? OIIO::roi_intersection(roi, dw) : dw;
    r.zbegin = 0, r.zend = 1, r.chbegin = 0, r.chend = 1;
    if (r.width() <= 0 || r.height() <= 0)
        throw Error(ErrorKind::Usage, context(), "the region " + roi_text(roi)
                                   + " does not overlap the data window " + roi_text(dw));
    const bool whole = r.xbegin == dw.xbegin && r.xend == dw.xend && r.ybegin == dw.ybegin
                       && r.yend == dw.yend;
    if (m_memory_ranks)
        return whole ? m_memory_ranks : crop(*m_memory_ranks, r);
    if (m_identity.path.empty())
        return decode(r, nthreads);  // made without an identity: nothing to key a cache on

    const std::shared_ptr<Cache>& cache = Cache::shared();
    const std::string file = m_identity.fingerprint();
    if (!whole)
        if (auto all = cache->find_ranks(ranks_key(*this, dw)))
            return crop(*all, r);  // decoded already: cropping is cheaper than decoding
    return cache->ranks(file, ranks_key(*this, r), [&] { return decode(r, nthreads); });
}

std::shared_ptr<const RankImage> Layer::cached_ranks() const
{
    if (m_memory_ranks || m_identity.path.empty())
        return m_memory_ranks;
    return Cache::shared()->find_ranks(ranks_key(*this, data_window()));
}

namespace pvt {

// One RankImage that a stream decodes band after band into: its planes are written in place
// and its region moved down, so the stream allocates (and the kernel pages in) one band only.
// Nobody else sees it while it changes.
struct RankBand {
    static uint32_t* ids(RankImage& band) { return band.m_ids.data(); }
    static float* coverage(RankImage& band) { return band.m_coverage.data(); }
    /// Rows [ybegin, yend): the same height or fewer (the last band), so the planes only shrink
    /// (a vector keeps its storage).
    static void move_to(RankImage& band, int ybegin, int yend)
    {
        band.m_transient = true;  // read once: no kernel index
        band.m_roi.ybegin = ybegin, band.m_roi.yend = yend;
        const size_t values = size_t(band.m_roi.npixels()) * size_t(band.m_depth);
        band.m_ids.resize(values);
        band.m_coverage.resize(values);
    }
};

}  // namespace pvt

void Layer::stream_ranks(const std::function<void(const RankImage& band)>& visit, int rows,
                         int nthreads) const
{
    check_decodable();
    if (const auto all = cached_ranks()) {
        visit(*all);
        return;
    }
    if (m_identity.path.empty()) {  // made without an identity: nothing to check the file by
        visit(*decode(data_window(), nthreads));
        return;
    }
    const std::string ctx = context();
    const OIIO::ROI dw = data_window();
    Descriptor file = open_checked(m_path, m_identity);
    const auto decoder = open_decoder(file.fd, nthreads);
    // Whole blocks per band, so that no block is decoded twice; about `rows` rows.
    const int block = decoder->block_rows();
    const int band_rows = std::min(dw.height(), std::max(1, (std::max(rows, 1) + block - 1) / block) * block);
    const size_t depth = size_t(this->depth());
    const size_t values = size_t(dw.width()) * size_t(band_rows) * depth;
    OIIO::ROI first = dw;
    first.yend = dw.ybegin + band_rows;
    std::unique_ptr<RankImage> band;
    try {
        band = std::make_unique<RankImage>(first, display_window(), int(depth), Plane<uint32_t>(values),
                                           Plane<float>(values), ctx);
    } catch (const std::bad_alloc&) {
        throw Error(ErrorKind::Resource, ctx, "a band of " + std::to_string(band_rows) + " rows of "
                                                  + std::to_string(dw.width()) + " pixels is too large to hold");
    }
    m_streamed.store(true);
    pvt::RankRegion region;  // the planes' storage stays where it is: shrinking keeps it
    region.xbegin = dw.xbegin, region.xend = dw.xend;
    region.id_base = reinterpret_cast<char*>(pvt::RankBand::ids(*band));
    region.coverage_base = reinterpret_cast<char*>(pvt::RankBand::coverage(*band));
    region.xstride = depth * sizeof(float);
    region.ystride = region.xstride * size_t(dw.width());
    // Bands start on block boundaries (counted from the top of the data window, as OpenEXR's
    // blocks are).
    for (int y = dw.ybegin; y < dw.yend; y += band_rows) {
        region.ybegin = y, region.yend = std::min(dw.yend, y + band_rows);
        pvt::RankBand::move_to(*band, region.ybegin, region.yend);
        decoding(ctx, m_path, [&] { decoder->decode(region); });
        visit(*band);
    }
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
