// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The rank decoder (rank_decode_pvt.h): OpenEXR FrameBuffer slices into interleaved ranks.
#include "rank_decode_pvt.h"
#include "../file/exr_input_pvt.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfCompression.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputPart.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/OpenEXRConfig.h>
#if OPENEXR_VERSION_MAJOR > 3 || (OPENEXR_VERSION_MAJOR == 3 && OPENEXR_VERSION_MINOR >= 2)
#    define IDMATTE_EXR_HAS_CONTEXT_INIT 1
#    include <OpenEXR/ImfContextInit.h>
#endif
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfThreading.h>
#include <OpenEXR/ImfTiledInputPart.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <mutex>
#include <stdexcept>

#include <sys/stat.h>
#include <unistd.h>

namespace idmatte::pvt {

namespace {

// An OpenEXR input stream over a descriptor, by pread: the descriptor is the one the caller
// checked the file identity on, so the bytes decoded are those of that file.
class DescriptorStream : public Imf::IStream {
public:
    // The manifests are hidden from OpenEXR as from OIIO's reader (exr_input_pvt.h): OpenEXR 3.3
    // reads them whole, but copies a 45 MB string into its C++ header, beside idmatte's own.
    // The walk reads the descriptor's file (/proc/self/fd), not whatever the path names now.
    DescriptorStream(int fd, const std::string& name)
        : Imf::IStream(name.c_str()), m_fd(fd),
          m_shown(scan_exr_headers("/proc/self/fd/" + std::to_string(fd), false))
    {
        struct stat st;
        if (::fstat(fd, &st) != 0)
            throw std::runtime_error(std::string("cannot stat: ") + std::strerror(errno));
        m_size = uint64_t(st.st_size);
    }
    bool read(char c[], int n) override
    {
        read_as_shown(m_shown, c, m_pos, uint64_t(n), [this](char* dst, uint64_t at, uint64_t count) {
            read_file(dst, at, count);
            return true;
        });
        m_pos += uint64_t(n);
        return m_pos < m_size;
    }
    uint64_t tellg() override { return m_pos; }
    void seekg(uint64_t pos) override { m_pos = pos; }

private:
    void read_file(char* dst, uint64_t at, uint64_t n)
    {
        uint64_t done = 0;
        while (done < n) {
            const ssize_t got = ::pread(m_fd, dst + done, size_t(n - done), off_t(at + done));
            if (got < 0 && errno == EINTR)
                continue;
            if (got < 0)
                throw std::runtime_error(std::string("read error: ") + std::strerror(errno));
            if (got == 0)
                throw std::runtime_error("unexpected end of file (truncated?)");
            done += uint64_t(got);
        }
    }
    int m_fd;
    ExrHeaderScan m_shown;  // what OpenEXR is shown of the header (no manifests read)
    uint64_t m_pos = 0, m_size = 0;
};

constexpr size_t k_value = 4;  // one rank in one plane: a uint32 id or a float coverage

// Where a region's pixels go: the two planes (ids, coverage) of one layout, pixel `origin`
// at the planes' bases.
struct Planes {
    char* ids;
    char* coverage;
    int x0, y0;
    size_t xstride, ystride;
};

// Slices of every rank channel into `p`, `w` x `h` pixels.
Imf::FrameBuffer rank_slices(const RankSource& r, const Planes& p, int w, int h)
{
    Imf::FrameBuffer fb;
    const IMATH_NAMESPACE::V2i origin(p.x0, p.y0);
    for (size_t k = 0; k < r.ranks.size(); ++k) {
        // The id as FLOAT into uint32 memory: the file's float bits are copied, never converted.
        fb.insert(r.ranks[k].id, Imf::Slice::Make(Imf::FLOAT, p.ids + k * k_value, origin, w, h,
                                                  p.xstride, p.ystride));
        fb.insert(r.ranks[k].coverage, Imf::Slice::Make(Imf::FLOAT, p.coverage + k * k_value,
                                                        origin, w, h, p.xstride, p.ystride));
    }
    return fb;
}

// A band's planes (decoded with band.x0 = its first column) copied into the region's planes,
// rows [y0, y1) x columns [x0, x1).
void copy_rows(const RankRegion& r, size_t px, const Planes& band, int x0, int x1, int y0, int y1)
{
    for (int y = y0; y < y1; ++y) {
        const size_t to = size_t(y - r.ybegin) * r.ystride + size_t(x0 - r.xbegin) * r.xstride;
        const size_t from = size_t(y - band.y0) * band.ystride + size_t(x0 - band.x0) * px;
        std::memcpy(r.id_base + to, band.ids + from, size_t(x1 - x0) * px);
        std::memcpy(r.coverage_base + to, band.coverage + from, size_t(x1 - x0) * px);
    }
}

void ensure_pool(int nthreads)
{
    // The pool is process-wide and OpenImageIO sizes it too: grow it when asked for more, never
    // shrink it under someone else's decode.
    static std::mutex mutex;
    std::lock_guard<std::mutex> lock(mutex);
    if (nthreads > Imf::globalThreadCount())
        Imf::setGlobalThreadCount(nthreads);
}

#if IDMATTE_EXR_HAS_CONTEXT_INIT
// OpenEXRCore's default handler prints every error to stderr; ours arrive as exceptions that
// the caller turns into one line naming the file, so a second, unprefixed line must not appear.
void quiet_exr_errors(exr_const_context_t, exr_result_t, const char*) {}
#endif

// Scanlines per compressed block (OpenEXR's numLinesInBuffer is not public in every version).
int scanlines_per_block(Imf::Compression c)
{
    switch (c) {
    case Imf::ZIP_COMPRESSION:
    case Imf::PXR24_COMPRESSION: return 16;
    case Imf::PIZ_COMPRESSION:
    case Imf::B44_COMPRESSION:
    case Imf::B44A_COMPRESSION:
    case Imf::DWAA_COMPRESSION: return 32;
    case Imf::DWAB_COMPRESSION: return 256;
    default: return 1;  // none, rle, zips
    }
}

std::unique_ptr<Imf::MultiPartInputFile> open_parts(DescriptorStream& stream, const RankSource& r)
{
#if IDMATTE_EXR_HAS_CONTEXT_INIT
    Imf::ContextInitializer init;
    init.setInputStream(&stream).setErrorHandler(quiet_exr_errors);
    return std::make_unique<Imf::MultiPartInputFile>(r.name.c_str(), init, std::max(0, r.nthreads));
#else
    return std::make_unique<Imf::MultiPartInputFile>(stream, std::max(0, r.nthreads));
#endif
}

}  // namespace

struct RankDecoder::Impl {
    Impl(int fd, const RankSource& r) : source(r), stream(fd, r.name)
    {
        if (r.nthreads > 0)
            ensure_pool(r.nthreads);
        file = open_parts(stream, r);
        if (r.part < 0 || r.part >= file->parts())
            throw std::runtime_error("the file has no part " + std::to_string(r.part));
        const Imf::Header& header = file->header(r.part);
        dw = header.dataWindow();
        for (const auto& rank : r.ranks)
            for (const std::string* name : { &rank.id, &rank.coverage }) {
                const Imf::Channel* ch = header.channels().findChannel(*name);
                if (!ch)
                    throw std::runtime_error("no channel '" + *name + "'");
                if (ch->xSampling != 1 || ch->ySampling != 1)
                    throw std::runtime_error("channel '" + *name + "' is subsampled");
            }
        const std::string type = header.hasType() ? header.type() : std::string(Imf::SCANLINEIMAGE);
        if (Imf::isDeepData(type))
            throw std::runtime_error("deep data is not ranked ID-coverage data");
        if (Imf::isTiled(type)) {
            tiled = std::make_unique<Imf::TiledInputPart>(*file, r.part);
            rows = int(tiled->tileYSize());
        } else {
            scanlines = std::make_unique<Imf::InputPart>(*file, r.part);
            rows = scanlines_per_block(header.compression());
        }
    }

    void decode_tiles(const RankRegion& r, size_t px)
    {
        // Only the tiles the region touches, a row of tiles at a time into a band buffer (tiles
        // extend past the region, and OpenEXR writes whole tiles).
        const int dw_x0 = dw.min.x, dw_x1 = dw.max.x + 1;
        const int tw = int(tiled->tileXSize()), th = int(tiled->tileYSize());
        const int tx0 = (r.xbegin - dw_x0) / tw, tx1 = (r.xend - 1 - dw_x0) / tw;
        const int ty0 = (r.ybegin - dw.min.y) / th, ty1 = (r.yend - 1 - dw.min.y) / th;
        const int bx = dw_x0 + tx0 * tw, bw = std::min(dw_x1, dw_x0 + (tx1 + 1) * tw) - bx;
        const size_t plane = size_t(bw) * size_t(th) * px;
        band.resize(2 * plane);
        for (int ty = ty0; ty <= ty1; ++ty) {
            const int by = dw.min.y + ty * th, bh = std::min(dw.max.y + 1, by + th) - by;
            const Planes p { band.data(), band.data() + plane, bx, by, px, size_t(bw) * px };
            tiled->setFrameBuffer(rank_slices(source, p, bw, bh));
            tiled->readTiles(tx0, tx1, ty, ty);
            copy_rows(r, px, p, r.xbegin, r.xend, std::max(by, r.ybegin), std::min(by + bh, r.yend));
        }
    }

    void decode_scanlines(const RankRegion& r, size_t px)
    {
        const int dw_x0 = dw.min.x, dw_x1 = dw.max.x + 1;
        if (r.xbegin == dw_x0 && r.xend == dw_x1) {
            // Full rows: every scanline decodes straight into place.
            const Planes p { r.id_base, r.coverage_base, r.xbegin, r.ybegin, r.xstride, r.ystride };
            scanlines->setFrameBuffer(rank_slices(source, p, r.xend - r.xbegin, r.yend - r.ybegin));
            scanlines->readPixels(r.ybegin, r.yend - 1);
            return;
        }
        // Part of each row: OpenEXR writes whole scanlines, so decode bands of full rows (aligned
        // to the 16 and 32 line blocks of zip and piz, each block decoded once) and copy the columns.
        constexpr int band_rows = 64;
        const size_t band_ystride = size_t(dw_x1 - dw_x0) * px;
        const size_t plane = band_ystride * size_t(band_rows);
        band.resize(2 * plane);
        for (int y = r.ybegin; y < r.yend;) {
            const int y1 = std::min(r.yend, dw.min.y + ((y - dw.min.y) / band_rows + 1) * band_rows);
            const Planes p { band.data(), band.data() + plane, dw_x0, y, px, band_ystride };
            scanlines->setFrameBuffer(rank_slices(source, p, dw_x1 - dw_x0, y1 - y));
            scanlines->readPixels(y, y1 - 1);
            copy_rows(r, px, p, r.xbegin, r.xend, y, y1);
            y = y1;
        }
    }

    RankSource source;
    DescriptorStream stream;
    std::unique_ptr<Imf::MultiPartInputFile> file;
    std::unique_ptr<Imf::InputPart> scanlines;
    std::unique_ptr<Imf::TiledInputPart> tiled;
    IMATH_NAMESPACE::Box2i dw;
    int rows = 1;
    std::vector<char> band;  // rows of whole tiles or scanlines, for regions narrower than them
};

RankDecoder::RankDecoder(int fd, const RankSource& source) : m_impl(std::make_unique<Impl>(fd, source)) {}
RankDecoder::~RankDecoder() = default;

int RankDecoder::xbegin() const { return m_impl->dw.min.x; }
int RankDecoder::xend() const { return m_impl->dw.max.x + 1; }
int RankDecoder::ybegin() const { return m_impl->dw.min.y; }
int RankDecoder::yend() const { return m_impl->dw.max.y + 1; }
int RankDecoder::block_rows() const { return std::max(1, m_impl->rows); }

void RankDecoder::decode(const RankRegion& r)
{
    if (r.xend <= r.xbegin || r.yend <= r.ybegin)
        return;
    const IMATH_NAMESPACE::Box2i& dw = m_impl->dw;
    if (r.xbegin < dw.min.x || r.xend > dw.max.x + 1 || r.ybegin < dw.min.y || r.yend > dw.max.y + 1)
        throw std::runtime_error("the region is outside the part's data window");
    const size_t px = m_impl->source.ranks.size() * k_value;
    if (r.xstride != px)
        throw std::logic_error("RankDecoder: pixels must be contiguous (xstride = 4 * ranks)");
    if (m_impl->tiled)
        m_impl->decode_tiles(r, px);
    else
        m_impl->decode_scanlines(r, px);
}

}  // namespace idmatte::pvt
