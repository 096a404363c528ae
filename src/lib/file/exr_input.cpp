// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Opening EXR files: one walk of the headers (the up-front checks of what OpenEXR 3.1's header
// reader would trip over, and the manifests read in bulk), then the OpenEXR-only reader; the
// offset tables checked for a copy cut short.
#include "exr_input_pvt.h"

#include <idmatte/error.h>

#include <OpenEXR/openexr.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <functional>
#include <fstream>
#include <map>
#include <vector>

namespace idmatte::pvt {

std::string in_quotes(std::string_view s) { return "'" + one_line(s) + "'"; }

std::string roi_text(const OIIO::ROI& r)
{
    return "[" + std::to_string(r.xbegin) + "," + std::to_string(r.xend) + ")x["
           + std::to_string(r.ybegin) + "," + std::to_string(r.yend) + ")";
}


namespace {

// What OpenEXR 3.1's Imf::Header::readFrom consumes of an attribute's value. Most types read the
// size the file declares, allocating it first; these read a fixed number of bytes whatever the
// declared size says, and "chlist" / "preview" read by their content. Following the same rules
// keeps this walk in step with OpenEXR's.
const std::map<std::string_view, uint32_t>& fixed_value_sizes()
{
    static const std::map<std::string_view, uint32_t> sizes{
        {"box2i", 16},    {"box2f", 16},      {"chromaticities", 32}, {"compression", 1},
        {"deepImageState", 1}, {"double", 8}, {"envmap", 1},          {"float", 4},
        {"int", 4},       {"keycode", 28},    {"lineOrder", 1},       {"m33f", 36},
        {"m33d", 72},     {"m44f", 64},       {"m44d", 128},          {"rational", 8},
        {"tiledesc", 9},  {"timecode", 8},    {"v2i", 8},             {"v2f", 8},
        {"v2d", 16},      {"v3i", 12},        {"v3f", 12},            {"v3d", 24}};
    return sizes;
}

// A bounded view of the file's bytes from the start, read as the walk needs them.
class HeaderBytes {
public:
    explicit HeaderBytes(const std::string& path) : m_in(path, std::ios::binary)
    {
        m_in.seekg(0, std::ios::end);
        m_size = m_in ? uint64_t(m_in.tellg()) : 0;
    }
    uint64_t size() const { return m_size; }
    /// A NUL-terminated name of at most 255 characters at `pos` (OpenEXR's Name::MAX_LENGTH);
    /// false when there is none, which OpenEXR reports itself.
    bool name_at(uint64_t pos, std::string& name)
    {
        char buf[256];
        const uint64_t n = std::min<uint64_t>(sizeof buf, pos < m_size ? m_size - pos : 0);
        if (!read(pos, buf, n))
            return false;
        const void* end = std::memchr(buf, '\0', n);
        if (!end)
            return false;
        name.assign(buf, size_t(static_cast<const char*>(end) - buf));
        return true;
    }
    bool int_at(uint64_t pos, int32_t& v)
    {
        unsigned char b[4];
        if (pos + 4 > m_size || !read(pos, b, 4))
            return false;
        v = int32_t(uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24);
        return true;
    }

    /// `n` bytes at `pos`, in one read.
    bool string_at(uint64_t pos, uint64_t n, std::string& value)
    {
        value.resize(size_t(n));
        return read(pos, value.data(), n);
    }

private:
    bool read(uint64_t pos, void* dst, uint64_t n)
    {
        m_in.clear();
        m_in.seekg(std::streamoff(pos));
        m_in.read(static_cast<char*>(dst), std::streamsize(n));
        return m_in.gcount() == std::streamsize(n);
    }
    std::ifstream m_in;
    uint64_t m_size = 0;
};

// Steps `pos` over a channel list (each channel: name, then type, pLinear, 3 reserved, x and
// y sampling) and throws Error for a pixel type OpenEXR does not define: OpenImageIO 2.4 aborts
// on those (an assertion in TypeDesc_from_ImfPixelType). False when the list is cut short.
bool walk_channel_list(const std::string& path, HeaderBytes& bytes, int part, uint64_t& pos)
{
    std::string channel;
    for (;;) {
        if (!bytes.name_at(pos, channel))
            return false;
        pos += channel.size() + 1;
        if (channel.empty())
            return true;
        int32_t pixel_type;
        if (bytes.int_at(pos, pixel_type) && (pixel_type < 0 || pixel_type > 2))
            throw Error(ErrorKind::Format, path,
                        "part " + std::to_string(part) + ", channel " + in_quotes(channel)
                            + " has undefined pixel type " + std::to_string(pixel_type)
                            + " (the file is corrupt)");
        pos += 16;
    }
}

// The type name the reader is shown instead of "string" for the attributes idmatte reads
// itself: as long as "string" (nothing after it moves), and a type no OpenEXR defines, so
// OpenEXR 3.1 reads the value as an opaque blob, in one read, and OpenImageIO skips it.
constexpr std::string_view hidden_type = "hidden";

// A manifest attribute: "cryptomatte/<key>/manifest", maybe behind the "exr/" some writers add.
bool is_manifest_attribute(std::string_view name)
{
    if (name.substr(0, 4) == "exr/")
        name.remove_prefix(4);
    const size_t slash = name.rfind('/');
    return name.substr(0, 12) == "cryptomatte/" && slash > 12
           && name.substr(slash) == "/manifest";
}

// How much of a hidden value OpenEXR is shown as one attribute (see hide_in_pieces).
constexpr uint64_t k_piece = uint64_t(1) << 20;

void put_int(std::string& out, int32_t v)
{
    for (int i = 0; i < 4; ++i)
        out += char((uint32_t(v) >> (8 * i)) & 0xff);
}

// Hides the string attribute `name` whose type name is at `type_at` and whose `size` bytes of
// value start at `value_at` from OIIO's OpenEXR 3.1 reader. Shown under a type no OpenEXR
// defines, the value is read as an opaque blob that OIIO skips; but OpenEXR copies a header
// three or four times while opening a part, and a 45 MB blob with it. So the value's bytes are
// shown as the same attribute again and again, each piece at most k_piece bytes: OpenEXR reads
// an attribute it already has into the one it has, replacing the previous piece, and keeps
// only the last one. The pieces' own bytes are never given (hidden_values).
void hide_in_pieces(ExrHeaderScan& scan, const std::string& name, uint64_t type_at,
                    uint64_t value_at, uint64_t size)
{
    const uint64_t header = name.size() + 1 + hidden_type.size() + 1 + 4;  // of each next piece
    const uint64_t count = 1 + size / (k_piece + header);                  // pieces
    const uint64_t last = size - (count - 1) * (k_piece + header);         // < k_piece + header
    scan.overlays.emplace_back(type_at, std::string(hidden_type));
    std::string first_size;
    put_int(first_size, int32_t(count == 1 ? last : k_piece));
    scan.overlays.emplace_back(value_at - 4, first_size);
    uint64_t at = value_at;
    for (uint64_t i = 1; i < count; ++i) {
        at += k_piece;
        std::string h = name;
        h += '\0';
        h += hidden_type;
        h += '\0';
        put_int(h, int32_t(i + 1 == count ? last : k_piece));
        scan.overlays.emplace_back(at, std::move(h));
        at += header;
    }
    scan.hidden_values.emplace_back(value_at, size);
}

// A file read through its proxy as ExrHeaderScan says (read_as_shown).
class HiddenTypesFile final : public OIIO::Filesystem::IOFile {
public:
    HiddenTypesFile(const std::string& path, const ExrHeaderScan& scan) : IOFile(path, Read)
    {
        m_scan.overlays = scan.overlays;  // not the manifests: the reader never sees them
        m_scan.hidden_values = scan.hidden_values;
    }
    size_t read(void* buf, size_t size) override
    {
        const size_t n = pread(buf, size, m_pos);
        m_pos += int64_t(n);
        return n;
    }
    size_t pread(void* buf, size_t size, int64_t offset) override
    {
        const uint64_t begin = uint64_t(offset);
        const uint64_t end = std::min<uint64_t>(begin + size, std::max<uint64_t>(this->size(), begin));
        const bool ok = read_as_shown(m_scan, static_cast<char*>(buf), begin, end - begin,
                                      [this](char* dst, uint64_t from, uint64_t n) {
                                          return IOFile::pread(dst, size_t(n), int64_t(from)) == n;
                                      });
        return ok ? size_t(end - begin) : 0;
    }

private:
    ExrHeaderScan m_scan;  // its overlays and hidden values (no manifests: read without them)
};

}  // namespace

bool read_as_shown(const ExrHeaderScan& scan, char* buf, uint64_t begin, uint64_t n,
                   const std::function<bool(char* dst, uint64_t offset, uint64_t n)>& read)
{
    // The bytes outside hidden values, read; those inside, counted as read but left alone.
    const uint64_t end = begin + n;
    uint64_t at = begin;
    for (const auto& [vbegin, vsize] : scan.hidden_values) {  // in file order
        const uint64_t vend = vbegin + vsize;
        if (vend <= at || vbegin >= end)
            continue;
        if (vbegin > at && !read(buf + (at - begin), at, vbegin - at))
            return false;
        at = std::min(vend, end);
    }
    if (at < end && !read(buf + (at - begin), at, end - at))
        return false;
    for (const auto& [o, bytes] : scan.overlays)
        for (uint64_t i = std::max(o, begin); i < std::min(o + bytes.size(), end); ++i)
            buf[i - begin] = bytes[size_t(i - o)];
    return true;
}

// Walks the headers with OpenEXR 3.1's rules: it allocates a string, opaque or manifest
// attribute at the size the header declares (up to 2 GiB), and a preview at the width x height
// it declares, before reading a byte of it, so a value past the end of the file is refused here.
ExrHeaderScan scan_exr_headers(const std::string& path, bool read_manifests)
{
    ExrHeaderScan scan;
    HeaderBytes bytes(path);
    const uint64_t size = bytes.size();
    int32_t magic, version;
    if (!bytes.int_at(0, magic) || magic != 20000630 || !bytes.int_at(4, version))
        return scan;  // not OpenEXR: OpenEXR says so
    const bool multipart = (version & 0x1000) != 0;
    const auto past_the_end = [&](const std::string& attr, const std::string& type, uint64_t need,
                                  uint64_t at) {
        throw Error(ErrorKind::Format, path,
                    "corrupt header: attribute " + in_quotes(attr) + " of type " + in_quotes(type)
                        + " declares " + std::to_string(need) + " bytes, past the end of the file ("
                        + std::to_string(at < size ? size - at : 0) + " bytes left)");
    };
    uint64_t pos = 8;
    std::string name, type;
    for (int part = 0;; ++part) {  // each part's header
        if (multipart && bytes.name_at(pos, name) && name.empty()) {
            scan.table = pos + 1;  // past the empty header that ends the list
            return scan;
        }
        for (;;) {  // each attribute
            if (!bytes.name_at(pos, name))
                return scan;
            pos += name.size() + 1;
            if (name.empty())
                break;
            int32_t declared;
            if (!bytes.name_at(pos, type) || !bytes.int_at(pos + type.size() + 1, declared) || declared < 0)
                return scan;
            const uint64_t type_at = pos;
            pos += type.size() + 1 + 4;
            if (auto fixed = fixed_value_sizes().find(type); fixed != fixed_value_sizes().end()) {
                pos += fixed->second;
            } else if (type == "chlist") {
                if (!walk_channel_list(path, bytes, part, pos))
                    return scan;
            } else if (type == "preview") {
                int32_t w, h;
                if (!bytes.int_at(pos, w) || !bytes.int_at(pos + 4, h) || w < 0 || h < 0)
                    return scan;
                const uint64_t pixels = uint64_t(w) * uint64_t(h) * 4;
                if (pos + 8 + pixels > size)
                    past_the_end(name, type, pixels + 8, pos);
                pos += 8 + pixels;
            } else {
                if (pos + uint64_t(declared) > size)
                    past_the_end(name, type, uint64_t(declared), pos);
                if (type == "string" && is_manifest_attribute(name)) {
                    BulkString manifest{ part, name, {} };
                    if (read_manifests && !bytes.string_at(pos, uint64_t(declared), manifest.value))
                        return scan;
                    scan.manifests.push_back(std::move(manifest));
                    hide_in_pieces(scan, name, type_at, pos, uint64_t(declared));
                }
                pos += uint64_t(declared);
            }
        }
        if (!multipart) {
            scan.table = pos;
            return scan;
        }
    }
}

ExrReader open_exr(const std::string& path, const ExrHeaderScan& scan, std::string& error)
{
    ExrReader reader;
    reader.in = OIIO::ImageInput::create("openexr");
    if (!reader.in) {
        error = OIIO::geterror();
        return {};
    }
    reader.proxy = std::make_unique<HiddenTypesFile>(path, scan);
    if (!reader.proxy->opened()) {
        error = "cannot open the file";
        return {};
    }
    OIIO::ImageSpec config, spec;
    OIIO::Filesystem::IOProxy* proxy = reader.proxy.get();
    config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
    if (!reader.in->open(path, spec, config)) {
        error = reader.in->geterror();
        return {};
    }
    return reader;
}

ExrReader open_exr(const std::string& path, std::string& error)
{
    return open_exr(path, scan_exr_headers(path, false), error);
}

namespace {

// The offset table of a file whose headers end at `table`: for each part in order, as many
// little-endian uint64 offsets as it has chunks. A copy cut short leaves offsets that point
// past its end (OpenEXR then says only "Unable to query scanline information").
std::string offset_table_problem(const std::string& path, uint64_t table,
                                 const std::vector<int32_t>& chunks)
{
    HeaderBytes bytes(path);
    const uint64_t size = bytes.size();
    uint64_t pos = table;
    for (size_t part = 0; part < chunks.size(); ++part) {
        uint64_t past = 0, first = 0;
        int32_t first_chunk = -1;
        for (int32_t c = 0; c < chunks[part]; ++c, pos += 8) {
            int32_t lo, hi;
            if (!bytes.int_at(pos, lo) || !bytes.int_at(pos + 4, hi))
                return "truncated: the file (" + std::to_string(size)
                       + " bytes) ends inside the offset table of part " + std::to_string(part);
            const uint64_t offset = uint64_t(uint32_t(lo)) | uint64_t(uint32_t(hi)) << 32;
            if (offset >= size && past++ == 0)
                first = offset, first_chunk = c;
        }
        if (past)
            return "truncated: the offset table of part " + std::to_string(part) + " points past "
                   "the end of the file for " + std::to_string(past) + " of "
                   + std::to_string(chunks[part]) + " chunks (chunk " + std::to_string(first_chunk)
                   + " at byte " + std::to_string(first) + "; the file has "
                   + std::to_string(size) + " bytes)";
    }
    return {};
}

}  // namespace

std::string truncation_problem(const std::string& path, uint64_t table)
{
    if (table == 0)
        return {};
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = [](exr_const_context_t, exr_result_t, const char*) {};  // quiet
    exr_context_t ctx = nullptr;
    std::vector<int32_t> chunks;
    if (exr_start_read(&ctx, path.c_str(), &init) == EXR_ERR_SUCCESS) {
        int parts = 0;
        if (exr_get_count(ctx, &parts) == EXR_ERR_SUCCESS)
            for (int p = 0; p < parts; ++p) {
                int32_t n = 0;
                if (exr_get_chunk_count(ctx, p, &n) != EXR_ERR_SUCCESS || n < 0) {
                    chunks.clear();
                    break;
                }
                chunks.push_back(n);
            }
    }
    exr_finish(&ctx);
    return chunks.empty() ? std::string() : offset_table_problem(path, table, chunks);
}

}  // namespace idmatte::pvt
