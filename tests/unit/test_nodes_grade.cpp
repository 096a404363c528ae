// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// MatteGrade and ColorConvert against OpenColorIO applied directly, pixel by pixel, in this
// test (the truth never goes through the nodes): where the matte is 0 the output is the input
// bit for bit, where it is 1 it is OCIO's transform alone, in between the linear mix; alpha is
// never changed; premultiplied input is graded on its straight colour.
#include <idmatte/error.h>
#include <idmatte/nodes.h>

#include "test_util.h"

#include <OpenColorIO/OpenColorIO.h>
#include <OpenImageIO/imagebufalgo.h>

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>

namespace OCIO = OCIO_NAMESPACE;
using namespace idmatte::nodes;

namespace {

// A node that outputs a given image (what a host's own node would be).
class ImageNode : public Node {
public:
    ImageNode(std::string name, OIIO::ImageBuf image)
        : Node(std::move(name), {}, { { "version", 0, "bumped to invalidate" } })
        , m_image(std::move(image))
    {
    }
    const char* type() const override { return "Image"; }

protected:
    // The image is state the parameters do not hold: the fingerprint must cover it, or two
    // ImageNodes would share one cached result.
    std::string identity(const Context&) const override { return std::to_string(m_serial); }
    OIIO::ImageBuf compute(const Context& ctx) override
    {
        return ctx.roi.defined() ? OIIO::ImageBufAlgo::crop(m_image, ctx.roi) : m_image;
    }
    Layout compute_layout(const Context& ctx) const override
    {
        Layout l;
        l.data_window = ctx.roi.defined() ? OIIO::roi_intersection(ctx.roi, m_image.roi())
                                          : m_image.roi();
        l.display_window = m_image.roi_full();
        l.channels = m_image.spec().channelnames;
        return l;
    }

private:
    OIIO::ImageBuf m_image;
    uint64_t m_serial = next_serial();
    static uint64_t next_serial()
    {
        static std::atomic<uint64_t> serial { 0 };
        return ++serial;
    }
};

const int W = 37, H = 23;  // not a multiple of any block size

// RGBA with colours over [-0.1, 2], alpha over [0, 1] (some exactly 0), associated or not.
OIIO::ImageBuf test_image(bool premultiplied)
{
    OIIO::ImageSpec spec(W, H, 4, OIIO::TypeDesc::FLOAT);
    spec.alpha_channel = 3;
    OIIO::ImageBuf buf(spec);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const float a = (x % 5 == 0) ? 0.f : float((x * 7 + y * 3) % 11) / 10.f;
            float px[4] = { -0.1f + 2.1f * float(x) / W, 0.05f + float(y) / H,
                            0.5f * float((x + y) % 7) / 6.f, a };
            if (premultiplied && a > 0.f)
                for (int c = 0; c < 3; ++c)
                    px[c] *= a;
            buf.setpixel(x, y, px);
        }
    return buf;
}

// The matte in A: 0, 1 and values between, in a pattern crossing the image's.
float matte_at(int x, int y)
{
    const int k = (x + 2 * y) % 6;
    const float v[6] = { 0.f, 1.f, 0.25f, 0.5f, 1.f, 0.8125f };
    return v[k];
}

OIIO::ImageBuf test_matte()
{
    OIIO::ImageBuf buf(OIIO::ImageSpec(W, H, 4, OIIO::TypeDesc::FLOAT));
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const float m = matte_at(x, y);
            const float px[4] = { 0.3f, 0.3f, 0.3f, m };  // only A is the matte
            buf.setpixel(x, y, px);
        }
    return buf;
}

std::string config_path()
{
    const char* env = std::getenv("OCIO");
    return env && *env ? env : IDMATTE_TEST_OCIO_CONFIG;
}

// OCIO's own processor for a transform, built here from the same numbers.
OCIO::ConstCPUProcessorRcPtr truth_processor(const std::string& kind)
{
    OCIO::ConstConfigRcPtr config = OCIO::Config::CreateFromFile(config_path().c_str());
    OCIO::ConstTransformRcPtr t;
    if (kind == "cdl") {
        auto cdl = OCIO::CDLTransform::Create();
        const double slope[3] = { 1.2, 1.0, 0.8 }, offset[3] = { 0.01, 0.0, -0.02 },
                     power[3] = { 1.1, 1.0, 0.9 };
        cdl->setSlope(slope);
        cdl->setOffset(offset);
        cdl->setPower(power);
        cdl->setSat(0.9);
        t = cdl;
    } else if (kind == "exposure_contrast") {
        auto ec = OCIO::ExposureContrastTransform::Create();
        ec->setStyle(OCIO::EXPOSURE_CONTRAST_LINEAR);
        ec->setExposure(0.75);
        ec->setContrast(1.3);
        ec->setPivot(0.2);
        t = ec;
    } else if (kind == "colorspace") {
        auto cs = OCIO::ColorSpaceTransform::Create();
        cs->setSrc("linear");
        cs->setDst("sRGB");
        t = cs;
    } else {
        auto look = OCIO::LookTransform::Create();
        look->setSrc(OCIO::ROLE_SCENE_LINEAR);
        look->setDst(OCIO::ROLE_SCENE_LINEAR);
        look->setLooks("warm");
        t = look;
    }
    return config->getProcessor(t)->getDefaultCPUProcessor();
}

Value node_transform(const std::string& kind)
{
    if (kind == "cdl")
        return { { "type", "cdl" }, { "slope", { 1.2, 1.0, 0.8 } }, { "offset", { 0.01, 0.0, -0.02 } },
                 { "power", { 1.1, 1.0, 0.9 } }, { "sat", 0.9 } };
    if (kind == "exposure_contrast")
        return { { "type", "exposure_contrast" }, { "exposure", 0.75 }, { "contrast", 1.3 },
                 { "pivot", 0.2 } };
    if (kind == "colorspace")
        return { { "type", "colorspace" }, { "src", "linear" }, { "dst", "sRGB" } };
    return { { "type", "look" }, { "name", "warm" } };
}

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct Case {
    std::string kind;
    bool premultiplied;
};

class MatteGradeTest : public ::testing::TestWithParam<Case> {};

TEST_P(MatteGradeTest, IsTheMatteMixOfOcioAlone)
{
    const Case c = GetParam();
    auto image = std::make_shared<ImageNode>("plate", test_image(c.premultiplied));
    auto matte = std::make_shared<ImageNode>("key", test_matte());
    auto grade = std::make_shared<MatteGrade>("grade");
    grade->set_input("image", image);
    grade->set_input("matte", matte);
    grade->set_param("transform", node_transform(c.kind));
    grade->set_param("premultiplied", c.premultiplied);
    const OIIO::ImageBuf out = grade->evaluate();
    ASSERT_FALSE(out.has_error()) << out.geterror();
    ASSERT_EQ(out.roi(), OIIO::ROI(0, W, 0, H, 0, 1, 0, 4));

    const OCIO::ConstCPUProcessorRcPtr ocio = truth_processor(c.kind);
    const OIIO::ImageBuf in = test_image(c.premultiplied);
    int zeros = 0, ones = 0, between = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            float src[4], got[4];
            in.getpixel(x, y, src);
            out.getpixel(x, y, got);
            const float m = matte_at(x, y);
            EXPECT_TRUE(same_bits(got[3], src[3])) << "alpha changed at " << x << "," << y;
            if (m == 0.f) {
                ++zeros;
                for (int k = 0; k < 3; ++k)
                    EXPECT_TRUE(same_bits(got[k], src[k])) << c.kind << " at " << x << "," << y;
                continue;
            }
            const float a = src[3];
            const bool divide = c.premultiplied && a != 0.f;
            float straight[3], graded[3];
            for (int k = 0; k < 3; ++k)
                straight[k] = graded[k] = divide ? src[k] / a : src[k];
            ocio->applyRGB(graded);
            for (int k = 0; k < 3; ++k) {
                float want = straight[k] + m * (graded[k] - straight[k]);
                if (divide)
                    want *= a;
                if (m == 1.f) {
                    float exact = divide ? graded[k] * a : graded[k];
                    EXPECT_FLOAT_EQ(got[k], exact) << c.kind << " at " << x << "," << y;
                } else {
                    EXPECT_NEAR(got[k], want, 1e-5f * (1.f + std::fabs(want)))
                        << c.kind << " at " << x << "," << y << " m " << m;
                }
            }
            (m == 1.f ? ones : between)++;
        }
    EXPECT_GT(zeros, 0);
    EXPECT_GT(ones, 0);
    EXPECT_GT(between, 0);
}

INSTANTIATE_TEST_SUITE_P(Kinds, MatteGradeTest,
                         ::testing::Values(Case { "cdl", false }, Case { "cdl", true },
                                           Case { "exposure_contrast", false },
                                           Case { "exposure_contrast", true },
                                           Case { "colorspace", false }, Case { "colorspace", true },
                                           Case { "look", false }, Case { "look", true }),
                         [](const auto& info) {
                             return info.param.kind + (info.param.premultiplied ? "_premult" : "");
                         });

TEST(MatteGrade, WithoutMatteIsRefusedUnlessWholeImage)
{
    // An unconnected matte is a forgotten connection, not "everywhere", unless asked for.
    auto image = std::make_shared<ImageNode>("plate", test_image(true));
    auto grade = std::make_shared<MatteGrade>("grade");
    grade->set_input("image", image);
    grade->set_param("transform", node_transform("colorspace"));
    const OIIO::ImageBuf refused = grade->evaluate();
    ASSERT_TRUE(refused.has_error());
    EXPECT_EQ(refused.geterror(), "grade: input 'matte' is not connected");
    const Result r = grade->result();
    EXPECT_EQ(r.error_kind, idmatte::ErrorKind::Usage);
    grade->set_param("whole_image", true);
    auto convert = std::make_shared<ColorConvert>("convert");
    convert->set_input("image", image);
    convert->set_param("src", "linear");
    convert->set_param("dst", "sRGB");
    const OIIO::ImageBuf a = grade->evaluate(), b = convert->evaluate();
    ASSERT_FALSE(a.has_error()) << a.geterror();
    ASSERT_FALSE(b.has_error()) << b.geterror();
    const auto cmp = OIIO::ImageBufAlgo::compare(a, b, 0.f, 0.f);
    EXPECT_EQ(cmp.nfail, 0u);
}

TEST(MatteGrade, ChangingTheGradeRecomputesOnlyTheGrade)
{
    auto image = std::make_shared<ImageNode>("plate", test_image(true));
    auto matte = std::make_shared<ImageNode>("key", test_matte());
    auto grade = std::make_shared<MatteGrade>("grade");
    grade->set_input("image", image);
    grade->set_input("matte", matte);
    grade->set_param("transform", node_transform("exposure_contrast"));
    grade->evaluate();
    grade->evaluate();
    EXPECT_EQ(grade->compute_count(), 1u);
    grade->set_param("transform", Value { { "type", "exposure_contrast" }, { "exposure", 2.0 } });
    grade->evaluate();
    EXPECT_EQ(grade->compute_count(), 2u);
    EXPECT_EQ(image->compute_count(), 1u);
    EXPECT_EQ(matte->compute_count(), 1u);
    image->set_param("version", 1);  // an input change reaches the grade through fingerprints
    grade->evaluate();
    EXPECT_EQ(grade->compute_count(), 3u);
}

TEST(MatteGrade, BadTransformsAreRefusedNamingTheNode)
{
    MatteGrade grade("grade");
    const std::vector<std::pair<Value, std::string>> bad = {
        { Value { { "type", "tint" } }, "unknown transform type 'tint'" },
        { Value { { "type", "cdl" }, { "slope", 1.2 } }, "slope: expected 3 numbers" },
        { Value { { "type", "cdl" }, { "gain", 1.2 } }, "unknown key 'gain'" },
        { Value { { "type", "look" } }, "needs \"name\"" },
        { Value("cdl"), "expected object" },
    };
    for (const auto& [v, part] : bad) {
        try {
            grade.set_param("transform", v);
            ADD_FAILURE() << "accepted " << v.dump();
        } catch (const idmatte::Error& e) {
            const std::string m = e.what();
            EXPECT_EQ(m.rfind("grade.transform", 0), 0u) << m;
            EXPECT_NE(m.find(part), std::string::npos) << m;
        }
    }
    // A colour space the config lacks fails at evaluation, on the ImageBuf, naming the node.
    auto image = std::make_shared<ImageNode>("plate", test_image(false));
    grade.set_input("image", std::static_pointer_cast<Node>(image));
    grade.set_param("transform", Value { { "type", "colorspace" }, { "dst", "no such space" } });
    const OIIO::ImageBuf out = grade.evaluate();
    ASSERT_TRUE(out.has_error());
    EXPECT_EQ(out.geterror().rfind("grade: ", 0), 0u);
}

}  // namespace

// The grades handed back to 3D: OpenColorIO's own FileTransform reads looks.ccc by cccid, and
// applying it equals the MatteGrade where the matte is 1 (and the MatteGrade leaves the input
// where it is 0); a colour-space grade is in looks.json by name, not in the .ccc.
TEST(Looks, ExportedCdlReadByOcioFileTransformEqualsTheGrade)
{
    auto image = std::make_shared<ImageNode>("plate", test_image(false));
    auto matte = std::make_shared<ImageNode>("key", test_matte());
    auto grade = std::make_shared<MatteGrade>("warm_grade");
    grade->set_input("image", image);
    grade->set_input("matte", matte);
    grade->set_param("transform", node_transform("cdl"));
    grade->set_param("premultiplied", false);
    auto convert = std::make_shared<MatteGrade>("to_srgb");
    convert->set_input("image", grade);
    convert->set_param("whole_image", true);
    convert->set_param("transform", node_transform("colorspace"));
    Graph g;
    for (const NodeRef& n : std::vector<NodeRef> { image, matte, grade, convert })
        g.add(n);
    const std::string ccc = idtest::temp_dir() + "/looks.ccc";
    g.export_looks(ccc);

    auto file = OCIO::FileTransform::Create();
    file->setSrc(ccc.c_str());
    file->setCCCId("warm_grade");
    const auto cpu = OCIO::Config::CreateRaw()->getProcessor(file)->getDefaultCPUProcessor();
    const OIIO::ImageBuf in = test_image(false), out = grade->evaluate();
    ASSERT_FALSE(out.has_error()) << out.geterror();
    int inside = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            float px[4], got[4];
            in.getpixel(x, y, px);
            out.getpixel(x, y, got);
            if (matte_at(x, y) == 1.f) {
                cpu->applyRGBA(px);
                ++inside;
                for (int c = 0; c < 3; ++c)
                    EXPECT_NEAR(got[c], px[c], 1e-5f) << x << "," << y;
            } else if (matte_at(x, y) == 0.f) {
                for (int c = 0; c < 3; ++c)
                    EXPECT_TRUE(same_bits(got[c], px[c])) << x << "," << y;
            }
        }
    EXPECT_GT(inside, 100);
    // Only CDLs are ColorCorrections; the colour-space grade is named in looks.json.
    auto missing = OCIO::FileTransform::Create();
    missing->setSrc(ccc.c_str());
    missing->setCCCId("to_srgb");
    EXPECT_THROW(OCIO::Config::CreateRaw()->getProcessor(missing), OCIO::Exception);
    std::ifstream json_in(looks_json_path(ccc));
    const Value looks = Value::parse(json_in);
    EXPECT_EQ(looks["to_srgb"]["transform"], node_transform("colorspace"));
    EXPECT_EQ(looks["warm_grade"]["transform"], node_transform("cdl"));
    EXPECT_EQ(looks["warm_grade"]["list"], "");  // its matte is no Keyer
}
