// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Decrypt: all mattes in one pass over the ranks. The rows are cut into strips of a few rows;
// each strip is scanned once for runs of one id, keeping each id's covered spans and its box
// within the strip, and the spans then fill that box (a piece) while the strip is in cache.
// When every strip is done, each id's pieces are copied into its crop. The ranks are read from
// memory once (a 1080p layer of depth 6 is 100 MB; two whole passes cost twice the reading),
// and a layer can be decrypted as it is decoded, band by band, without keeping its ranks.
#include <idmatte/decrypt.h>

#include "id_set_pvt.h"
#include "kernel_pvt.h"
#include "../memory_pvt.h"

#include <OpenImageIO/imageio.h>
#include <OpenImageIO/parallel.h>

#include <algorithm>
#include <atomic>
#include <cstring>

namespace idmatte {

float SparseMatte::at(int x, int y) const
{
    if (pixels.empty() || x < bbox.xbegin || x >= bbox.xend || y < bbox.ybegin || y >= bbox.yend)
        return 0.f;
    return pixels[size_t(y - bbox.ybegin) * size_t(bbox.width()) + size_t(x - bbox.xbegin)];
}

namespace {
struct Box {
    int x0 = INT32_MAX, y0 = INT32_MAX, x1 = INT32_MIN, y1 = INT32_MIN;
    void add(int x, int y)
    {
        x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x + 1),
        y1 = std::max(y1, y + 1);
    }
    void add(const Box& b)
    {
        x0 = std::min(x0, b.x0), y0 = std::min(y0, b.y0), x1 = std::max(x1, b.x1),
        y1 = std::max(y1, b.y1);
    }
    bool empty() const { return x1 <= x0; }
    size_t area() const { return empty() ? 0 : size_t(x1 - x0) * size_t(y1 - y0); }
};

// covered[k]: does rank k of any of the `width` pixels at `cov` have coverage (not +-0)? The
// row is read as bits, four pixels at a time into 4 * depth lanes of OR, which the compiler
// turns into a few vector ORs per four pixels; the lanes are folded into ranks at the end.
template<int depth> void covered_lanes(const float* cov, size_t width, std::vector<bool>& covered)
{
    constexpr int lanes = 4 * depth;
    uint32_t acc[lanes] = {};
    size_t x = 0;
    for (; x + 4 <= width; x += 4, cov += lanes) {
        uint32_t bits[lanes];
        std::memcpy(bits, cov, sizeof(bits));
        for (int j = 0; j < lanes; ++j)
            acc[j] |= bits[j] << 1;  // the sign bit dropped: -0 is uncovered
    }
    for (; x < width; ++x, cov += depth)
        for (int k = 0; k < depth; ++k)
            acc[k] |= uint32_t(cov[k] != 0.f);
    for (int k = 0; k < depth; ++k)
        covered[size_t(k)] = (acc[k] | acc[k + depth] | acc[k + 2 * depth] | acc[k + 3 * depth]) != 0;
}

void covered_ranks(const float* cov, size_t width, std::vector<bool>& covered)
{
    switch (covered.size()) {
    case 1: return covered_lanes<1>(cov, width, covered);
    case 2: return covered_lanes<2>(cov, width, covered);
    case 3: return covered_lanes<3>(cov, width, covered);
    case 4: return covered_lanes<4>(cov, width, covered);
    case 5: return covered_lanes<5>(cov, width, covered);
    case 6: return covered_lanes<6>(cov, width, covered);
    case 7: return covered_lanes<7>(cov, width, covered);
    case 8: return covered_lanes<8>(cov, width, covered);
    default: {
        const size_t d = covered.size();
        std::fill(covered.begin(), covered.end(), false);
        for (size_t i = 0; i < width * d; ++i)
            if (cov[i] != 0.f)
                covered[i % d] = true;
    }
    }
}

// Manifest id -> dense slot: open addressing (IdTableShape), an id found in about one probe
// (std::unordered_map's node walk was a fifth of decrypt's time).
class SlotTable {
public:
    static constexpr uint32_t kNone = UINT32_MAX;

    explicit SlotTable(const Manifest& manifest)
        : m_shape(manifest.size()), m_ids(m_shape.size, 0), m_slots(m_shape.size, kNone)
    {
        for (const Manifest::Entry& e : manifest.entries()) {
            uint32_t i = m_shape.home(e.id);
            while (m_slots[i] != kNone && m_ids[i] != e.id)
                i = m_shape.next(i);
            if (m_slots[i] == kNone)
                m_ids[i] = e.id, m_slots[i] = m_count++;
        }
    }
    /// Distinct ids.
    uint32_t size() const { return m_count; }
    /// The slot of `id`, kNone when the manifest does not list it.
    uint32_t find(uint32_t id) const
    {
        for (uint32_t i = m_shape.home(id);; i = m_shape.next(i))
            if (m_slots[i] == kNone || m_ids[i] == id)
                return m_slots[i];
    }

private:
    pvt::IdTableShape m_shape;
    std::vector<uint32_t> m_ids;
    std::vector<uint32_t> m_slots;
    uint32_t m_count = 0;
};

// One id's matte over one strip of rows, cropped to its box there.
struct Piece {
    uint32_t slot;
    Box box;
    std::vector<float> pixels;
};

// Every manifest id's matte, assembled from the strips of one or more RankImages (a whole
// layer, or the bands of a stream) added top to bottom, then finished into SparseMattes.
class Decrypter {
public:
    Decrypter(const Manifest& manifest, std::string context, int nthreads)
        : m_manifest(manifest), m_context(std::move(context)), m_nthreads(nthreads),
          m_slots(manifest)
    {
        // Two tasks per thread (a core busy elsewhere does not hold the rest up), each with
        // its own box table, reused by every add(): a table holds a box per manifest id, and
        // manifests can have 100,000 names, so few tasks.
        int threads = nthreads;
        if (threads <= 0)
            OIIO::getattribute("threads", threads);
        m_tasks.resize(size_t(std::clamp(2 * threads, 1, 8)));
        for (Task& t : m_tasks)
            t.boxes.resize(m_slots.size());
    }

    // The pieces of rows `roi` of `ranks`, in parallel over strips.
    void add(const RankImage& ranks, OIIO::ROI roi)
    {
        const int strips = (roi.height() + kStripRows - 1) / kStripRows;
        const int tasks = std::min(int(m_tasks.size()), strips);
        pvt::for_each_band(roi, tasks, m_nthreads, [&](int task, int y0, int y1) {
            Task& t = m_tasks[size_t(task)];
            for (int y = y0; y < y1; y += kStripRows)
                add_strip(t, ranks, roi, y, std::min(y1, y + kStripRows));
        });
        for (Task& t : m_tasks) {  // in task order, so in row order
            for (Piece& p : t.pieces)
                m_pieces.push_back(std::move(p));
            t.pieces.clear();
        }
    }

    std::vector<SparseMatte> finish();

private:
    // The covered samples of one rank of one row that hold one id (possibly with uncovered
    // ones between them).
    struct Span {
        int y;
        uint32_t k;
        int x0, x1;
        uint32_t slot;
    };
    struct Task {
        std::vector<Box> boxes;   // per slot, within the current strip
        std::vector<Span> spans;  // of the current strip
        std::vector<uint32_t> touched;  // the slots whose box is not empty
        std::vector<uint32_t> piece_of;  // per touched slot, its piece in `pieces`
        std::vector<Piece> pieces;
    };
    // 16 rows of 1080p at depth 6 are 1.5 MB: the fill reads the strip back from cache.
    static constexpr int kStripRows = 16;

    void add_strip(Task& t, const RankImage& ranks, OIIO::ROI roi, int y0, int y1);
    // Calls f(y, k, xbegin, xend, slot) for every run of rows [y0, y1): see the definition.
    template<class F>
    void for_each_run(const RankImage& ranks, OIIO::ROI roi, int y0, int y1, F&& f) const;

    const Manifest& m_manifest;
    std::string m_context;
    int m_nthreads;
    SlotTable m_slots;  // the manifest's distinct ids, each with a dense slot index
    std::vector<Task> m_tasks;
    std::vector<Piece> m_pieces;
    std::atomic<size_t> m_piece_bytes{ 0 };
};

// A run is a maximal span of neighbouring pixels whose rank k holds the same manifest id (its
// coverage may be 0 in places). Objects are mostly wider than a pixel, so the box and crop work
// is done per run, not per sample, and the id table is consulted where an edge is crossed.
template<class F>
void Decrypter::for_each_run(const RankImage& ranks, OIIO::ROI roi, int y0, int y1, F&& f) const
{
    const size_t d = size_t(ranks.depth());
    std::vector<bool> covered(d);
    const size_t width = size_t(roi.width());
    for (int y = y0; y < y1; ++y) {
        // Renders fill few ranks (the rest hold id 0 with coverage 0): a rank with no coverage
        // anywhere in the row has neither box nor crop work, and finding out costs one
        // contiguous read of the row's coverage instead of a walk of its ids.
        covered_ranks(ranks.coverage(roi.xbegin, y), width, covered);
        const uint32_t* row = ranks.ids(roi.xbegin, y);
        for (size_t k = 0; k < d; ++k) {
            if (!covered[k])
                continue;
            const uint32_t* ids = row + k;
            for (size_t x = 0; x < width;) {
                const uint32_t id = ids[x * d];
                size_t end = x + 1;
                while (end < width && ids[end * d] == id)
                    ++end;
                const uint32_t slot = m_slots.find(id);
                if (slot != SlotTable::kNone)
                    f(y, k, roi.xbegin + int(x), roi.xbegin + int(end), slot);
                x = end;
            }
        }
    }
}

void Decrypter::add_strip(Task& t, const RankImage& ranks, OIIO::ROI roi, int y0, int y1)
{
    const size_t d = size_t(ranks.depth());
    // The scan: each id's covered spans in the strip (a run's uncovered ends trimmed), kept,
    // and its box there.
    t.spans.clear();
    for_each_run(ranks, roi, y0, y1, [&](int y, size_t k, int x0, int x1, uint32_t slot) {
        const float* cov = ranks.coverage(x0, y) + k;
        int first = x0, last = x1 - 1;
        while (first <= last && cov[size_t(first - x0) * d] == 0.f)
            ++first;
        while (last > first && cov[size_t(last - x0) * d] == 0.f)
            --last;
        if (first > last)
            return;
        Box& b = t.boxes[slot];
        if (b.empty())
            t.touched.push_back(slot);
        b.add(first, y);
        b.add(last, y);
        t.spans.push_back({ y, uint32_t(k), first, last + 1, slot });
    });
    if (t.touched.empty())
        return;
    if (t.piece_of.size() < t.boxes.size())
        t.piece_of.resize(t.boxes.size());
    size_t bytes = 0;
    for (uint32_t slot : t.touched) {
        t.piece_of[slot] = uint32_t(t.pieces.size());
        const Box& b = t.boxes[slot];
        t.pieces.push_back({ slot, b, std::vector<float>(b.area(), 0.f) });
        bytes += b.area() * sizeof(float);
    }
    // The pieces never add up to more than the crops, so this refuses what decrypt cannot hold
    // before it is all allocated.
    if (pvt::exceeds_physical_memory(m_piece_bytes += bytes))
        throw Error(ErrorKind::Resource, m_context,
                    "decrypt: the " + std::to_string(m_slots.size())
                        + " mattes need more than the machine's memory (their ids are spread "
                          "over the frame); decrypt a smaller region or extract fewer names "
                          "with a matte list");
    // Fill the pieces from the spans, while the strip is in cache (an uncovered sample inside a
    // span adds 0, which changes nothing). Spans are in row then rank order, so each pixel
    // sums its ranks in rank order.
    for (const Span& span : t.spans) {
        Piece& piece = t.pieces[t.piece_of[span.slot]];
        const Box& b = piece.box;
        const float* cov = ranks.coverage(span.x0, span.y) + span.k;
        float* out = piece.pixels.data()
                     + size_t(span.y - b.y0) * size_t(b.x1 - b.x0) + size_t(span.x0 - b.x0);
        for (int n = 0, count = span.x1 - span.x0; n < count; ++n)
            out[n] += cov[size_t(n) * d];
    }
    for (uint32_t slot : t.touched)
        t.boxes[slot] = Box();
    t.touched.clear();
}

std::vector<SparseMatte> Decrypter::finish()
{
    const size_t nslots = m_slots.size();
    // Each id's pieces, in row order, and its box over the whole frame.
    std::vector<uint32_t> first(nslots + 1, 0);
    for (const Piece& p : m_pieces)
        ++first[p.slot + 1];
    for (size_t s = 0; s < nslots; ++s)
        first[s + 1] += first[s];
    std::vector<uint32_t> order(m_pieces.size());
    {
        std::vector<uint32_t> next(first.begin(), first.end() - 1);
        for (size_t i = 0; i < m_pieces.size(); ++i)
            order[next[m_pieces[i].slot]++] = uint32_t(i);
    }
    std::vector<Box> boxes(nslots);
    size_t total = 0;
    for (size_t s = 0; s < nslots; ++s) {
        for (uint32_t i = first[s]; i < first[s + 1]; ++i)
            boxes[s].add(m_pieces[order[i]].box);
        total += boxes[s].area();
    }
    if (pvt::exceeds_physical_memory(total * sizeof(float)))
        throw Error(ErrorKind::Resource, m_context,
                    "decrypt: the " + std::to_string(nslots) + " mattes need "
                        + std::to_string((total * sizeof(float)) >> 20)
                        + " MiB (their ids are spread over the frame); decrypt a smaller region "
                          "or extract fewer names with a matte list");
    // Crop by crop (in parallel: at UHD the crops are tens of MB), each piece copied in and
    // then freed: the memory is the crops plus the pieces not yet copied, never twice the crops.
    std::vector<std::vector<float>> crops(nslots);
    FirstException failed;
    OIIO::parallel_for(
        uint64_t(0), uint64_t(nslots),
        [&](uint64_t s) {
            if (boxes[s].empty())
                return;
            failed.run([&] {
                const Box& b = boxes[s];
                crops[s].assign(b.area(), 0.f);
                const size_t width = size_t(b.x1 - b.x0);
                for (uint32_t i = first[s]; i < first[s + 1]; ++i) {
                    Piece& p = m_pieces[order[i]];
                    const size_t pw = size_t(p.box.x1 - p.box.x0);
                    for (int y = p.box.y0; y < p.box.y1; ++y)
                        std::copy_n(p.pixels.data() + size_t(y - p.box.y0) * pw, pw,
                                    crops[s].data() + size_t(y - b.y0) * width
                                        + size_t(p.box.x0 - b.x0));
                    std::vector<float>().swap(p.pixels);
                }
            });
        },
        OIIO::paropt(m_nthreads));
    failed.rethrow();
    m_pieces.clear();

    // Names sharing an id (hash collisions) each get a copy; the last of them takes the crop.
    std::vector<uint32_t> users(nslots, 0);
    for (const Manifest::Entry& e : m_manifest.entries())
        ++users[m_slots.find(e.id)];
    std::vector<SparseMatte> out;
    out.reserve(m_manifest.size());
    for (const Manifest::Entry& e : m_manifest.entries()) {
        const uint32_t s = m_slots.find(e.id);
        SparseMatte m;
        m.name = e.name;
        m.id = e.id;
        if (!boxes[s].empty()) {
            m.bbox = OIIO::ROI(boxes[s].x0, boxes[s].x1, boxes[s].y0, boxes[s].y1);
            m.pixels = --users[s] == 0 ? std::move(crops[s]) : crops[s];
        }
        out.push_back(std::move(m));
    }
    return out;
}

}  // namespace

std::vector<SparseMatte> decrypt(const RankImage& ranks, const Manifest& manifest, OIIO::ROI roi,
                                 int nthreads)
{
    roi = pvt::resolve_roi(ranks, roi);
    Decrypter decrypter(manifest, ranks.context(), nthreads);
    decrypter.add(ranks, roi);
    return decrypter.finish();
}

std::vector<SparseMatte> decrypt(const Layer& layer, int nthreads)
{
    if (const auto all = pvt::ranks_to_reuse(layer, nthreads))
        return decrypt(*all, layer.manifest(), {}, nthreads);
    Decrypter decrypter(layer.manifest(), layer.context(), nthreads);
    layer.stream_ranks([&](const RankImage& band) { decrypter.add(band, band.roi()); }, 128,
                       nthreads);
    return decrypter.finish();
}

OIIO::ImageBuf expand(const SparseMatte& matte, OIIO::ROI region, OIIO::ROI display)
{
    OIIO::ImageSpec spec(region.width(), region.height(), 1, OIIO::TypeDesc::FLOAT);
    spec.x = region.xbegin;
    spec.y = region.ybegin;
    spec.full_x = display.xbegin;
    spec.full_y = display.ybegin;
    spec.full_width = display.width();
    spec.full_height = display.height();
    spec.channelnames = { "A" };
    spec.alpha_channel = -1;
    OIIO::ImageBuf dst(spec, OIIO::InitializePixels::Yes);
    float* out = static_cast<float*>(dst.localpixels());
    if (!matte.pixels.empty()) {
        const OIIO::ROI r = OIIO::roi_intersection(matte.bbox, region);
        for (int y = r.ybegin; y < r.yend; ++y)
            for (int x = r.xbegin; x < r.xend; ++x)
                out[size_t(y - region.ybegin) * size_t(region.width()) + size_t(x - region.xbegin)]
                    = matte.at(x, y);
    }
    return dst;
}

}  // namespace idmatte
