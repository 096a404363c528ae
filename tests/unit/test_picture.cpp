// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// display_picture: the display window, the display transform of colour only, the file's type
// rounded as OpenImageIO writes it; and write_output's PNG holds exactly those pixels (the
// viewer shows display_picture, the CLI writes the file). Expected values from the sRGB
// formula and the 8-bit rounding, computed here.
#include <idmatte/picture.h>
#include <idmatte/write.h>

#include "test_util.h"

#include <OpenImageIO/imagebufalgo.h>

#include <cmath>

using namespace idmatte;
using namespace idtest;

namespace {

double srgb(double v) { return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055; }

// A 2x1 data window at (1, 1) inside a 4x3 display window, every channel `value`.
OIIO::ImageBuf grey(int channels, float value)
{
    OIIO::ImageSpec spec(2, 1, channels, OIIO::TypeDesc::FLOAT);
    spec.x = spec.y = 1;
    spec.full_x = spec.full_y = 0;
    spec.full_width = 4, spec.full_height = 3;
    OIIO::ImageBuf buf(spec);
    std::vector<float> v(size_t(channels), value);
    OIIO::ImageBufAlgo::fill(buf, v);
    return buf;
}

uint8_t pixel(const OIIO::ImageBuf& b, int x, int y, int c)
{
    return static_cast<const uint8_t*>(b.pixeladdr(x, y))[c];
}

}  // namespace

TEST(Picture, DataIsTheDisplayWindowRoundedToEightBits)
{
    const OIIO::ImageBuf p = display_picture(grey(1, 0.5f), ImageRole::Data, OIIO::TypeDesc::UINT8);
    ASSERT_EQ(p.spec().format, OIIO::TypeDesc::UINT8);
    EXPECT_EQ(p.roi(), OIIO::ROI(0, 4, 0, 3, 0, 1, 0, 1));
    EXPECT_EQ(pixel(p, 1, 1, 0), 128);  // 0.5 * 255 = 127.5 rounds up
    EXPECT_EQ(pixel(p, 2, 1, 0), 128);
    EXPECT_EQ(pixel(p, 0, 0, 0), 0);    // outside the data window: black
    EXPECT_EQ(pixel(p, 3, 2, 0), 0);
}

TEST(Picture, ColourGoesThroughTheDisplayTransformOnlyForIntegerTypes)
{
    const OIIO::ImageBuf p = display_picture(grey(3, 0.18f), ImageRole::Colour,
                                             OIIO::TypeDesc::UINT8);
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(pixel(p, 1, 1, c), std::floor(srgb(0.18) * 255 + 0.5), 1.0) << c;
    const OIIO::ImageBuf raw = display_picture(grey(3, 0.18f), ImageRole::Colour,
                                               OIIO::TypeDesc::UINT8, "none");
    EXPECT_EQ(pixel(raw, 1, 1, 0), 46);  // 0.18 * 255 = 45.9
    const OIIO::ImageBuf linear = display_picture(grey(3, 0.18f), ImageRole::Colour,
                                                  OIIO::TypeDesc::FLOAT);
    EXPECT_EQ(linear.getchannel(1, 1, 0, 0), 0.18f);  // a float picture stays scene-linear
}

TEST(Picture, WriteOutputWritesThePicture)
{
    const OIIO::ImageBuf image = grey(3, 0.25f);
    for (ImageRole role : { ImageRole::Data, ImageRole::Colour }) {
        const std::string path = temp_dir() + "/p.png";
        OutputOptions options;
        options.type = OIIO::TypeDesc::UINT8;
        ASSERT_TRUE(write_output(image, role, path, options));
        OIIO::ImageBuf back(path);
        ASSERT_TRUE(back.read(0, 0, true, OIIO::TypeDesc::UINT8)) << back.geterror();
        const OIIO::ImageBuf p = display_picture(image, role, OIIO::TypeDesc::UINT8);
        ASSERT_EQ(back.roi(), p.roi());
        for (int y = 0; y < 3; ++y)
            for (int x = 0; x < 4; ++x)
                for (int c = 0; c < 3; ++c)
                    EXPECT_EQ(pixel(back, x, y, c), pixel(p, x, y, c)) << x << "," << y << "," << c;
    }
}
