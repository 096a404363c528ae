// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#include <idmatte/error.h>
#include <idmatte/filter.h>
#include <idmatte/metadata.h>
#include <idmatte/sampler.h>

#include <OpenImageIO/imagebufalgo_util.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>

namespace idmatte {

LayerRef RenderResult::find_layer(std::string_view name) const
{
    for (const LayerRef& layer : layers)
        if (layer->name() == name)
            return layer;
    return nullptr;
}

namespace {

// One rank of a rendered pixel: the layout of the image handed to Layer::from_imagebuf
// (channel pairs id, coverage per rank, interleaved per pixel).
struct RankSample {
    uint32_t id = 0;
    float coverage = 0.f;
};

    constexpr const char* k_layer_names[3] = { "CryptoObject", "CryptoMaterial", "CryptoAsset" };
    constexpr double k_pi = 3.14159265358979323846;
    // Objects are binned into square tiles of this many pixels, so a sample tests only the
    // objects whose swept bounds touch its tile.
    constexpr int k_tile = 16;
    // A band of rows shades (2K+1) rows of sample cells at a time; bands are split in x so that
    // this many samples at most are held, whatever the sample count and image width.
    constexpr int64_t k_band_samples = int64_t(1) << 20;

    // --- counter-based random numbers ---------------------------------------------------------

    // splitmix64's finaliser: a bijection of 64 bits with full avalanche.
    inline uint64_t mix64(uint64_t z)
    {
        z += 0x9e3779b97f4a7c15ull;
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }

    enum Dim : uint32_t { DimX, DimY, DimTime, DimLensU, DimLensV, DimTimePerm, DimLensPerm };

    // The key of one sample cell; every random number of the cell derives from it.
    inline uint64_t cell_key(uint64_t seed, int x, int y)
    {
        uint64_t h = mix64(seed);
        h = mix64(h ^ uint64_t(uint32_t(x)));
        return mix64(h ^ (uint64_t(uint32_t(y)) << 32));
    }

    inline uint32_t draw_u32(uint64_t cell, uint32_t index, Dim dim)
    {
        return uint32_t(mix64(cell ^ ((uint64_t(index) << 8) | dim)) >> 32);
    }

    // A uniform number in [0, 1) with 32 bits: i + u stays exact in double for any stratum
    // index i, so a jittered sample never lands on the next stratum's edge by rounding.
    inline double draw(uint64_t cell, uint32_t index, Dim dim)
    {
        return draw_u32(cell, index, dim) * (1.0 / 4294967296.0);
    }

    // Fisher-Yates with keyed draws: the same permutation for the same cell, always.
    void shuffle(std::vector<uint32_t>& perm, uint32_t n, uint64_t cell, Dim dim)
    {
        perm.resize(n);
        for (uint32_t i = 0; i < n; ++i)
            perm[i] = i;
        for (uint32_t i = n; i > 1; --i) {
            const uint32_t j = uint32_t((uint64_t(draw_u32(cell, i - 1, dim)) * i) >> 32);
            std::swap(perm[i - 1], perm[j]);
        }
    }

    // Shirley and Chiu's concentric map: [0,1)^2 -> unit disc, area-preserving.
    inline void concentric_disc(double u, double v, double& x, double& y)
    {
        const double a = 2.0 * u - 1.0, b = 2.0 * v - 1.0;
        if (a == 0.0 && b == 0.0) {
            x = y = 0.0;
            return;
        }
        double r, phi;
        if (std::fabs(a) > std::fabs(b)) {
            r = a;
            phi = (k_pi / 4.0) * (b / a);
        } else {
            r = b;
            phi = (k_pi / 2.0) - (k_pi / 4.0) * (a / b);
        }
        x = r * std::cos(phi);
        y = r * std::sin(phi);
    }

    // --- the prepared scene -------------------------------------------------------------------

    struct Bounds {
        double x0, y0, x1, y1;
    };

    struct Prepared {
        const SceneObject* object;
        double opacity;
        Bounds shape_bounds;  // of the shape at rest
        Bounds swept;         // over the shutter and the defocus disc
        uint32_t ids[3];      // per layer
    };

    Bounds shape_bounds(const Shape& s)
    {
        switch (s.type) {
        case ShapeType::Disc:
            return { s.center[0] - s.radius, s.center[1] - s.radius, s.center[0] + s.radius,
                     s.center[1] + s.radius };
        case ShapeType::Rect: return { s.min[0], s.min[1], s.max[0], s.max[1] };
        case ShapeType::Polygon: {
            Bounds b { std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                       std::numeric_limits<double>::lowest(),
                       std::numeric_limits<double>::lowest() };
            for (const auto& p : s.points) {
                b.x0 = std::min(b.x0, p[0]);
                b.y0 = std::min(b.y0, p[1]);
                b.x1 = std::max(b.x1, p[0]);
                b.y1 = std::max(b.y1, p[1]);
            }
            return b;
        }
        }
        return { 0, 0, 0, 0 };
    }

    // Nonzero winding number (Sunday's crossing form): counts signed crossings of a ray to +x.
    bool inside_polygon(const std::vector<std::array<double, 2>>& pts, double x, double y)
    {
        int winding = 0;
        const size_t n = pts.size();
        for (size_t i = 0, j = n - 1; i < n; j = i++) {
            const auto& a = pts[j];
            const auto& b = pts[i];
            const double side = (b[0] - a[0]) * (y - a[1]) - (x - a[0]) * (b[1] - a[1]);
            if (a[1] <= y) {
                if (b[1] > y && side > 0)
                    ++winding;
            } else if (b[1] <= y && side < 0) {
                --winding;
            }
        }
        return winding != 0;
    }

    inline bool inside(const Prepared& o, double x, double y)
    {
        const Bounds& b = o.shape_bounds;
        if (x < b.x0 || y < b.y0 || x >= b.x1 || y >= b.y1)
            return false;
        const Shape& s = o.object->shape;
        switch (s.type) {
        case ShapeType::Disc: {
            const double dx = x - s.center[0], dy = y - s.center[1];
            return dx * dx + dy * dy < s.radius * s.radius;
        }
        case ShapeType::Rect: return true;  // the bounds test is the half-open rect test
        case ShapeType::Polygon: return inside_polygon(s.points, x, y);
        }
        return false;
    }

    // What one sample saw: its position and the weights of the surfaces it went through.
    struct Hit {
        uint32_t object;
        double weight;
    };
    struct Sample {
        double x, y;
        double null_weight;
        uint32_t hit_begin, hit_count;
    };
    // One row of sample cells, shaded.
    struct ShadedRow {
        int cy = std::numeric_limits<int>::min();
        std::vector<Sample> samples;  // cell-major, `samples` per cell
        std::vector<Hit> hits;
    };

    class Renderer {
    public:
        Renderer(const Scene& scene, OIIO::ROI roi)
            : m_scene(scene)
            , m_roi(roi)
            , m_filter(scene.filter)
            , m_nsamples(uint32_t(scene.samples))
            , m_grid(uint32_t(std::floor(std::sqrt(double(scene.samples)))))
        {
            // floor(sqrt) may be off by one for large squares in floating point: fix it exactly.
            while (uint64_t(m_grid + 1) * (m_grid + 1) <= m_nsamples)
                ++m_grid;
            while (uint64_t(m_grid) * m_grid > m_nsamples)
                --m_grid;
            m_reach = m_filter.reach_cells();
            prepare_objects();
            build_tiles();
        }

        // Render the pixels of `chunk` into the output arrays (pixel-major over m_roi).
        void render_chunk(const OIIO::ROI& chunk, float* beauty,
                          std::vector<RankSample>* ranks) const
        {
            const int k = m_reach;
            const int64_t per_column = int64_t(m_nsamples) * (2 * k + 1);
            const int band = int(std::max<int64_t>(1, k_band_samples / per_column - 2 * k));
            for (int x0 = chunk.xbegin; x0 < chunk.xend; x0 += band)
                render_band(x0, std::min(chunk.xend, x0 + band), chunk.ybegin, chunk.yend, beauty,
                            ranks);
        }

    private:
        void prepare_objects()
        {
            const Scene& s = m_scene;
            const double t0 = s.shutter[0], t1 = s.shutter[1];
            for (const SceneObject& o : s.objects) {
                Prepared p;
                p.object = &o;
                p.opacity = o.opacity;
                p.shape_bounds = shape_bounds(o.shape);
                const double mx0 = std::min(o.motion[0] * t0, o.motion[0] * t1);
                const double mx1 = std::max(o.motion[0] * t0, o.motion[0] * t1);
                const double my0 = std::min(o.motion[1] * t0, o.motion[1] * t1);
                const double my1 = std::max(o.motion[1] * t0, o.motion[1] * t1);
                const Bounds& b = p.shape_bounds;
                // Padded so that rounding in the offset arithmetic can never make the early
                // out in shade() reject a sample the exact shape test would accept.
                auto pad = [](double v) { return 1e-9 * (1.0 + std::fabs(v)); };
                p.swept = { b.x0 + mx0 - o.defocus, b.y0 + my0 - o.defocus,
                            b.x1 + mx1 + o.defocus, b.y1 + my1 + o.defocus };
                p.swept.x0 -= pad(p.swept.x0);
                p.swept.y0 -= pad(p.swept.y0);
                p.swept.x1 += pad(p.swept.x1);
                p.swept.y1 += pad(p.swept.y1);
                const LayerNames names = layer_names(o, s.strip_namespaces);
                p.ids[0] = hash_name(names.object, s.hash);
                p.ids[1] = hash_name(names.material, s.hash);
                p.ids[2] = hash_name(names.asset, s.hash);
                if (o.motion[0] != 0.0 || o.motion[1] != 0.0)
                    m_need_time = true;
                if (o.defocus > 0.0)
                    m_need_lens = true;
                m_objects.push_back(std::move(p));
            }
            // Front to back: smaller z first; at equal z the later object is nearer.
            m_order.resize(m_objects.size());
            for (uint32_t i = 0; i < m_order.size(); ++i)
                m_order[i] = i;
            std::stable_sort(m_order.begin(), m_order.end(), [&](uint32_t a, uint32_t b) {
                const double za = s.objects[a].z, zb = s.objects[b].z;
                return za != zb ? za < zb : a > b;
            });
        }

        void build_tiles()
        {
            const int k = m_reach;
            m_tx0 = m_roi.xbegin - k;
            m_ty0 = m_roi.ybegin - k;
            m_ntx = (m_roi.width() + 2 * k + k_tile - 1) / k_tile;
            m_nty = (m_roi.height() + 2 * k + k_tile - 1) / k_tile;
            m_tiles.assign(size_t(m_ntx) * m_nty, {});
            auto tile_of = [](double v, int origin, int n) {
                const double t = std::floor((v - origin) / k_tile);
                return int(std::clamp(t, -1.0, double(n)));
            };
            for (uint32_t index : m_order) {
                const Prepared& o = m_objects[index];
                if (o.opacity <= 0.0)
                    continue;  // contributes nothing and hides nothing
                const int tx0 = std::max(0, tile_of(o.swept.x0, m_tx0, m_ntx));
                const int tx1 = std::min(m_ntx - 1, tile_of(o.swept.x1, m_tx0, m_ntx));
                const int ty0 = std::max(0, tile_of(o.swept.y0, m_ty0, m_nty));
                const int ty1 = std::min(m_nty - 1, tile_of(o.swept.y1, m_ty0, m_nty));
                for (int ty = ty0; ty <= ty1; ++ty)
                    for (int tx = tx0; tx <= tx1; ++tx)
                        m_tiles[size_t(ty) * m_ntx + tx].push_back(index);
            }
        }

        // Generate and shade the samples of cells [cx0, cx1) of row cy.
        void shade_row(int cy, int cx0, int cx1, ShadedRow& row,
                       std::vector<uint32_t>& time_perm, std::vector<uint32_t>& lens_perm) const
        {
            row.cy = cy;
            row.samples.clear();
            row.hits.clear();
            const uint32_t N = m_nsamples, n = m_grid, n2 = n * n;
            const double t0 = m_scene.shutter[0], t1 = m_scene.shutter[1];
            for (int cx = cx0; cx < cx1; ++cx) {
                const uint64_t cell = cell_key(m_scene.seed, cx, cy);
                if (m_need_time)
                    shuffle(time_perm, N, cell, DimTimePerm);
                if (m_need_lens)
                    shuffle(lens_perm, N, cell, DimLensPerm);
                for (uint32_t i = 0; i < N; ++i) {
                    Sample s;
                    const double u = draw(cell, i, DimX), v = draw(cell, i, DimY);
                    if (i < n2) {
                        s.x = cx + ((i % n) + u) / n;
                        s.y = cy + ((i / n) + v) / n;
                    } else {
                        s.x = cx + u;
                        s.y = cy + v;
                    }
                    double t = 0.0;
                    if (m_need_time)
                        t = t0 + (t1 - t0) * ((time_perm[i] + draw(cell, i, DimTime)) / N);
                    LensPoint lens { cell, i, m_need_lens ? lens_perm[i] : 0u, n };
                    shade(s, t, lens, row.hits);
                    row.samples.push_back(s);
                }
            }
        }

        // The lens point of one sample, computed only when a defocused object needs it (the
        // concentric map's sin/cos would otherwise dominate scenes with a few defocused objects).
        // A pure function of the sample, so laziness cannot change the result.
        struct LensPoint {
            uint64_t cell;
            uint32_t index, stratum, grid;
            bool done = false;
            double x = 0.0, y = 0.0;
            void get(double& lx, double& ly)
            {
                if (!done) {
                    double u = draw(cell, index, DimLensU), v = draw(cell, index, DimLensV);
                    if (stratum < grid * grid) {
                        u = ((stratum % grid) + u) / grid;
                        v = ((stratum / grid) + v) / grid;
                    }
                    concentric_disc(u, v, x, y);
                    done = true;
                }
                lx = x;
                ly = y;
            }
        };

        void shade(Sample& s, double t, LensPoint& lens, std::vector<Hit>& hits) const
        {
            s.hit_begin = uint32_t(hits.size());
            double transmitted = 1.0, held_out = 0.0;
            const int tx = std::clamp(int(std::floor((s.x - m_tx0) / k_tile)), 0, m_ntx - 1);
            const int ty = std::clamp(int(std::floor((s.y - m_ty0) / k_tile)), 0, m_nty - 1);
            for (uint32_t index : m_tiles[size_t(ty) * m_ntx + tx]) {
                const Prepared& o = m_objects[index];
                // The swept bounds hold every position the shape takes: a cheap early out.
                if (s.x < o.swept.x0 || s.y < o.swept.y0 || s.x >= o.swept.x1
                    || s.y >= o.swept.y1)
                    continue;
                const SceneObject& so = *o.object;
                double qx = s.x - so.motion[0] * t, qy = s.y - so.motion[1] * t;
                if (so.defocus > 0.0) {
                    double lx, ly;
                    lens.get(lx, ly);
                    qx -= so.defocus * lx;
                    qy -= so.defocus * ly;
                }
                if (!inside(o, qx, qy))
                    continue;
                // A holdout's share goes to the null id; it still hides what lies behind it.
                if (so.holdout)
                    held_out += transmitted * o.opacity;
                else
                    hits.push_back({ index, transmitted * o.opacity });
                transmitted *= 1.0 - o.opacity;
                if (transmitted == 0.0)
                    break;  // an opaque surface hides everything behind it
            }
            s.hit_count = uint32_t(hits.size()) - s.hit_begin;
            s.null_weight = transmitted + held_out;
        }

        void render_band(int x0, int x1, int y0, int y1, float* beauty,
                         std::vector<RankSample>* ranks) const
        {
            const int k = m_reach;
            const int cx0 = x0 - k, cx1 = x1 + k;
            const int nrows = 2 * k + 1;
            std::vector<ShadedRow> ring(static_cast<size_t>(nrows));
            std::vector<uint32_t> time_perm, lens_perm;
            std::vector<Hit> acc;  // per-object weights of the current pixel
            std::vector<std::pair<uint32_t, double>> ids;
            const int depth = m_scene.depth;
            const size_t roi_w = size_t(m_roi.width());

            for (int y = y0; y < y1; ++y) {
                for (int cy = y - k; cy <= y + k; ++cy) {
                    ShadedRow& row = ring[size_t(((cy % nrows) + nrows) % nrows)];
                    if (row.cy != cy)
                        shade_row(cy, cx0, cx1, row, time_perm, lens_perm);
                }
                for (int x = x0; x < x1; ++x) {
                    acc.clear();
                    double null_w = 0.0;
                    const double px = x + 0.5, py = y + 0.5;
                    // The fixed summation order (cells top to bottom, left to right, samples in
                    // index order) is what makes pixels independent of the thread split.
                    for (int cy = y - k; cy <= y + k; ++cy) {
                        const ShadedRow& row = ring[size_t(((cy % nrows) + nrows) % nrows)];
                        const Sample* s = row.samples.data() + size_t(x - k - cx0) * m_nsamples;
                        const Sample* end = s + size_t(2 * k + 1) * m_nsamples;
                        for (; s != end; ++s) {
                            const double dx = s->x - px, dy = s->y - py;
                            if (!m_filter.reaches(dx, dy))
                                continue;
                            const double f = m_filter.eval(dx, dy);
                            null_w += f * s->null_weight;
                            for (uint32_t h = 0; h < s->hit_count; ++h) {
                                const Hit& hit = row.hits[s->hit_begin + h];
                                add(acc, hit.object, f * hit.weight);
                            }
                        }
                    }
                    finish_pixel(x, y, acc, null_w, ids, depth, roi_w, beauty, ranks);
                }
            }
        }

        static void add(std::vector<Hit>& acc, uint32_t key, double w)
        {
            for (auto& a : acc)
                if (a.object == key) {
                    a.weight += w;
                    return;
                }
            acc.push_back({ key, w });
        }

        void finish_pixel(int x, int y, const std::vector<Hit>& acc, double null_w,
                          std::vector<std::pair<uint32_t, double>>& ids, int depth,
                          size_t roi_w, float* beauty, std::vector<RankSample>* ranks) const
        {
            const size_t pixel = size_t(y - m_roi.ybegin) * roi_w + size_t(x - m_roi.xbegin);
            double surfaces = 0.0, rgb[3] = { 0.0, 0.0, 0.0 };
            for (const Hit& a : acc) {
                surfaces += a.weight;
                const auto& c = m_objects[a.object].object->color;
                for (int i = 0; i < 3; ++i)
                    rgb[i] += a.weight * c[i];
            }
            const double total = surfaces + null_w;
            const bool reached = total != 0.0 && std::isfinite(total);
            float* b = beauty + pixel * 4;
            for (int i = 0; i < 3; ++i)
                b[i] = reached ? float(rgb[i] / total) : 0.f;
            b[3] = reached ? float(surfaces / total) : 0.f;

            for (int layer = 0; layer < 3; ++layer) {
                ids.clear();
                for (const Hit& a : acc) {
                    const uint32_t id = m_objects[a.object].ids[layer];
                    auto it = std::find_if(ids.begin(), ids.end(),
                                           [id](const auto& e) { return e.first == id; });
                    if (it == ids.end())
                        ids.emplace_back(id, a.weight);
                    else
                        it->second += a.weight;
                }
                if (null_w != 0.0)
                    ids.emplace_back(0u, null_w);
                ids.erase(std::remove_if(ids.begin(), ids.end(),
                                         [](const auto& e) { return e.second == 0.0; }),
                          ids.end());
                std::sort(ids.begin(), ids.end(), [](const auto& a, const auto& b) {
                    const double ma = std::fabs(a.second), mb = std::fabs(b.second);
                    return ma != mb ? ma > mb : a.first < b.first;
                });
                RankSample* out = ranks[layer].data() + pixel * size_t(depth);
                for (int r = 0; r < depth; ++r) {
                    if (reached && r < int(ids.size()))
                        out[r] = { ids[size_t(r)].first, float(ids[size_t(r)].second / total) };
                    else
                        out[r] = { 0u, 0.f };
                }
            }
        }

        const Scene& m_scene;
        OIIO::ROI m_roi;
        Filter m_filter;
        uint32_t m_nsamples;
        uint32_t m_grid;
        int m_reach = 0;
        bool m_need_time = false;
        bool m_need_lens = false;
        std::vector<Prepared> m_objects;
        std::vector<uint32_t> m_order;  // front to back
        int m_tx0 = 0, m_ty0 = 0, m_ntx = 1, m_nty = 1;
        std::vector<std::vector<uint32_t>> m_tiles;  // per tile: objects front to back
    };

    Manifest layer_manifest(const Scene& scene, int layer)
    {
        std::vector<Manifest::Entry> entries;
        for (const SceneObject& o : scene.objects) {
            const LayerNames names = layer_names(o, scene.strip_namespaces);
            const std::string& name = layer == 0 ? names.object
                                      : layer == 1 ? names.material
                                                   : names.asset;
            entries.push_back({ name, hash_name(name, scene.hash) });
        }
        std::sort(entries.begin(), entries.end(),
                  [](const auto& a, const auto& b) { return a.name < b.name; });
        entries.erase(std::unique(entries.begin(), entries.end()), entries.end());
        return Manifest(std::move(entries));
    }

}  // namespace

RenderResult render(const Scene& scene, OIIO::ROI roi, int nthreads)
{
    // Cost limits protect parse_scene's callers from a typo in a file; a scene built in code is
    // its author's choice, so only the rules of the format are checked here.
    SceneLimits unlimited;
    unlimited.max_size = std::numeric_limits<int>::max();
    unlimited.max_samples_total = std::numeric_limits<int64_t>::max();
    unlimited.max_samples = std::numeric_limits<int>::max();
    unlimited.max_depth = std::numeric_limits<int>::max();
    unlimited.max_filter_width = std::numeric_limits<double>::max();
    unlimited.max_objects = std::numeric_limits<int64_t>::max();
    unlimited.max_polygon_points = std::numeric_limits<int64_t>::max();
    validate_scene(scene, "scene", unlimited);

    const OIIO::ROI full(0, scene.width, 0, scene.height, 0, 1, 0, 4);
    OIIO::ROI area = roi.defined() ? OIIO::roi_intersection(roi, full) : full;
    area.zbegin = 0;
    area.zend = 1;
    area.chbegin = 0;
    area.chend = 4;
    if (area.width() <= 0 || area.height() <= 0)
        throw Error(ErrorKind::Usage, {},
                    "the render ROI does not overlap the " + std::to_string(scene.width) + "x"
                        + std::to_string(scene.height) + " image");

    const Renderer renderer(scene, area);
    const size_t npixels = size_t(area.width()) * size_t(area.height());
    std::vector<float> beauty(npixels * 4);
    std::vector<RankSample> ranks[3];
    for (auto& r : ranks)
        r.resize(npixels * size_t(scene.depth));

    // Never let an exception escape a worker: keep the first and rethrow it here.
    FirstException first;
    OIIO::ImageBufAlgo::parallel_image(
        area, OIIO::paropt(nthreads, OIIO::paropt::SplitDir::Y), [&](OIIO::ROI chunk) {
            first.run([&] { renderer.render_chunk(chunk, beauty.data(), ranks); });
        });
    first.rethrow();

    RenderResult result;
    result.hash = scene.hash;
    OIIO::ImageSpec spec(area.width(), area.height(), 4, OIIO::TypeDesc::FLOAT);
    spec.x = area.xbegin;
    spec.y = area.ybegin;
    spec.full_x = 0;
    spec.full_y = 0;
    spec.full_width = scene.width;
    spec.full_height = scene.height;
    spec.channelnames = { "R", "G", "B", "A" };
    spec.alpha_channel = 3;
    result.beauty.reset(spec);
    result.beauty.set_pixels(area, OIIO::TypeDesc::FLOAT, beauty.data());
    for (int layer = 0; layer < 3; ++layer) {
        // The interleaved ranks are the rank channels of an image already (<name>NN.R G B A,
        // id then coverage per rank): wrap them, declare the layer, and read it as any layer.
        const std::string name = k_layer_names[layer];
        OIIO::ImageSpec rspec = spec;  // the beauty's windows
        rspec.nchannels = 2 * scene.depth;
        rspec.channelnames = rank_channel_names(name, scene.depth);
        rspec.alpha_channel = -1;
        set_cryptomatte_metadata(rspec.extra_attribs, name, scene.hash, layer_manifest(scene, layer));
        const OIIO::ImageBuf wrapped(rspec, ranks[layer].data());
        result.layers.push_back(Layer::from_imagebuf(wrapped, name));
        std::vector<RankSample>().swap(ranks[layer]);  // copied into the layer
    }
    return result;
}

}  // namespace idmatte
