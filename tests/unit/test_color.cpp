// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Display colour: the shipped config found, $OCIO winning, the default view against the sRGB
// formula (IEC 61966-2-1, written out here), premultiplied colour unpremultiplied around the
// transform, colour spaces by name, unknown names refused.
#include <idmatte/color.h>

#include "test_util.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>

using namespace idmatte;
using namespace idtest;

namespace {

double srgb(double v) { return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055; }

// OCIO's CPU path evaluates the power with a fast approximation.
constexpr double k_tol = 2e-4;

// Without $OCIO for the test's duration.
struct NoOcioEnv {
    std::string saved;
    bool had = false;
    NoOcioEnv()
    {
        if (const char* e = std::getenv("OCIO"))
            had = true, saved = e;
        ::unsetenv("OCIO");
    }
    ~NoOcioEnv()
    {
        if (had)
            ::setenv("OCIO", saved.c_str(), 1);
        else
            ::unsetenv("OCIO");
    }
};

// One row of pixels (r, g, b[, a]).
OIIO::ImageBuf row(const std::vector<std::vector<float>>& pixels)
{
    const int nch = int(pixels[0].size());
    OIIO::ImageSpec spec(int(pixels.size()), 1, nch, OIIO::TypeDesc::FLOAT);
    spec.alpha_channel = nch == 4 ? 3 : -1;
    OIIO::ImageBuf buf(spec);
    for (int x = 0; x < int(pixels.size()); ++x)
        buf.setpixel(x, 0, pixels[size_t(x)].data(), nch);
    return buf;
}

float at(const OIIO::ImageBuf& b, int x, int c) { return b.getchannel(x, 0, 0, c); }

}  // namespace

TEST(Color, ShippedConfigAndOcioOverride)
{
    NoOcioEnv guard;
    const std::string shipped = default_ocio_config();
    ASSERT_FALSE(shipped.empty());
    EXPECT_TRUE(std::filesystem::is_regular_file(shipped));
    EXPECT_EQ(std::filesystem::path(shipped).filename(), "config.ocio");
    ::setenv("OCIO", "/some/where/else.ocio", 1);
    EXPECT_EQ(default_ocio_config(), "/some/where/else.ocio");
}

TEST(Color, DefaultViewIsSrgb)
{
    NoOcioEnv guard;
    const std::vector<float> values = { 0.f, 0.001f, 0.0031308f, 0.018f, 0.2f, 0.5f, 1.f };
    std::vector<std::vector<float>> px;
    for (float v : values)
        px.push_back({ v, v * 0.5f, v * 0.25f });
    const OIIO::ImageBuf out = to_display(row(px));
    for (size_t i = 0; i < values.size(); ++i)
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(at(out, int(i), c), srgb(values[i] / double(1 << c)), k_tol)
                << "value " << values[i] << " channel " << c;
}

TEST(Color, PremultipliedColourIsUnpremultipliedAroundTheTransform)
{
    NoOcioEnv guard;
    // Colour (0.2, 0.1, 0.05) at alpha 0.5, stored premultiplied; and an opaque pixel, and a
    // transparent one (left alone).
    const OIIO::ImageBuf in = row({ { 0.1f, 0.05f, 0.025f, 0.5f }, { 0.2f, 0.1f, 0.05f, 1.f },
                                    { 0.f, 0.f, 0.f, 0.f } });
    const OIIO::ImageBuf out = to_display(in);
    const double colour[3] = { 0.2, 0.1, 0.05 };
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(at(out, 0, c), 0.5 * srgb(colour[c]), k_tol);
        // The transform of the darkened colour is visibly different (the old behaviour).
        EXPECT_GT(std::abs(at(out, 0, c) - srgb(0.5 * colour[c])), 0.02);
        EXPECT_NEAR(at(out, 1, c), srgb(colour[c]), k_tol);
        EXPECT_EQ(at(out, 2, c), 0.f);
    }
    EXPECT_EQ(at(out, 0, 3), 0.5f);
    // Straight (unpremultiplied) colour: the transform applies to the stored values.
    const OIIO::ImageBuf straight = to_display(in, {}, {}, false);
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(at(straight, 0, c), srgb(0.5 * colour[c]), k_tol);
}

TEST(Color, NamedColourSpaces)
{
    NoOcioEnv guard;
    const OIIO::ImageBuf in = row({ { 0.2f, 0.4f, 0.8f } });
    const OIIO::ImageBuf s = to_colorspace(in, "sRGB");
    const OIIO::ImageBuf raw = to_colorspace(in, "raw");
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(at(s, 0, c), srgb(0.2 * double(1 << c)), k_tol);
        EXPECT_EQ(at(raw, 0, c), at(in, 0, c));
    }
    EXPECT_NO_THROW(check_colorspace("sRGB"));
    EXPECT_NO_THROW(check_colorspace(""));
    EXPECT_ERROR_WITH(check_colorspace("Nowhere"), "OCIO", "Nowhere");
    EXPECT_ERROR_WITH(to_colorspace(in, "Nowhere"), "Nowhere");
    EXPECT_ERROR_WITH(to_display(in, "NoDisplay"), "NoDisplay");
}

TEST(Color, OcioConfigFromTheEnvironment)
{
    NoOcioEnv guard;
    // A config whose only view halves the colour (shared with the CLI's test).
    const std::string path = std::string(IDMATTE_TEST_SUPPORT) + "/half_view.ocio";
    ::setenv("OCIO", path.c_str(), 1);
    const OIIO::ImageBuf out = to_display(row({ { 0.2f, 0.4f, 0.8f } }));
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(at(out, 0, c), 0.1 * double(1 << c), 1e-6);
    ::setenv("OCIO", (temp_dir() + "/x.missing").c_str(), 1);
    EXPECT_ERROR_WITH(color_config(), "OCIO", ".missing");
}
