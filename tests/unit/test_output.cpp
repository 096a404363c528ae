// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// write_image and TemporaryFile: atomic, reproducible writes that leave nothing behind on
// failure and report every temporary file to the hooks.
#include <idmatte/output.h>

#include <idmatte/file.h>
#include <idmatte/hash.h>
#include <idmatte/idmatte.h>

#include "test_util.h"

#include <OpenImageIO/imagebuf.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>

using namespace idmatte;
using namespace idtest;
using Strings = std::vector<std::string>;

namespace {

// A 4x3 one-channel image at (2, 1) in a 10x8 display window, pixel i = i / 16.
OIIO::ImageBuf small_image()
{
    OIIO::ImageSpec spec(4, 3, 1, OIIO::TypeDesc::FLOAT);
    spec.x = 2, spec.y = 1, spec.full_width = 10, spec.full_height = 8;
    spec.channelnames = { "A" };
    OIIO::ImageBuf buf(spec, OIIO::InitializePixels::No);
    float* p = static_cast<float*>(buf.localpixels());
    for (int i = 0; i < 12; ++i)
        p[i] = float(i) / 16.f;
    return buf;
}

Strings listing(const std::string& dir)
{
    Strings out;
    for (const auto& e : fs::directory_iterator(dir))
        out.push_back(e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
}

std::string bytes(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

// A file name of 250 bytes: the folder takes it (ext4's limit is 255), but not its temporary
// name, at least 9 bytes longer (".", ".tmp-", the pid, "-", a counter) whatever the pid. With
// 240, a pid of 3 digits made the temporary name fit (the tests failed on a machine whose pids
// had wrapped around).
std::string long_name(char c) { return std::string(246, c) + ".exr"; }

}  // namespace

TEST(WriteImage, AtomicAndReproducible)
{
    const std::string dir = temp_dir(), path = dir + "/m.exr";
    const OIIO::ImageBuf image = small_image();
    write_image(image, path);
    EXPECT_EQ(listing(dir), Strings { "m.exr" });  // no temporary left
    const std::string first = bytes(path);
    write_image(image, path);  // replaces the file whole
    EXPECT_EQ(bytes(path), first) << "the same image must give the same bytes (no time stamp)";

    OIIO::ImageBuf back(path);
    ASSERT_TRUE(back.read(0, 0, true, OIIO::TypeDesc::FLOAT)) << back.geterror();
    EXPECT_EQ(back.roi(), image.roi());
    EXPECT_EQ(back.roi_full(), image.roi_full());
    EXPECT_EQ(back.spec().channelnames, Strings { "A" });
    EXPECT_EQ(back.spec().get_string_attribute("DateTime"), "");
    EXPECT_EQ(back.spec().get_string_attribute("compression"), "zip");
    for (int i = 0; i < 12; ++i)
        EXPECT_EQ(static_cast<const float*>(back.localpixels())[i], float(i) / 16.f);
}

TEST(WriteImage, Options)
{
    const std::string dir = temp_dir();
    WriteImageOptions o;
    o.stamp_datetime = true;
    o.compression = "piz";
    o.type = OIIO::TypeDesc::HALF;
    o.attributes.attribute("idmatte/note", "hello");
    o.attributes.attribute("compression", "zips");  // an attribute wins over the option
    write_image(small_image(), dir + "/o.exr", o);
    OIIO::ImageBuf back(dir + "/o.exr");
    const OIIO::ImageSpec& spec = back.spec();
    EXPECT_NE(spec.get_string_attribute("DateTime"), "");
    EXPECT_EQ(spec.get_string_attribute("compression"), "zips");
    EXPECT_EQ(spec.get_string_attribute("idmatte/note"), "hello");
    EXPECT_EQ(spec.format, OIIO::TypeDesc::HALF);
}

TEST(WriteImage, OtherFormatsByExtension)
{
    const std::string dir = temp_dir();
    WriteImageOptions o;
    o.type = OIIO::TypeDesc::UINT16;
    write_image(small_image(), dir + "/p.png", o);
    OIIO::ImageBuf back(dir + "/p.png");
    EXPECT_EQ(back.spec().format, OIIO::TypeDesc::UINT16);
    EXPECT_EQ(back.file_format_name(), "png");
    EXPECT_EQ(listing(dir), Strings { "p.png" });
}

TEST(WriteImage, FailuresLeaveNothing)
{
    const std::string dir = temp_dir(), input = dir + "/in.exr";
    write_image(small_image(), input);
    const std::string before = bytes(input);
    WriteImageOptions o;
    o.protect = { input };
    EXPECT_ERROR_WITH(write_image(small_image(), dir + "/./in.exr", o), dir + "/./in.exr",
                      "is also an input: refusing to overwrite the input file");
    fs::create_hard_link(input, dir + "/link.exr");
    EXPECT_ERROR_WITH(write_image(small_image(), dir + "/link.exr", o), "refusing to overwrite");
    fs::remove(dir + "/link.exr");
    EXPECT_EQ(bytes(input), before);

    EXPECT_ERROR_WITH(write_image(small_image(), dir + "/no_such_dir/m.exr"), "no_such_dir/m.exr",
                      "folder '" + dir + "/no_such_dir' does not exist");
    EXPECT_ERROR_WITH(write_image(small_image(), dir + "/m.nosuchformat"), "m.nosuchformat",
                      "cannot write '.nosuchformat' files");
    EXPECT_EQ(listing(dir), Strings { "in.exr" });
}

// A name the folder takes, whose temporary name (longer) it does not: the write fails after
// the temporary file is made, and the error names the path the user gave (issue 19, 13).
TEST(WriteImage, ErrorsNameTheFinalPathNeverTheTemporaryOne)
{
    const std::string dir = temp_dir();
    const std::string path = dir + "/" + long_name('n');
    EXPECT_ERROR_KIND(write_image(small_image(), path), ErrorKind::Output, path);
    try {
        write_image(small_image(), path);
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()).find(".tmp-"), std::string::npos) << e.what();
    }
    EXPECT_EQ(listing(dir), Strings {});
    TemporaryFile t(dir + "/x.exr");
    EXPECT_EQ(t.final_named("cannot open \"" + t.path() + "\": no"), "cannot open \"" + dir + "/x.exr\": no");
}

TEST(WriteImage, HooksSeeEveryTemporaryFile)
{
    const std::string dir = temp_dir();
    Strings tracked;
    std::vector<int> forgotten;
    WriteImageOptions o;
    o.temporary_hooks.track = [&](const std::string& temp) {
        std::error_code ec;  // a name too long for the folder is not an error here
        EXPECT_FALSE(fs::exists(temp, ec));
        tracked.push_back(temp);
        return 40 + int(tracked.size());
    };
    o.temporary_hooks.forget = [&](int token) { forgotten.push_back(token); };
    write_image(small_image(), dir + "/h.exr", o);
    ASSERT_EQ(tracked.size(), 1u);
    const fs::path temp(tracked[0]);
    EXPECT_EQ(temp.parent_path(), fs::path(dir));  // same folder: the rename is atomic
    EXPECT_EQ(temp.filename().string()[0], '.');   // hidden
    EXPECT_EQ(temp.extension(), ".exr");           // the same format
    EXPECT_EQ(forgotten, std::vector<int> { 41 });
    EXPECT_FALSE(fs::exists(temp));

    // A failed write is forgotten too (a temporary name too long for the folder); a hook that
    // refuses stops the write before it starts.
    EXPECT_ERROR_WITH(write_image(small_image(), dir + "/" + long_name('h'), o),
                      "cannot write");
    EXPECT_EQ(forgotten, (std::vector<int> { 41, 42 }));
    o.temporary_hooks.track = [](const std::string& temp) -> int {
        throw Error(temp, "too many files");
    };
    EXPECT_ERROR_WITH(write_image(small_image(), dir + "/r.exr", o), "too many files");
    EXPECT_EQ(forgotten.size(), 2u);
    EXPECT_EQ(listing(dir), Strings { "h.exr" });
}

TEST(TemporaryFile, RemovedUnlessCommitted)
{
    const std::string dir = temp_dir();
    std::string temp;
    {
        TemporaryFile t(dir + "/a.json");
        temp = t.path();
        EXPECT_NE(temp, TemporaryFile(dir + "/a.json").path());  // unique per call
        write_text(temp, "{}");
    }
    EXPECT_FALSE(fs::exists(temp));
    {
        TemporaryFile t(dir + "/a.json");
        write_text(t.path(), "{}");
        t.commit();
    }
    EXPECT_EQ(bytes(dir + "/a.json"), "{}");
    fs::create_directory(dir + "/d");
    write_text(dir + "/d/x", "");
    {
        TemporaryFile t(dir + "/d");  // a non-empty folder cannot be replaced by a file
        write_text(t.path(), "x");
        EXPECT_ERROR_WITH(t.commit(), dir + "/d", "cannot rename the finished file into place");
    }
    EXPECT_EQ(listing(dir), (Strings { "a.json", "d" }));
}

// ---------------------------------------------------------------------------------------------
// File names for one file per manifest name

TEST(FileNames, KeepUtf8ReplaceOnlyWhatAFileNameCannotHold)
{
    using Strings = std::vector<std::string>;
    EXPECT_EQ(file_names(Strings { "равнина", "bunny1:body", "comma, inside", "Grüße 日本" }),
              (Strings { "равнина", "bunny1:body", "comma, inside", "Grüße 日本" }));
    EXPECT_EQ(file_names(Strings { "a/b", "a\\b", "tab\there", "nl\n", ".hidden", "..", "" }),
              (Strings { "a_b", "a_b_2", "tab_here", "nl_", "_hidden", "_", "unnamed" }));
    // Trailing spaces and dots are dropped (Windows drops them, and a name ending so hides).
    EXPECT_EQ(file_names(Strings { "name containing a \"quote\"  ", "dots...", " . .", "a. b" }),
              (Strings { "name containing a \"quote\"", "dots", "unnamed", "a. b" }));
    // Bytes that are not UTF-8 (a stray continuation, a truncated sequence, an overlong '/').
    EXPECT_EQ(file_names(Strings { "x\x80y", "z\xd0", "\xc0\xaf" }),
              (Strings { "x_y", "z_", "__" }));
    // Repeats are made unique; long names are cut at a character boundary.
    EXPECT_EQ(file_names(Strings { "a", "a", "a" }), (Strings { "a", "a_2", "a_3" }));
    std::string long_name;
    for (int i = 0; i < 150; ++i)
        long_name += "ж";  // 2 bytes each
    const std::string cut = file_names(Strings { long_name }).front();
    EXPECT_EQ(cut.size(), 200u);
    EXPECT_EQ(cut, long_name.substr(0, 200));
}
