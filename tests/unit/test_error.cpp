// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// idmatte::Error (kind, context, one-line message) and FirstException (exceptions never escape
// a parallel_for worker), and the kinds some core failures carry.
#include "test_util.h"

#include <idmatte/file.h>
#include <idmatte/matte.h>
#include <idmatte/matte_list.h>
#include <idmatte/rank_image.h>

#include <OpenImageIO/parallel.h>

#include <atomic>

using namespace idmatte;

TEST(Error, KindContextMessage)
{
    const Error old1("plain message");
    EXPECT_EQ(old1.kind(), ErrorKind::Input);
    EXPECT_EQ(old1.context(), "");
    EXPECT_STREQ(old1.what(), "plain message");
    EXPECT_EQ(old1.message(), "plain message");

    const Error old2("shot.exr", "no such file");
    EXPECT_EQ(old2.kind(), ErrorKind::Input);
    EXPECT_EQ(old2.context(), "shot.exr");
    EXPECT_STREQ(old2.what(), "shot.exr: no such file");
    EXPECT_EQ(old2.message(), "no such file");

    const Error e(ErrorKind::Output, "out\n.exr", "cannot write");
    EXPECT_EQ(e.kind(), ErrorKind::Output);
    EXPECT_EQ(e.context(), "out\\x0a.exr");  // one line, context and message alike
    EXPECT_STREQ(e.what(), "out\\x0a.exr: cannot write");
    EXPECT_EQ(e.message(), "cannot write");

    EXPECT_STREQ(error_kind_name(ErrorKind::Usage), "usage");
    EXPECT_STREQ(error_kind_name(ErrorKind::Input), "input");
    EXPECT_STREQ(error_kind_name(ErrorKind::Output), "output");
    EXPECT_STREQ(error_kind_name(ErrorKind::Format), "format");
    EXPECT_STREQ(error_kind_name(ErrorKind::Resource), "resource");
}

TEST(Error, FirstExceptionIsRethrownAfterTheLoop)
{
    FirstException first;
    std::atomic<int> ran { 0 };
    OIIO::parallel_for(int64_t(0), int64_t(1000), [&](int64_t i) {
        first.run([&] {
            ++ran;
            if (i % 100 == 7)
                throw Error(ErrorKind::Resource, "task " + std::to_string(i), "failed");
        });
    });
    EXPECT_TRUE(first.failed());
    EXPECT_LE(ran.load(), 1000);
    EXPECT_ERROR_WITH(first.rethrow(), "failed");
    try {
        first.rethrow();
    } catch (const Error& e) {
        EXPECT_EQ(e.kind(), ErrorKind::Resource);  // the exception itself, kind and all
    }
    FirstException none;
    none.run([] {});
    EXPECT_FALSE(none.failed());
    none.rethrow();  // nothing to throw
}

TEST(Error, KernelErrorsCarryTheLayer)
{
    const OIIO::ROI roi(0, 2, 0, 2);
    const RankImage ranks(roi, roi, 1, Plane<uint32_t>(4), Plane<float>(4),
                          "shot.exr: layer 'CryptoObject'");
    EXPECT_EQ(ranks.context(), "shot.exr: layer 'CryptoObject'");
    EXPECT_ERROR_KIND(matte(ranks, Selection(), OIIO::ROI(10, 12, 10, 12)), ErrorKind::Usage,
                      "shot.exr: layer 'CryptoObject'");
    EXPECT_ERROR_KIND(keyable(ranks, OIIO::ROI(10, 12, 10, 12)), ErrorKind::Usage,
                      "shot.exr: layer 'CryptoObject'");
    EXPECT_ERROR_KIND(RankImage(roi, roi, 2, Plane<uint32_t>(3), Plane<float>(3), "c"), ErrorKind::Usage,
                      "c");
}

TEST(Error, CoreKinds)
{
    const std::string dir = idtest::temp_dir();
    EXPECT_ERROR_KIND(File::open(dir + "/missing.exr"), ErrorKind::Input, dir + "/missing.exr");
    EXPECT_ERROR_KIND(File::open(dir), ErrorKind::Input, dir);
    idtest::write_text(dir + "/text.exr", "not an image");
    EXPECT_ERROR_KIND(File::open(dir + "/text.exr"), ErrorKind::Format, dir + "/text.exr");
    EXPECT_ERROR_KIND(parse_list("\"open"), ErrorKind::Usage, "matte list");
    EXPECT_ERROR_KIND(parse_pick_mode("toggle"), ErrorKind::Usage, "");
    EXPECT_ERROR_KIND(parse_preview_mode("rainbow"), ErrorKind::Usage, "");
}
