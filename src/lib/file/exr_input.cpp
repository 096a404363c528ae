// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Opening EXR files: the OpenEXR-only reader and the up-front checks of what OpenEXR 3.1's header
// reader would trip over (allocations a header declares, undefined channel types).
#include "exr_input_pvt.h"

#include <idmatte/error.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/openexr.h>

#include <cstdint>
#include <cstring>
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

// OpenEXR 3.1 allocates a string, opaque or manifest attribute at the size the header declares
// (up to 2 GiB), and a preview at the width x height it declares, before reading a byte of it:
// a 1.5 KB file can cost gigabytes. Walk the headers with OpenEXR's rules and refuse a value
// that would run past the end of the file. Anything else malformed is left for OpenEXR.
}  // namespace

uint64_t refuse_header_sizes_past_the_end(const std::string& path)
{
    HeaderBytes bytes(path);
    const uint64_t size = bytes.size();
    int32_t magic, version;
    if (!bytes.int_at(0, magic) || magic != 20000630 || !bytes.int_at(4, version))
        return 0;  // not OpenEXR: OpenEXR says so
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
    for (;;) {  // each part's header
        if (multipart && bytes.name_at(pos, name) && name.empty())
            return pos + 1;  // the empty header that ends the list
        for (;;) {  // each attribute
            if (!bytes.name_at(pos, name))
                return 0;
            pos += name.size() + 1;
            if (name.empty())
                break;
            int32_t declared;
            if (!bytes.name_at(pos, type) || !bytes.int_at(pos + type.size() + 1, declared) || declared < 0)
                return 0;
            pos += type.size() + 1 + 4;
            if (auto fixed = fixed_value_sizes().find(type); fixed != fixed_value_sizes().end()) {
                pos += fixed->second;
            } else if (type == "chlist") {
                for (;;) {  // channel name, then type, pLinear, 3 reserved, x and y sampling
                    if (!bytes.name_at(pos, name))
                        return 0;
                    pos += name.size() + 1;
                    if (name.empty())
                        break;
                    pos += 16;
                }
            } else if (type == "preview") {
                int32_t w, h;
                if (!bytes.int_at(pos, w) || !bytes.int_at(pos + 4, h) || w < 0 || h < 0)
                    return 0;
                const uint64_t pixels = uint64_t(w) * uint64_t(h) * 4;
                if (pos + 8 + pixels > size)
                    past_the_end(name, type, pixels + 8, pos);
                pos += 8 + pixels;
            } else {
                if (pos + uint64_t(declared) > size)
                    past_the_end(name, type, uint64_t(declared), pos);
                pos += uint64_t(declared);
            }
        }
        if (!multipart)
            return pos;
    }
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
        throw Error(ErrorKind::Format, path, bad);
}

}  // namespace idmatte::pvt
