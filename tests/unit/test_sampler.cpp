// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The reference sampler against ground truth derived on paper: areas of shapes, the product
// rule of transparency, the ramp of a moving edge, the ranking rule, Mitchell's negative lobe,
// and round trips through the EXR writer and the core's reader.
//
// Stratification bounds used below (N = n*n samples per pixel, box filter of width 1, so a pixel
// holds exactly its own N samples, one in each 1/n x 1/n stratum):
// - A stratum entirely inside (outside) a shape always has its sample inside (outside); only the
//   strata the boundary touches can be wrong, each by at most one sample = 1/N of a pixel.
// - A straight edge crossing a pixel touches one column of n strata: |error| <= n/N = 1/n.
// - A convex outline with bounding box W x H touches at most 2n(W + H) + 12 strata (split it
//   into 4 monotone arcs; an arc spanning a x b strata touches <= a + b + 1 + slack of the ends),
//   so the summed matte of a convex shape is within (2n(W + H) + 12) / N of its area: the hard
//   bound. The boundary samples are independent Bernoulli draws, so the error's standard
//   deviation is at most sqrt(count) / (2N); 6 sigma of that is the statistical bound. Both are
//   checked: the hard one can never fail, the statistical one would fail for a biased sampler.

#include "holdout_scene.h"
#include "test_util.h"

#include <idmatte/file.h>
#include <idmatte/filter.h>
#include <idmatte/matte.h>
#include <idmatte/sampler.h>

#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <thread>

using namespace idmatte;
namespace fs = std::filesystem;

namespace {

constexpr double k_pi = 3.14159265358979323846;

Scene make_scene(int w, int h, int samples, FilterType filter = FilterType::Box,
                 double width = 1.0)
{
    Scene s;
    s.width = w;
    s.height = h;
    s.samples = samples;
    s.filter = { filter, width };
    return s;
}

SceneObject rect(const std::string& name, double x0, double y0, double x1, double y1,
                 double z = 0.0, double opacity = 1.0)
{
    SceneObject o;
    o.name = name;
    o.z = z;
    o.opacity = opacity;
    o.shape.type = ShapeType::Rect;
    o.shape.min = { x0, y0 };
    o.shape.max = { x1, y1 };
    return o;
}

SceneObject disc(const std::string& name, double cx, double cy, double r)
{
    SceneObject o;
    o.name = name;
    o.shape.type = ShapeType::Disc;
    o.shape.center = { cx, cy };
    o.shape.radius = r;
    return o;
}

SceneObject polygon(const std::string& name, std::vector<std::array<double, 2>> pts)
{
    SceneObject o;
    o.name = name;
    o.shape.type = ShapeType::Polygon;
    o.shape.points = std::move(pts);
    return o;
}

const RankImage& object_ranks(const RenderResult& r)
{
    return *r.find_layer("CryptoObject")->ranks();
}

// The coverage of `id` at (x, y): the matte of one id (0 when absent).
double coverage(const RankImage& ranks, int x, int y, uint32_t id)
{
    const std::vector<idtest::Rank> p = idtest::ranks_at(ranks, x, y);
    double c = 0.0;
    for (int k = 0; k < ranks.depth(); ++k)
        if (p[k].id == id)
            c += p[k].coverage;
    return c;
}

double coverage(const RenderResult& r, int x, int y, const std::string& name)
{
    return coverage(object_ranks(r), x, y, hash_name(name));
}

double matte_sum(const RenderResult& r, const std::string& name)
{
    const RankImage& ranks = object_ranks(r);
    double sum = 0.0;
    for (int y = ranks.roi().ybegin; y < ranks.roi().yend; ++y)
        for (int x = ranks.roi().xbegin; x < ranks.roi().xend; ++x)
            sum += coverage(ranks, x, y, hash_name(name));
    return sum;
}

double rank_sum(const RankImage& ranks, int x, int y)
{
    double s = 0.0;
    for (int k = 0; k < ranks.depth(); ++k)
        s += ranks.coverage(x, y)[k];
    return s;
}

// The hard and the statistical (6 sigma) bound for the summed matte of a convex shape whose
// bounding box is w x h pixels, with n x n strata per pixel (see the top of the file).
struct AreaBounds {
    double hard, statistical;
};
AreaBounds convex_area_bounds(double w, double h, int n)
{
    const double strata = 2.0 * n * (w + h) + 12.0;
    const double N = double(n) * n;
    return { strata / N, 6.0 * std::sqrt(strata) / (2.0 * N) };
}

std::string read_bytes(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

// --- filters ---------------------------------------------------------------------------------

TEST(Filter, ShapesAndReach)
{
    const Filter gauss({ FilterType::Gaussian, 2.0 });
    EXPECT_FALSE(gauss.separable());
    EXPECT_EQ(gauss.radius(), 1.0);
    EXPECT_EQ(gauss.eval(0, 0), 1.0);
    EXPECT_DOUBLE_EQ(gauss.eval(0.3, 0.4), std::exp(-8.0 * 0.25 / 4.0));  // Arnold's formula
    EXPECT_EQ(gauss.eval(0.8, 0.61), 0.0);  // r > w/2
    EXPECT_EQ(gauss.reach_cells(), 1);

    const Filter box({ FilterType::Box, 1.0 });
    EXPECT_TRUE(box.separable());
    EXPECT_EQ(box.reach_cells(), 0);
    EXPECT_TRUE(box.reaches(-0.5, -0.5));  // half-open: one pixel per sample
    EXPECT_FALSE(box.reaches(0.5, 0.0));
    EXPECT_FALSE(box.reaches(0.0, 0.5));

    const Filter tri({ FilterType::Triangle, 2.0 });
    EXPECT_DOUBLE_EQ(tri.eval(0.5, 0.25), 0.5 * 0.75);

    // Mitchell B = C = 1/3 at x = 1.5 of its [-2, 2] support: (-7/3 x^3 + 12 x^2 - 20 x + 32/3)/6.
    const Filter mitchell({ FilterType::Mitchell, 4.0 });
    const double m15 = (-7.0 / 3.0 * 3.375 + 12.0 * 2.25 - 20.0 * 1.5 + 32.0 / 3.0) / 6.0;
    const double m0 = (6.0 - 2.0 / 3.0) / 6.0;
    EXPECT_LT(m15, 0.0);
    EXPECT_NEAR(mitchell.eval(1.5, 0.0), m15 * m0, 1e-15);
    EXPECT_EQ(mitchell.reach_cells(), 2);

    const Filter bh({ FilterType::BlackmanHarris, 3.0 });
    EXPECT_NEAR(bh.eval(0, 0), 0.35875 + 0.48829 + 0.14128 + 0.01168, 1e-12);
    EXPECT_LT(bh.eval(1.49, 0.0), 1e-3);
    EXPECT_EQ(bh.eval(1.5, 0.0), 0.0);
}

// --- shapes and areas ------------------------------------------------------------------------

TEST(Sampler, EdgeOnStratumBoundaryIsExact)
{
    // n = 16; an edge at x = 1.25 lies on a stratum boundary (4/16): no stratum straddles it.
    Scene s = make_scene(4, 3, 256);
    s.objects.push_back(rect("r", -1, -1, 1.25, 5));
    const RenderResult r = render(s);
    for (int y = 0; y < 3; ++y) {
        EXPECT_EQ(coverage(r, 0, y, "r"), 1.0);
        EXPECT_EQ(coverage(r, 1, y, "r"), 0.25);
        EXPECT_EQ(coverage(object_ranks(r), 1, y, 0u), 0.75);  // the null id takes the rest
        EXPECT_EQ(coverage(r, 2, y, "r"), 0.0);
    }
}

TEST(Sampler, FractionalEdgeWithinStratificationBound)
{
    // Vertical edge at x = 1.3 and horizontal edge at y = 2.7 over 64 rows/columns; per pixel the
    // error is at most 1/n (one straddled column of strata). The mean over the 64 pixels of a
    // column has sigma <= sqrt(n)/(2N)/8, so 6 sigma = 0.0059 for n = 16.
    const int n = 16;
    for (uint64_t seed : { 0u, 1u, 99u }) {
        Scene s = make_scene(64, 64, n * n);
        s.seed = seed;
        s.objects.push_back(rect("v", -1, -1, 1.3, 65));
        s.objects.push_back(rect("h", 4, -1, 65, 2.7));
        const RenderResult r = render(s);
        double mean_v = 0.0, mean_h = 0.0;
        for (int i = 8; i < 64; ++i) {
            const double cv = coverage(r, 1, i, "v"), ch = coverage(r, i, 2, "h");
            EXPECT_LE(std::fabs(cv - 0.3), 1.0 / n + 1e-7) << "seed " << seed << " row " << i;
            EXPECT_LE(std::fabs(ch - 0.7), 1.0 / n + 1e-7) << "seed " << seed << " column " << i;
            mean_v += cv / 56.0;
            mean_h += ch / 56.0;
        }
        const double six_sigma = 6.0 * std::sqrt(double(n)) / (2.0 * n * n) / std::sqrt(56.0);
        EXPECT_NEAR(mean_v, 0.3, six_sigma);
        EXPECT_NEAR(mean_h, 0.7, six_sigma);
    }
}

TEST(Sampler, DiscMatteSumsToItsArea)
{
    const int n = 16;
    const double radius = 10.0;
    Scene s = make_scene(32, 32, n * n);
    s.objects.push_back(disc("d", 16.3, 15.7, radius));
    const RenderResult r = render(s);
    const double area = k_pi * radius * radius;
    const AreaBounds b = convex_area_bounds(2 * radius, 2 * radius, n);
    const double sum = matte_sum(r, "d");
    EXPECT_NEAR(sum, area, b.hard);
    EXPECT_NEAR(sum, area, b.statistical);
    // Deep inside and far outside are exact.
    EXPECT_EQ(coverage(r, 16, 15, "d"), 1.0);
    EXPECT_EQ(coverage(r, 1, 1, "d"), 0.0);
}

TEST(Sampler, TriangleMatteSumsToItsArea)
{
    const int n = 16;
    const std::vector<std::array<double, 2>> pts = { { 3.2, 4.1 }, { 28.7, 6.3 }, { 12.5, 27.9 } };
    Scene s = make_scene(32, 32, n * n);
    s.objects.push_back(polygon("t", pts));
    const RenderResult r = render(s);
    const double area = 0.5
                        * std::fabs((pts[1][0] - pts[0][0]) * (pts[2][1] - pts[0][1])
                                    - (pts[2][0] - pts[0][0]) * (pts[1][1] - pts[0][1]));
    const AreaBounds b = convex_area_bounds(28.7 - 3.2, 27.9 - 4.1, n);
    const double sum = matte_sum(r, "t");
    EXPECT_NEAR(sum, area, b.hard);
    EXPECT_NEAR(sum, area, b.statistical);
    // The clockwise order gives the same area: orientation does not matter.
    s.objects[0].shape.points = { pts[2], pts[1], pts[0] };
    EXPECT_NEAR(matte_sum(render(s), "t"), area, b.statistical);
}

TEST(Sampler, PolygonFillsByNonzeroWinding)
{
    // A square traversed twice has winding number 2 inside: nonzero fills it (even-odd would not).
    Scene s = make_scene(8, 8, 16);
    s.objects.push_back(polygon("twice", { { 2, 2 }, { 6, 2 }, { 6, 6 }, { 2, 6 }, { 2, 2 },
                                           { 6, 2 }, { 6, 6 }, { 2, 6 } }));
    const RenderResult r = render(s);
    EXPECT_EQ(matte_sum(r, "twice"), 16.0);
    EXPECT_EQ(coverage(r, 3, 3, "twice"), 1.0);
    EXPECT_EQ(coverage(r, 1, 3, "twice"), 0.0);
}

TEST(Sampler, NonSquareSampleCountStaysUnbiased)
{
    // 8 samples: a 2 x 2 grid plus 4 uniform ones. A half-pixel edge at x = 0.5 is then exact for
    // the grid part; the uniform part is a binomial(4, 1/2) per pixel. Over 64 x 64 pixels the
    // mean is within 6 sigma = 6 * sqrt(4 * 0.25) / 8 / 64.
    Scene s = make_scene(64, 64, 8);
    for (int x = 0; x < 64; ++x)
        s.objects.push_back(rect("c" + std::to_string(x), x, -1, x + 0.5, 65));
    const RenderResult r = render(s);
    double mean = 0.0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            const double c = coverage(r, x, y, "c" + std::to_string(x));
            EXPECT_GE(c, 2.0 / 8.0);  // the two grid samples left of the edge always hit
            EXPECT_LE(c, 6.0 / 8.0);
            mean += c / 4096.0;
        }
    EXPECT_NEAR(mean, 0.5, 6.0 * 1.0 / 8.0 / 64.0);
}

// --- transparency ----------------------------------------------------------------------------

TEST(Sampler, TransparentOverOpaque)
{
    for (FilterType f : { FilterType::Box, FilterType::Gaussian, FilterType::Mitchell }) {
        Scene s = make_scene(6, 5, 16, f, f == FilterType::Box ? 1.0 : 3.0);
        s.objects.push_back(rect("back", -5, -5, 20, 20, 1.0));
        s.objects.push_back(rect("front", -5, -5, 20, 20, 0.0, 0.4));
        s.objects[0].color = { 0, 0, 1 };
        s.objects[1].color = { 1, 0, 0 };
        const RenderResult r = render(s);
        for (int y = 0; y < 5; ++y)
            for (int x = 0; x < 6; ++x) {
                EXPECT_NEAR(coverage(r, x, y, "front"), 0.4, 1e-6);
                EXPECT_NEAR(coverage(r, x, y, "back"), 0.6, 1e-6);
                EXPECT_EQ(coverage(object_ranks(r), x, y, 0u), 0.0);
                float px[4];
                r.beauty.getpixel(x, y, px);
                EXPECT_NEAR(px[0], 0.4, 1e-6);
                EXPECT_NEAR(px[1], 0.0, 1e-6);
                EXPECT_NEAR(px[2], 0.6, 1e-6);
                EXPECT_NEAR(px[3], 1.0, 1e-6);
            }
    }
}

TEST(Sampler, TwoTransparentSurfacesAndTheNullShareOne)
{
    // Front 0.5, then 0.3 of the remaining 0.5 = 0.15, the null id 0.5 * 0.7 = 0.35.
    Scene s = make_scene(4, 4, 4, FilterType::Gaussian, 2.0);
    s.objects.push_back(rect("behind", -5, -5, 10, 10, 2.0, 0.3));
    s.objects.push_back(rect("front", -5, -5, 10, 10, 1.0, 0.5));
    const RenderResult r = render(s);
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x) {
            EXPECT_NEAR(coverage(r, x, y, "front"), 0.5, 1e-6);
            EXPECT_NEAR(coverage(r, x, y, "behind"), 0.15, 1e-6);
            EXPECT_NEAR(coverage(object_ranks(r), x, y, 0u), 0.35, 1e-6);
            EXPECT_NEAR(rank_sum(object_ranks(r), x, y), 1.0, 1e-6);
            float px[4];
            r.beauty.getpixel(x, y, px);
            EXPECT_NEAR(px[3], 0.65, 1e-6);  // alpha: the surfaces' share
        }
}

TEST(Sampler, EqualDepthLaterObjectIsNearer)
{
    Scene s = make_scene(2, 2, 4);
    s.objects.push_back(rect("first", -1, -1, 3, 3, 0.0, 1.0));
    s.objects.push_back(rect("second", -1, -1, 3, 3, 0.0, 0.25));
    RenderResult r = render(s);
    EXPECT_EQ(coverage(r, 0, 0, "second"), 0.25);
    EXPECT_EQ(coverage(r, 0, 0, "first"), 0.75);
    // Smaller z is nearer whatever the order.
    s.objects[0].z = -1.0;
    r = render(s);
    EXPECT_EQ(coverage(r, 0, 0, "first"), 1.0);
    EXPECT_EQ(coverage(r, 0, 0, "second"), 0.0);
}

// --- motion and defocus ----------------------------------------------------------------------

TEST(Sampler, MovingRectGivesALinearRamp)
{
    // A rect [10, 20) moving by +10 in x over the shutter [0, 1]. A point x is covered while
    // 10 + 10t <= x < 20 + 10t; averaged over pixel [a, a+1) that is (a + 0.5 - 10)/10 for
    // a in [10, 20) and 1 - (a + 0.5 - 20)/10 for a in [20, 30), 0 elsewhere.
    // Each pixel's estimate is a mean of N Bernoulli draws (sigma <= 1/(2 sqrt N)); the mean of
    // a column of H pixels has sigma <= 1/(2 sqrt(N H)); 6 sigma = 0.0117 for N = 1024, H = 64.
    const int N = 1024, H = 64;
    Scene s = make_scene(40, H, N);
    s.objects.push_back(rect("mover", 10, -1, 20, H + 1));
    s.objects[0].motion = { 10, 0 };
    const RenderResult r = render(s);
    const double tol = 6.0 / (2.0 * std::sqrt(double(N) * H));
    double total = 0.0;
    for (int a = 0; a < 40; ++a) {
        double expected = 0.0;
        if (a >= 10 && a < 20)
            expected = (a + 0.5 - 10.0) / 10.0;
        else if (a >= 20 && a < 30)
            expected = 1.0 - (a + 0.5 - 20.0) / 10.0;
        double mean = 0.0;
        for (int y = 0; y < H; ++y)
            mean += coverage(r, a, y, "mover") / H;
        EXPECT_NEAR(mean, expected, tol) << "column " << a;
        total += mean;
    }
    EXPECT_NEAR(total, 10.0, 40 * tol);  // motion keeps the area

    // A shutter of [0.5, 0.5] freezes the rect at +5: an exact, unblurred rect at [15, 25).
    s.shutter = { 0.5, 0.5 };
    const RenderResult frozen = render(s);
    EXPECT_EQ(coverage(frozen, 14, 3, "mover"), 0.0);
    EXPECT_EQ(coverage(frozen, 15, 3, "mover"), 1.0);
    EXPECT_EQ(coverage(frozen, 24, 3, "mover"), 1.0);
    EXPECT_EQ(coverage(frozen, 25, 3, "mover"), 0.0);
}

TEST(Sampler, DefocusKeepsTheAreaAndBlursTheEdge)
{
    // Defocus convolves the disc with a uniform disc kernel: the area is unchanged, the centre
    // stays covered (10 - 3 > 0) and the blurred edge spreads to r + 3.
    const int n = 16;
    Scene s = make_scene(40, 40, n * n);
    s.objects.push_back(disc("d", 20, 20, 10));
    s.objects[0].defocus = 3.0;
    const RenderResult r = render(s);
    // Every boundary sample is now uncertain over a ring 6 pixels wide: 2 pi 10 * 6 pixels of N
    // samples, sigma <= sqrt(that * N)/(2N).
    const double sigma = std::sqrt(2 * k_pi * 10 * 6 * n * n) / (2.0 * n * n);
    EXPECT_NEAR(matte_sum(r, "d"), k_pi * 100, 6 * sigma);
    EXPECT_EQ(coverage(r, 20, 20, "d"), 1.0);
    EXPECT_EQ(coverage(r, 20, 5, "d"), 0.0);    // 15 > 13 from the centre
    EXPECT_GT(coverage(r, 20, 8, "d"), 0.0);    // 11.5 from the centre: inside the blur
    EXPECT_LT(coverage(r, 20, 8, "d"), 0.5);
}

// --- ranking ---------------------------------------------------------------------------------

TEST(Sampler, RankingKeepsTheLargestWeights)
{
    // Five slivers of 1, 2, 3, 4, 5 sixteenths of pixel 0 (on stratum columns, so exact) and
    // the null id's last sixteenth; depth 3 keeps 5, 4, 3 sixteenths.
    Scene s = make_scene(1, 1, 256);
    s.depth = 3;
    const double edges[] = { 0, 1, 3, 6, 10, 15 };
    for (int i = 0; i < 5; ++i)
        s.objects.push_back(rect("s" + std::to_string(i + 1), edges[i] / 16, -1,
                                 edges[i + 1] / 16, 2));
    const RenderResult r = render(s);
    const std::vector<idtest::Rank> p = idtest::ranks_at(object_ranks(r), 0, 0);
    EXPECT_EQ(p[0].id, hash_name("s5"));
    EXPECT_EQ(p[0].coverage, 5.f / 16);
    EXPECT_EQ(p[1].id, hash_name("s4"));
    EXPECT_EQ(p[1].coverage, 4.f / 16);
    EXPECT_EQ(p[2].id, hash_name("s3"));
    EXPECT_EQ(p[2].coverage, 3.f / 16);
    // Coverage is relative to the sum before truncation: the dropped ids keep their share.
    EXPECT_EQ(rank_sum(object_ranks(r), 0, 0), 12.0 / 16);

    // With room for everything the coverages sum to one and the null id ranks too.
    s.depth = 8;
    const RenderResult all = render(s);
    const std::vector<idtest::Rank> q = idtest::ranks_at(object_ranks(all), 0, 0);
    EXPECT_EQ(rank_sum(object_ranks(all), 0, 0), 1.0);
    EXPECT_EQ(q[5].id, hash_name("s1"));  // 1/16, tied with the null id: smaller bits first
    EXPECT_EQ(q[5].coverage, 1.f / 16);
    EXPECT_EQ(q[4].id, 0u);
    EXPECT_EQ(q[4].coverage, 1.f / 16);
    EXPECT_EQ(q[6].id, 0u);  // padding
    EXPECT_EQ(q[6].coverage, 0.f);
}

TEST(Sampler, TiesAreBrokenByIdBits)
{
    Scene s = make_scene(1, 1, 16);
    s.objects.push_back(rect("sphere", -1, -1, 0.5, 2));
    s.objects.push_back(rect("cube", 0.5, -1, 2, 2));
    const RenderResult r = render(s);
    const uint32_t a = hash_name("sphere"), b = hash_name("cube");  // 591e9a8d < d9682f08
    ASSERT_LT(a, b);
    const std::vector<idtest::Rank> p = idtest::ranks_at(object_ranks(r), 0, 0);
    EXPECT_EQ(p[0].id, a);
    EXPECT_EQ(p[1].id, b);
    EXPECT_EQ(p[0].coverage, 0.5f);
    EXPECT_EQ(p[1].coverage, 0.5f);
}

TEST(Sampler, CoveragesSumToOneWhenNothingIsDropped)
{
    for (FilterType f : { FilterType::Box, FilterType::Triangle, FilterType::Gaussian,
                          FilterType::BlackmanHarris, FilterType::Mitchell }) {
        Scene s = make_scene(24, 20, 9, f, 2.5);
        s.depth = 8;
        s.objects.push_back(disc("a", 8, 8, 5));
        s.objects.push_back(rect("b", 5, 6, 16, 12, 1.0, 0.7));
        s.objects.push_back(polygon("c", { { 10, 2 }, { 22, 18 }, { 4, 16 } }));
        s.objects[2].z = 2;
        const RenderResult r = render(s);
        for (const LayerRef& layer : r.layers)
            for (int y = 0; y < 20; ++y)
                for (int x = 0; x < 24; ++x)
                    ASSERT_NEAR(rank_sum(*layer->ranks(), x, y), 1.0, 1e-5)
                        << filter_type_name(f) << " " << layer->name() << " " << x << "," << y;
    }
}

TEST(Sampler, MitchellNegativeLobeIsRankedByMagnitude)
{
    // A tall rect over pixel column 10 only; Mitchell of width 4 (R = 2, x' = 2d/R = d). Pixel 12
    // (centre 12.5) sees the rect at d in [-2.5, -1.5): inside reach only for d in [-2, -1.5),
    // where the kernel is negative. The y factor is the same for every sample (the rect spans
    // all rows the filter reaches) and the kernel integrates to 1, so the expected coverage is
    // the integral of m over [1.5, 2]: with the antiderivative
    // F(x) = (-7/12 x^4 + 4 x^3 - 10 x^2 + 32/3 x) / 6 that is F(2) - F(1.5) = -1/128.
    auto F = [](double x) {
        return (-7.0 / 12.0 * x * x * x * x + 4 * x * x * x - 10 * x * x + 32.0 / 3.0 * x) / 6.0;
    };
    const double expected = F(2.0) - F(1.5);
    ASSERT_NEAR(expected, -1.0 / 128, 1e-12);
    Scene s = make_scene(16, 8, 256, FilterType::Mitchell, 4.0);
    s.objects.push_back(rect("line", 10, -10, 11, 20));
    const RenderResult r = render(s);
    const RankImage& ranks = object_ranks(r);
    double mean = 0.0;
    for (int y = 0; y < 8; ++y) {
        const double c = coverage(ranks, 12, y, hash_name("line"));
        EXPECT_LT(c, 0.0) << "row " << y;
        // The rect's weight and the null id's (1 - c > 1) still sum to one.
        EXPECT_NEAR(rank_sum(ranks, 12, y), 1.0, 1e-6);
        mean += c / 8;
        const std::vector<idtest::Rank> p = idtest::ranks_at(ranks, 12, y);
        for (int k = 1; k < ranks.depth(); ++k)
            EXPECT_GE(std::fabs(p[k - 1].coverage), std::fabs(p[k].coverage));
    }
    // Jittered samples of a smooth kernel over 8 whole strata columns: the quadrature error
    // of each stratum is second order in its size, observed below 2e-4 per pixel; 1e-3 (13% of
    // the value) leaves a 5x margin. The sign is the point.
    EXPECT_NEAR(mean, expected, 1e-3);

    // With depth 1 the null id (coverage 1 + 1/128) wins.
    s.depth = 1;
    EXPECT_EQ(object_ranks(render(s)).ids(12, 0)[0], 0u);
}

TEST(Sampler, NegativeWeightOutranksASmallerPositiveOne)
{
    // Pixel 12 (centre 12.5), Mitchell of width 4 (x' = d). "lobe" covers d in [-2, -1], the
    // whole negative lobe: coverage F(2) - F(1) = -0.01389. "sliver" covers d in [0.9375, 1),
    // one column of strata (so every sample of it hits and only the kernel's variation within
    // the stratum is noise): coverage G(1) - G(0.9375) = +0.0048, with
    // G(x) = (7/4 x^4 - 4 x^3 + 16/3 x) / 6 the antiderivative of the inner piece. Ranked by
    // magnitude: the null id, then the negative lobe, then the positive sliver.
    auto F = [](double x) {
        return (-7.0 / 12.0 * x * x * x * x + 4 * x * x * x - 10 * x * x + 32.0 / 3.0 * x) / 6.0;
    };
    auto G = [](double x) {
        return (7.0 / 4.0 * x * x * x * x - 4 * x * x * x + 16.0 / 3.0 * x) / 6.0;
    };
    const double lobe = F(2.0) - F(1.0), sliver = G(1.0) - G(0.9375);
    ASSERT_LT(lobe, 0.0);
    ASSERT_GT(sliver, 0.0);
    ASSERT_LT(sliver, -lobe);
    Scene s = make_scene(16, 8, 256, FilterType::Mitchell, 4.0);
    s.depth = 3;
    s.objects.push_back(rect("lobe", 10.5, -10, 11.5, 20));
    s.objects.push_back(rect("sliver", 13.4375, -10, 13.5, 20));
    const RenderResult r = render(s);
    for (int y = 0; y < 8; ++y) {
        const std::vector<idtest::Rank> p = idtest::ranks_at(object_ranks(r), 12, y);
        EXPECT_EQ(p[0].id, 0u);
        EXPECT_EQ(p[1].id, hash_name("lobe"));
        EXPECT_EQ(p[2].id, hash_name("sliver"));
        // Same 1e-3 as above: both regions are whole columns of strata.
        EXPECT_NEAR(p[1].coverage, lobe, 1e-3);
        EXPECT_NEAR(p[2].coverage, sliver, 1e-3);
    }
}

// --- layers and names ------------------------------------------------------------------------

TEST(Sampler, LayersFollowNamespacesAndMaterials)
{
    Scene s = make_scene(4, 2, 4);
    s.objects.push_back(rect("bunny1:body", -1, -1, 2, 3));
    s.objects.back().material = "shaders:fur";
    s.objects.push_back(rect("bunny2:body", 2, -1, 5, 3));
    s.objects.back().material = "fur";
    const RenderResult r = render(s);
    ASSERT_EQ(r.layers.size(), 3u);
    EXPECT_EQ(r.layers[0]->name(), "CryptoObject");
    EXPECT_EQ(r.layers[1]->name(), "CryptoMaterial");
    EXPECT_EQ(r.layers[2]->name(), "CryptoAsset");
    // Both bodies are "body", both materials "fur"; the assets differ.
    EXPECT_EQ(r.layers[0]->manifest(), Manifest({ { "body", hash_name("body") } }));
    EXPECT_EQ(r.layers[1]->manifest(), Manifest({ { "fur", hash_name("fur") } }));
    EXPECT_EQ(r.layers[2]->manifest(),
              Manifest({ { "bunny1", hash_name("bunny1") }, { "bunny2", hash_name("bunny2") } }));
    EXPECT_EQ(coverage(r, 0, 0, "body"), 1.0);
    EXPECT_EQ(coverage(r, 3, 0, "body"), 1.0);
    EXPECT_EQ(coverage(*r.layers[2]->ranks(), 0, 0, hash_name("bunny1")), 1.0);
    EXPECT_EQ(coverage(*r.layers[2]->ranks(), 3, 0, hash_name("bunny2")), 1.0);

    s.strip_namespaces = false;
    s.hash = HashKind::DJB2;
    const RenderResult full = render(s);
    EXPECT_EQ(full.layers[0]->manifest(),
              Manifest({ { "bunny1:body", hash_name("bunny1:body", HashKind::DJB2) },
                         { "bunny2:body", hash_name("bunny2:body", HashKind::DJB2) } }));
    EXPECT_EQ(full.layers[1]->manifest(),
              Manifest({ { "fur", hash_name("fur", HashKind::DJB2) },
                         { "shaders:fur", hash_name("shaders:fur", HashKind::DJB2) } }));
    EXPECT_EQ(coverage(*full.layers[0]->ranks(), 0, 0, hash_name("bunny1:body", HashKind::DJB2)),
              1.0);
}

TEST(Sampler, NoObjectsIsAllNull)
{
    Scene s = make_scene(3, 2, 4, FilterType::Gaussian, 2.0);
    const RenderResult r = render(s);
    for (const LayerRef& layer : r.layers) {
        EXPECT_TRUE(layer->manifest().empty());
        EXPECT_EQ(layer->ranks()->ids(1, 1)[0], 0u);
        EXPECT_EQ(layer->ranks()->coverage(1, 1)[0], 1.f);
    }
}

// --- determinism and ROI ---------------------------------------------------------------------

Scene busy_scene()
{
    // Large enough for OIIO to split it between threads (it keeps >= 16k pixels per thread).
    Scene s = make_scene(256, 160, 4, FilterType::Gaussian, 2.0);
    s.seed = 11;
    for (int i = 0; i < 40; ++i) {
        SceneObject o = disc("ns" + std::to_string(i % 3) + ":d" + std::to_string(i),
                             (i * 37) % 256, (i * 53) % 160, 5 + i % 20);
        o.opacity = i % 4 == 0 ? 0.5 : 1.0;
        o.z = double(i % 5);
        o.motion = { double(i % 7) - 3, 0 };
        o.defocus = i % 6 == 0 ? 2.0 : 0.0;
        o.color = { (i % 3) / 2.0, (i % 5) / 4.0, (i % 7) / 6.0 };
        s.objects.push_back(o);
    }
    return s;
}

TEST(Sampler, BitIdenticalForAnyThreadCountAndRoi)
{
    const Scene s = busy_scene();
    const RenderResult one = render(s, {}, 1);
    const RenderResult two = render(s, {}, 2);
    const RenderResult many = render(s, {}, 7);
    for (size_t l = 0; l < 3; ++l) {
        ASSERT_TRUE(idtest::same_planes(*one.layers[l]->ranks(), *two.layers[l]->ranks()));
        ASSERT_TRUE(idtest::same_planes(*one.layers[l]->ranks(), *many.layers[l]->ranks()));
    }
    EXPECT_EQ(0, std::memcmp(one.beauty.localpixels(), two.beauty.localpixels(),
                             256 * 160 * 4 * sizeof(float)));

    // A region renders the same pixels as the whole frame, and says where it is.
    const OIIO::ROI roi(37, 101, 50, 90);
    const RenderResult part = render(s, roi, 2);
    const RankImage& pr = object_ranks(part);
    EXPECT_EQ(pr.roi().xbegin, 37);
    EXPECT_EQ(pr.roi().yend, 90);
    EXPECT_EQ(pr.display_window().width(), 256);
    EXPECT_EQ(part.beauty.spec().x, 37);
    EXPECT_EQ(part.beauty.spec().full_width, 256);
    for (int y = roi.ybegin; y < roi.yend; ++y)
        for (int x = roi.xbegin; x < roi.xend; ++x)
            ASSERT_EQ(idtest::ranks_at(pr, x, y), idtest::ranks_at(object_ranks(one), x, y));
    EXPECT_ERROR_KIND(render(s, OIIO::ROI(300, 400, 0, 10)), ErrorKind::Usage, "");
    EXPECT_ERROR_WITH(render(s, OIIO::ROI(300, 400, 0, 10)), "the render ROI does not overlap");
}

TEST(Sampler, FilesAreByteIdenticalForOneAndTwoThreads)
{
    const std::string dir = idtest::temp_dir();
    const Scene s = busy_scene();
    render_to_file(s, dir + "/one.exr", 1);
    // A second apart at least, so that a time stamp in the header would show.
    std::this_thread::sleep_for(std::chrono::milliseconds(1100));
    render_to_file(s, dir + "/two.exr", 2);
    const std::string a = read_bytes(dir + "/one.exr"), b = read_bytes(dir + "/two.exr");
    EXPECT_GT(a.size(), 1000u);
    EXPECT_TRUE(a == b) << "the EXR files differ";
}

TEST(Sampler, SeedChangesTheNoiseOnly)
{
    Scene s = make_scene(32, 32, 16);
    s.objects.push_back(disc("d", 16, 16, 9.7));
    const RenderResult a = render(s);
    s.seed = 5;
    const RenderResult b = render(s);
    EXPECT_FALSE(idtest::same_planes(object_ranks(a), object_ranks(b)));
    const AreaBounds bound = convex_area_bounds(19.4, 19.4, 4);
    EXPECT_NEAR(matte_sum(a, "d"), k_pi * 9.7 * 9.7, bound.statistical);
    EXPECT_NEAR(matte_sum(b, "d"), k_pi * 9.7 * 9.7, bound.statistical);
}

// --- holdouts ---------------------------------------------------------------------------------

TEST(Sampler, HoldoutHidesByItsOpacityAndCountsForTheNullId)
{
    // A 55%-opaque holdout over an opaque blue back: the back keeps 45%, the null id gets 55%,
    // and the beauty is the back's 45% alone (the holdout is transparent black).
    for (FilterType f : { FilterType::Box, FilterType::Gaussian }) {
        Scene s = make_scene(5, 4, 16, f, f == FilterType::Box ? 1.0 : 3.0);
        s.objects.push_back(rect("back", -5, -5, 20, 20, 1.0));
        s.objects.push_back(rect("hold", -5, -5, 20, 20, 0.0, 0.55));
        s.objects[0].color = { 0, 0, 1 };
        s.objects[1].color = { 1, 1, 1 };
        s.objects[1].holdout = true;
        const RenderResult r = render(s);
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 5; ++x) {
                EXPECT_NEAR(coverage(r, x, y, "back"), 0.45, 1e-6);
                EXPECT_EQ(coverage(r, x, y, "hold"), 0.0);
                EXPECT_NEAR(coverage(object_ranks(r), x, y, 0u), 0.55, 1e-6);
                float px[4];
                r.beauty.getpixel(x, y, px);
                EXPECT_NEAR(px[0], 0.0, 1e-6);
                EXPECT_NEAR(px[2], 0.45, 1e-6);
                EXPECT_NEAR(px[3], 0.45, 1e-6);
            }
    }
}

TEST(Sampler, ComplementaryHoldoutRendersSumToTheFullRender)
{
    // The same samples whichever objects are held out: the coverage of every name and the
    // beauty of the two split renders add up to the full render's.
    const Scene full_scene = idtest::holdout_scene();
    Scene no_fg = full_scene, no_bg = full_scene;
    set_holdouts(no_fg, "fg*", "test");
    set_holdouts(no_bg, "bg*", "test");
    const RenderResult full = render(full_scene), a = render(no_fg), b = render(no_bg);
    double largest = 0.0;
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x) {
            for (const SceneObject& o : full_scene.objects) {
                const double sum = coverage(a, x, y, o.name) + coverage(b, x, y, o.name);
                ASSERT_NEAR(sum, coverage(full, x, y, o.name), 1e-6) << o.name << " " << x << "," << y;
                largest = std::max(largest, coverage(full, x, y, o.name));
            }
            float pf[4], pa[4], pb[4];
            full.beauty.getpixel(x, y, pf);
            a.beauty.getpixel(x, y, pa);
            b.beauty.getpixel(x, y, pb);
            for (int c = 0; c < 4; ++c)
                ASSERT_NEAR(pa[c] + pb[c], pf[c], 1e-6) << "channel " << c << " " << x << "," << y;
        }
    EXPECT_GT(largest, 0.9);  // the scene is not empty
}

TEST(Sampler, HoldoutListMatchesNamesAndRefusesTypos)
{
    Scene s = idtest::holdout_scene();
    set_holdouts(s, "fg1, bg[02]", "--render:holdout");
    for (const SceneObject& o : s.objects)
        EXPECT_EQ(o.holdout, o.name == "fg1" || o.name == "bg0" || o.name == "bg2") << o.name;
    EXPECT_ERROR_KIND(set_holdouts(s, "fg1, fgx*", "--render:holdout"), ErrorKind::Usage,
                      "--render:holdout");
    EXPECT_ERROR_WITH(set_holdouts(s, "fg1, fgx*", "--render:holdout"),
                      "--render:holdout: holdout entry 'fgx*' matches no object of the scene");
    EXPECT_ERROR_WITH(set_holdouts(s, "<0.5>", "--render:holdout"), "not by id");
    const Scene parsed = parse_scene(R"({"width": 2, "height": 2, "objects": [{"name": "h",
        "holdout": true, "shape": {"type": "disc", "center": [1, 1], "radius": 1}}]})", "s.json");
    EXPECT_TRUE(parsed.objects[0].holdout);
    EXPECT_ERROR_WITH(parse_scene(R"({"width": 2, "height": 2, "objects": [{"name": "h",
        "holdout": 1, "shape": {"type": "disc", "center": [1, 1], "radius": 1}}]})", "s.json"),
                      "s.json: objects[0].holdout");
}

// --- the writer ------------------------------------------------------------------------------

namespace {

// Decoded by the core must equal the in-memory truth, float32-exact, and carry the manifest.
void expect_decodes_to(const std::string& path, const Layer& truth, HashKind hash)
{
    SCOPED_TRACE(path + " " + truth.name());
    const FileRef file = File::open(path);
    const LayerRef layer = file->layer(truth.name());
    ASSERT_TRUE(layer);
    EXPECT_EQ(layer->hash(), hash);
    EXPECT_EQ(layer->depth(), truth.ranks()->depth());
    EXPECT_EQ(layer->manifest(), truth.manifest());
    EXPECT_TRUE(layer->warnings().empty()) << layer->warnings().front();
    const auto decoded = layer->ranks();
    ASSERT_EQ(decoded->roi().xbegin, truth.ranks()->roi().xbegin);
    ASSERT_EQ(decoded->roi().ybegin, truth.ranks()->roi().ybegin);
    ASSERT_EQ(decoded->roi().width(), truth.ranks()->roi().width());
    ASSERT_EQ(decoded->roi().height(), truth.ranks()->roi().height());
    EXPECT_EQ(decoded->display_window().width(), truth.ranks()->display_window().width());
    EXPECT_TRUE(idtest::same_planes(*decoded, *truth.ranks()));
}

Scene small_scene()
{
    Scene s = make_scene(48, 32, 16, FilterType::Gaussian, 2.0);
    s.depth = 5;  // odd: the last channel group is R, G only
    s.seed = 3;
    s.objects.push_back(rect("ground", -2, 20, 50, 40, 5.0));
    s.objects.push_back(disc("bunny1:body", 14, 14, 9));
    s.objects.back().material = "fur";
    s.objects.push_back(disc("bunny1:ear_l", 10, 4, 3));
    s.objects.back().material = "fur";
    s.objects.push_back(polygon("flower:petal1", { { 30, 5 }, { 44, 9 }, { 36, 26 } }));
    s.objects.back().opacity = 0.5;
    s.objects.back().material = "petal";
    return s;
}

}  // namespace

TEST(Writer, RoundTripThroughTheCore)
{
    const std::string dir = idtest::temp_dir();
    const Scene s = small_scene();
    const RenderResult r = render(s);
    const auto written = write_render(r, s, dir + "/out.exr");
    ASSERT_EQ(written, std::vector<std::string> { dir + "/out.exr" });
    for (const LayerRef& layer : r.layers)
        expect_decodes_to(dir + "/out.exr", *layer, HashKind::Murmur3);

    // The matte by name through the core equals the in-memory coverage.
    const FileRef file = File::open(dir + "/out.exr");
    const LayerRef layer = file->layer("CryptoAsset");
    const OIIO::ImageBuf m = matte(*layer->ranks(), layer->select("bunny1"));
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 48; ++x) {
            float v;
            m.getpixel(x, y, &v, 1);
            ASSERT_EQ(v, float(coverage(*r.layers[2]->ranks(), x, y, hash_name("bunny1"))));
        }

    // Nothing else is left in the folder (no temporaries).
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(Writer, ChannelsMetadataAndTypes)
{
    const std::string dir = idtest::temp_dir();
    const Scene s = small_scene();
    const RenderResult r = render(s, OIIO::ROI(4, 40, 2, 30));
    write_render(r, s, dir + "/out.exr");
    auto in = OIIO::ImageInput::open(dir + "/out.exr");
    ASSERT_TRUE(in) << OIIO::geterror();
    const OIIO::ImageSpec& spec = in->spec();
    // Data window = ROI, display window = the scene.
    EXPECT_EQ(spec.x, 4);
    EXPECT_EQ(spec.y, 2);
    EXPECT_EQ(spec.width, 36);
    EXPECT_EQ(spec.full_width, 48);
    EXPECT_EQ(spec.full_height, 32);
    std::vector<std::string> expected = { "R", "G", "B", "A" };
    for (const char* layer : { "CryptoObject", "CryptoMaterial", "CryptoAsset" })
        for (const char* ch : { "00.R", "00.G", "00.B", "00.A", "01.R", "01.G", "01.B", "01.A",
                                "02.R", "02.G" })
            expected.push_back(std::string(layer) + ch);
    std::vector<std::string> got = spec.channelnames;
    std::sort(expected.begin(), expected.end());
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, expected);
    for (int c = 0; c < spec.nchannels; ++c)
        EXPECT_EQ(spec.channelformat(c), OIIO::TypeDesc::FLOAT) << spec.channelnames[size_t(c)];
    EXPECT_EQ(spec.get_string_attribute("compression"), "zips");
    for (const char* layer : { "CryptoObject", "CryptoMaterial", "CryptoAsset" }) {
        const std::string key = "cryptomatte/" + layer_key(layer) + "/";
        EXPECT_EQ(spec.get_string_attribute(key + "name"), layer);
        EXPECT_EQ(spec.get_string_attribute(key + "hash"), "MurmurHash3_32");
        EXPECT_EQ(spec.get_string_attribute(key + "conversion"), "uint32_to_float32");
        EXPECT_EQ(Manifest::parse(spec.get_string_attribute(key + "manifest"), "test"),
                  r.find_layer(layer)->manifest());
    }
    // The rank-0 id of the bunny's centre, read raw: the float with the id's bits.
    const int id_ch = spec.channelindex("CryptoObject00.R");
    const int cov_ch = spec.channelindex("CryptoObject00.G");
    std::vector<float> row(size_t(spec.width) * spec.nchannels);
    ASSERT_TRUE(in->read_scanline(14, 0, OIIO::TypeDesc::FLOAT, row.data()));
    const float* centre = row.data() + size_t(14 - spec.x) * spec.nchannels;
    EXPECT_EQ(float_to_id(centre[id_ch]), hash_name("body"));
    EXPECT_EQ(centre[cov_ch], 1.f);
}

TEST(Writer, Djb2SplitAndSidecarDecode)
{
    const std::string dir = idtest::temp_dir();
    Scene s = small_scene();
    s.hash = HashKind::DJB2;
    s.split = true;
    s.manifest = ManifestMode::Sidecar;
    const RenderResult r = render(s);
    const auto written = write_render(r, s, dir + "/shot.exr");
    const std::vector<std::string> expected = {
        dir + "/shot.CryptoObject.exr",   dir + "/shot.CryptoMaterial.exr",
        dir + "/shot.CryptoAsset.exr",    dir + "/shot.CryptoObject.json",
        dir + "/shot.CryptoMaterial.json", dir + "/shot.CryptoAsset.json",
    };
    EXPECT_EQ(written, expected);
    EXPECT_EQ(render_output_paths(s, dir + "/shot.exr"), expected);
    EXPECT_FALSE(fs::exists(dir + "/shot.exr"));
    for (const LayerRef& layer : r.layers) {
        const std::string exr = dir + "/shot." + layer->name() + ".exr";
        expect_decodes_to(exr, *layer, HashKind::DJB2);
        const FileRef file = File::open(exr);
        EXPECT_EQ(file->layer_names(), std::vector<std::string> { layer->name() });
        const LayerRef l = file->layer(layer->name());
        EXPECT_EQ(l->manifest_source(), ManifestSource::Sidecar);
        EXPECT_EQ(l->info().sidecar, "shot." + layer->name() + ".json");  // relative, name only
        // Each split file carries the beauty too.
        auto in = OIIO::ImageInput::open(exr);
        ASSERT_TRUE(in);
        EXPECT_GE(in->spec().channelindex("A"), 0);
    }
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 6);

    // One file, sidecars, DJB2.
    s.split = false;
    const auto one = write_render(r, s, dir + "/single.exr");
    EXPECT_EQ(one.size(), 4u);
    for (const LayerRef& layer : r.layers)
        expect_decodes_to(dir + "/single.exr", *layer, HashKind::DJB2);
}

TEST(Writer, LossyCompressionIsRefused)
{
    const std::string dir = idtest::temp_dir();
    const Scene s = small_scene();
    const RenderResult r = render(s);
    for (const char* lossy : { "pxr24", "b44", "b44a", "dwaa", "dwab", "DWAA:45" }) {
        WriteOptions o;
        o.compression = lossy;
        EXPECT_ERROR_WITH(write_render(r, s, dir + "/out.exr", o), dir + "/out.exr: compression '",
                          "' is lossy: ids and coverage must stay exact");
    }
    WriteOptions bad;
    bad.compression = "lz4";
    EXPECT_ERROR_WITH(write_render(r, s, dir + "/out.exr", bad), "unknown EXR compression 'lz4'");
    EXPECT_TRUE(fs::is_empty(dir));
    for (const char* ok : { "piz", "none", "zips", "rle" }) {
        WriteOptions o;
        o.compression = ok;
        write_render(r, s, dir + "/" + ok + ".exr", o);
        expect_decodes_to(dir + "/" + ok + ".exr", *r.layers[0], HashKind::Murmur3);
    }
}

TEST(Writer, FailedWritesLeaveNothing)
{
    const std::string dir = idtest::temp_dir();
    Scene s = small_scene();
    const RenderResult r = render(s);
    EXPECT_ERROR_WITH(write_render(r, s, dir + "/no/such/folder/out.exr"),
                      dir + "/no/such/folder/out.exr: cannot write");
    EXPECT_ERROR_WITH(write_render(r, s, dir + "/out.tif"),
                      dir + "/out.tif: the output must be an .exr file");
    // The last of several files cannot be renamed into place (a folder is in the way): the
    // temporaries are removed and so are the files of this write already renamed, so no
    // half set of outputs is left.
    s.manifest = ManifestMode::Sidecar;
    fs::create_directories(dir + "/out.CryptoAsset.json/inside");
    EXPECT_ERROR_WITH(write_render(r, s, dir + "/out.exr"), "cannot rename");
    std::vector<std::string> left;
    for (const auto& e : fs::directory_iterator(dir))
        left.push_back(e.path().filename().string());
    EXPECT_EQ(left, std::vector<std::string> { "out.CryptoAsset.json" });
    // A render made with one hash is not written as another.
    s.hash = HashKind::DJB2;
    EXPECT_ERROR_WITH(write_render(r, s, dir + "/x.exr"), "the scene asks for hash DJB2");
}
