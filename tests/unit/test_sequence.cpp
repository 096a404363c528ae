// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Frame sequences (src/lib/ops/sequence.cpp): path patterns, frame lists, chunks. The shared
// table tests/data/sequence_grammar.json holds the CLI and Python to the same grammar; these
// are the core's own cases, with error kinds and contexts.
#include "test_util.h"

#include <idmatte/sequence.h>

#include <numeric>

using namespace idmatte;
using Frames = std::vector<int>;

TEST(PathPattern, Tokens)
{
    EXPECT_EQ(PathPattern("a.####.exr").at(7), "a.0007.exr");
    EXPECT_EQ(PathPattern("a.@@@.exr").at(7), "a.007.exr");
    EXPECT_EQ(PathPattern("a.#.exr").at(1234), "a.1234.exr");  // wider than the token: in full
    EXPECT_EQ(PathPattern("a.%04d.exr").at(7), "a.0007.exr");
    EXPECT_EQ(PathPattern("a.%d.exr").at(7), "a.7.exr");
    EXPECT_EQ(PathPattern("dir.####/a.exr").at(3), "dir.0003/a.exr");
    // Not frame tokens: a bare %, a space-padded width, %s.
    for (const char* plain : { "a%.exr", "a.%4d.exr", "a.%s.exr", "plain.exr" }) {
        const PathPattern p(plain);
        EXPECT_FALSE(p.has_frame()) << plain;
        EXPECT_EQ(p.at(5), plain);
        EXPECT_EQ(p.text(), plain);
    }
    EXPECT_TRUE(PathPattern("a.####.exr").has_frame());
}

TEST(PathPattern, TwoTokensAreUsageErrors)
{
    for (const char* bad : { "a.####.%04d.exr", "a.#.@.exr", "a.%d%d.exr", "##/a.##.exr" })
        EXPECT_ERROR_KIND(PathPattern { bad }, ErrorKind::Usage, bad);
    EXPECT_ERROR_WITH(PathPattern("a.#.#.exr"), "a.#.#.exr: has two frame tokens");
    EXPECT_ERROR_KIND(PathPattern("a.#.exr").at(-1), ErrorKind::Usage, "a.#.exr");
}

TEST(PathPattern, FramesOnDisk)
{
    const std::string dir = idtest::temp_dir();
    for (const char* name : { "s.0001.exr", "s.0002.exr", "s.0100.exr", "s.12345.exr", "s.001.exr",
                              "s.01234.exr", "s.00x1.exr", "t.0003.exr", "s.0004.exr.tmp" })
        idtest::write_text(dir + "/" + name, "");
    EXPECT_EQ(PathPattern(dir + "/s.####.exr").frames_on_disk(), (Frames { 1, 2, 100, 12345 }));
    EXPECT_EQ(PathPattern(dir + "/s.%03d.exr").frames_on_disk(), (Frames { 1, 12345 }));
    EXPECT_EQ(PathPattern(dir + "/s.%d.exr").frames_on_disk(), (Frames { 12345 }));
    EXPECT_EQ(PathPattern(dir + "/none.####.exr").frames_on_disk(), Frames {});
    EXPECT_EQ(PathPattern(dir + "/s.0001.exr").frames_on_disk(), Frames {});  // no token
    EXPECT_ERROR_KIND(PathPattern(dir + "/f.####/a.exr").frames_on_disk(), ErrorKind::Usage,
                      dir + "/f.####/a.exr");
}

TEST(FrameList, Grammar)
{
    EXPECT_EQ(parse_frame_list("1-5"), (Frames { 1, 2, 3, 4, 5 }));
    EXPECT_EQ(parse_frame_list("1,5,10-12"), (Frames { 1, 5, 10, 11, 12 }));
    EXPECT_EQ(parse_frame_list("2-11x3"), (Frames { 2, 5, 8, 11 }));
    EXPECT_EQ(parse_frame_list("0"), (Frames { 0 }));
    EXPECT_EQ(parse_frame_list(" 3 , 1 "), (Frames { 3, 1 }));
    Frames odd(120);
    for (int i = 0; i < 120; ++i)
        odd[size_t(i)] = 1 + 2 * i;
    EXPECT_EQ(parse_frame_list("1-240x2"), odd);
    EXPECT_EQ(parse_frame_list("999999999"), (Frames { 999999999 }));
}

TEST(FrameList, RepeatsDroppedFirstStays)
{
    EXPECT_EQ(parse_frame_list("3,1-4,2,3"), (Frames { 3, 1, 2, 4 }));
    EXPECT_EQ(parse_frame_list("4,4,4"), (Frames { 4 }));
    EXPECT_EQ(parse_frame_list("10-1000,1-20"), [] {
        Frames f(991);
        std::iota(f.begin(), f.end(), 10);
        for (int i = 1; i < 10; ++i)
            f.push_back(i);
        return f;
    }());
}

TEST(FrameList, ErrorsAreUsageNamingTheText)
{
    for (const char* bad : { "-3", "1,-2", "2--1", "5-1", "1-10x0", "5x2", "1-x", "abc", "1,,2",
                             "1.5", "1-2-3", "", " ", "1234567890", "1-20000000" })
        EXPECT_ERROR_KIND(parse_frame_list(bad), ErrorKind::Usage, "frames '" + std::string(bad) + "'");
    EXPECT_ERROR_WITH(parse_frame_list("-3"), "frames '-3': '-3': frames are 0 or more");
    EXPECT_ERROR_WITH(parse_frame_list("5-1"), "range '5-1' ends before it starts");
    EXPECT_ERROR_WITH(parse_frame_list("1-x"), "frames '1-x': '1-x' is not a frame, range or stepped range");
    EXPECT_ERROR_WITH(parse_frame_list("1,2-,3"), "frames '1,2-,3': '2-' is not a frame");
    EXPECT_ERROR_WITH(parse_frame_list(""), "empty frame list");
    EXPECT_ERROR_WITH(parse_frame_list("1-5000000,1-6000000"), "more than 10000000 frames");
}

TEST(FrameList, LongListIsCompact)
{
    // Two million frames are two million ints, not a set or strings (issue 12).
    const Frames f = parse_frame_list("1-2000000");
    ASSERT_EQ(f.size(), 2000000u);
    EXPECT_EQ(f.front(), 1);
    EXPECT_EQ(f.back(), 2000000);
    EXPECT_EQ(parse_frame_list("1-1000000,500000-1500000").size(), 1500000u);
}

TEST(Chunk, ParseAndSlice)
{
    EXPECT_EQ(parse_chunk("3/10"), (std::pair<int, int> { 3, 10 }));
    EXPECT_EQ(parse_chunk("1/1"), (std::pair<int, int> { 1, 1 }));
    for (const char* bad : { "0/3", "4/3", "3", "a/b", "/3", "3/", "1/0", "-1/3" })
        EXPECT_ERROR_KIND(parse_chunk(bad), ErrorKind::Usage, "chunk '" + std::string(bad) + "'");
    const Frames all = parse_frame_list("1-10");
    EXPECT_EQ(chunk_slice(all, 1, 3), (Frames { 1, 2, 3 }));
    EXPECT_EQ(chunk_slice(all, 2, 3), (Frames { 4, 5, 6 }));
    EXPECT_EQ(chunk_slice(all, 3, 3), (Frames { 7, 8, 9, 10 }));
    EXPECT_EQ(chunk_slice({ 1, 2 }, 3, 4), Frames {});
    // The slices tile the list for any N: every frame once, in order, sizes within one.
    for (int n = 1; n <= 13; ++n) {
        Frames joined;
        size_t lo = all.size(), hi = 0;
        for (int k = 1; k <= n; ++k) {
            const Frames s = chunk_slice(all, k, n);
            lo = std::min(lo, s.size()), hi = std::max(hi, s.size());
            joined.insert(joined.end(), s.begin(), s.end());
        }
        EXPECT_EQ(joined, all) << n;
        EXPECT_LE(hi - lo, 1u) << n;
    }
    EXPECT_ERROR_KIND(chunk_slice(all, 4, 3), ErrorKind::Usage, "chunk 4/3");
}
