// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// File and Layer: header interpretation (layer discovery, channel resolution, sidecar rules)
// and the one place that reads rank pixels from disk.
#include <idmatte/error.h>
#include <idmatte/file.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebufalgo_util.h>
#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <array>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <unistd.h>

namespace fs = std::filesystem;

namespace idmatte {

const char* manifest_source_name(ManifestSource source)
{
    switch (source) {
    case ManifestSource::Inline: return "inline";
    case ManifestSource::Sidecar: return "sidecar";
    default: return "none";
    }
}

namespace {

// "cryptomatte/<key>/<field>", optionally behind the "exr/" prefix some writers add.
bool split_crypto_attribute(std::string_view attr, std::string& key, std::string& field)
{
    if (OIIO::Strutil::starts_with(attr, "exr/"))
        attr.remove_prefix(4);
    constexpr std::string_view prefix = "cryptomatte/";
    if (!OIIO::Strutil::starts_with(attr, prefix))
        return false;
    attr.remove_prefix(prefix.size());
    const size_t slash = attr.find('/');
    if (slash == std::string_view::npos || slash == 0 || slash + 1 == attr.size())
        return false;
    key = std::string(attr.substr(0, slash));
    field = std::string(attr.substr(slash + 1));
    return true;
}

// The component a channel suffix names: r/red 0, g/green 1, b/blue 2, a/alpha 3; else -1.
int component_index(std::string_view suffix)
{
    static constexpr std::string_view short_names[] = { "r", "g", "b", "a" };
    static constexpr std::string_view long_names[] = { "red", "green", "blue", "alpha" };
    for (int i = 0; i < 4; ++i)
        if (OIIO::Strutil::iequals(suffix, short_names[i])
            || OIIO::Strutil::iequals(suffix, long_names[i]))
            return i;
    return -1;
}

// If `channel` is "<layer>NN.<c>", its group NN and component; the NN is two digits exactly,
// as every writer pads it, so "CryptoObject200.R" is not rank group 00 of "CryptoObject2"'s
// neighbour "CryptoObject".
bool parse_rank_channel(std::string_view channel, std::string_view layer, int& group,
                        int& component)
{
    if (!OIIO::Strutil::starts_with(channel, layer))
        return false;
    channel.remove_prefix(layer.size());
    if (channel.size() < 4 || !isdigit((unsigned char)channel[0])
        || !isdigit((unsigned char)channel[1]) || channel[2] != '.')
        return false;
    group = (channel[0] - '0') * 10 + (channel[1] - '0');
    component = component_index(channel.substr(3));
    return component >= 0;
}

// Names come from files: quoted with control characters escaped, so a message stays one line.
std::string in_quotes(std::string_view s) { return "'" + one_line(s) + "'"; }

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
        throw Error(path, bad);
}

// Files we were sent go to the OpenEXR reader only. OIIO's ImageInput::open() hands a file its
// extension's reader rejects to every other plugin (DICOM, FFmpeg, RAW, ...): parsers that have
// no business seeing it, slow, and memory hungry. Null with `error` set on failure.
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

// --------------------------------------------------------------------------------------------
// File

FileRef File::open(const std::string& path)
{
    if (!OIIO::Filesystem::exists(path))
        throw Error(path, "no such file");
    if (OIIO::Filesystem::is_directory(path))
        throw Error(path, "is a directory, not an image");
    refuse_undefined_channel_types(path);
    std::string err;
    auto in = open_exr(path, err);
    if (!in)
        throw Error(path, "cannot open: " + (err.empty() ? std::string("not an OpenEXR file") : err));
    std::shared_ptr<File> file(new File);
    file->m_path = path;
    for (int s = 0; in->seek_subimage(s, 0); ++s)
        file->m_specs.push_back(in->spec());
    in->geterror();  // seeking past the last subimage sets an error we expect
    if (file->m_specs.empty())
        throw Error(path, "cannot read the header");

    // Group crypto attributes by (subimage, key), then resolve each layer's channels.
    std::vector<LayerInfo> infos;
    bool rank_like_channels = false;
    for (int s = 0; s < int(file->m_specs.size()); ++s) {
        const OIIO::ImageSpec& spec = file->m_specs[size_t(s)];
        std::map<std::string, LayerInfo> by_key;
        for (const OIIO::ParamValue& p : spec.extra_attribs) {
            std::string key, field;
            if (!split_crypto_attribute(p.name().string(), key, field))
                continue;
            if (p.type() != OIIO::TypeString) {
                file->m_warnings.push_back(path + ": metadata " + in_quotes(p.name().string())
                                           + " is not a string; ignored");
                continue;
            }
            LayerInfo& info = by_key[key];
            info.key = key;
            info.subimage = s;
            const std::string value = p.get_string();
            if (field == "name")
                info.name = value;
            else if (field == "hash")
                info.hash_name = value;
            else if (field == "conversion")
                info.conversion = value;
            else if (field == "manifest")
                info.inline_manifest = value;
            else if (field == "manif_file")
                info.sidecar = value;
        }
        for (auto& [key, info] : by_key) {
            if (info.name.empty()) {
                file->m_warnings.push_back(path + ": metadata cryptomatte/" + key
                                           + " has no name; ignored");
                continue;
            }
            // Rank groups by NN, components r g b a; ranks 2NN (r, g) and 2NN+1 (b, a).
            std::map<int, std::array<int, 4>> groups;
            for (int c = 0; c < spec.nchannels; ++c) {
                int group, component;
                if (parse_rank_channel(spec.channelnames[size_t(c)], info.name, group, component)) {
                    auto it = groups.try_emplace(group, std::array<int, 4>{ -1, -1, -1, -1 }).first;
                    it->second[size_t(component)] = c;
                }
            }
            for (int g = 0;; ++g) {
                auto it = groups.find(g);
                if (it == groups.end() || it->second[0] < 0 || it->second[1] < 0)
                    break;
                info.ranks.push_back({ it->second[0], it->second[1] });
                if (it->second[2] >= 0 && it->second[3] >= 0)
                    info.ranks.push_back({ it->second[2], it->second[3] });
                else
                    break;  // an RG-only group can only be the last one
            }
            size_t available = 0;
            for (const auto& [g, c] : groups)
                available += (c[0] >= 0 && c[1] >= 0) + (c[2] >= 0 && c[3] >= 0);
            if (info.ranks.size() < available)
                file->m_warnings.push_back(path + ": layer " + in_quotes(info.name)
                                           + ": rank channels are not consecutive; only the first "
                                           + std::to_string(info.ranks.size())
                                           + " ranks are used");
            infos.push_back(std::move(info));
        }
        for (const std::string& ch : spec.channelnames) {
            const size_t dot = ch.rfind('.');
            if (dot != std::string::npos && dot >= 2 && isdigit((unsigned char)ch[dot - 1])
                && isdigit((unsigned char)ch[dot - 2]))
                rank_like_channels = true;
        }
    }

    // A multi-part file may repeat a layer's metadata in every part: keep the part that holds
    // its channels (the first one, if several do).
    for (LayerInfo& info : infos) {
        auto same = std::find_if(file->m_layers.begin(), file->m_layers.end(),
                                 [&](const LayerRef& l) { return l->name() == info.name; });
        if (same != file->m_layers.end()) {
            if ((*same)->depth() == 0 && !info.ranks.empty())
                *same = std::make_shared<const Layer>(path, file->m_specs[size_t(info.subimage)],
                                                      std::move(info));
            continue;
        }
        file->m_layers.push_back(
            std::make_shared<const Layer>(path, file->m_specs[size_t(info.subimage)], std::move(info)));
    }
    if (file->m_layers.empty())
        throw Error(path, rank_like_channels
                              ? "no Cryptomatte layers: channels look like rank channels but no "
                                "cryptomatte/<key>/name metadata declares them"
                              : "no Cryptomatte layers (no cryptomatte/<key>/name metadata)");
    std::sort(file->m_layers.begin(), file->m_layers.end(),
              [](const LayerRef& a, const LayerRef& b) { return a->name() < b->name(); });
    return file;
}

std::vector<std::string> File::layer_names() const
{
    std::vector<std::string> names;
    for (const LayerRef& l : m_layers)
        names.push_back(l->name());
    return names;
}

namespace {
// Layers matching `name`: exactly, else those whose name ends in "." + name.
std::vector<LayerRef> matching_layers(const std::vector<LayerRef>& layers, std::string_view name)
{
    if (name.empty())
        return layers;
    for (const LayerRef& l : layers)
        if (l->name() == name)
            return { l };
    std::vector<LayerRef> found;
    for (const LayerRef& l : layers) {
        const std::string& n = l->name();
        if (n.size() > name.size() && OIIO::Strutil::ends_with(n, name)
            && n[n.size() - name.size() - 1] == '.')
            found.push_back(l);
    }
    return found;
}
}  // namespace

LayerRef File::find_layer(std::string_view name) const
{
    auto found = matching_layers(m_layers, name);
    return found.size() == 1 ? found.front() : nullptr;
}

LayerRef File::layer(std::string_view name) const
{
    auto found = matching_layers(m_layers, name);
    if (found.size() == 1)
        return found.front();
    const std::string all = OIIO::Strutil::join(layer_names(), ", ");
    if (found.empty())
        throw Error(m_path, "no layer " + in_quotes(name) + " (layers: " + all + ")");
    std::vector<std::string> names;
    for (const LayerRef& l : found)
        names.push_back(l->name());
    if (name.empty())
        throw Error(m_path, "several layers; name one of: " + all);
    throw Error(m_path, "layer " + in_quotes(name) + " is ambiguous: matches "
                            + OIIO::Strutil::join(names, ", "));
}

}  // namespace idmatte
