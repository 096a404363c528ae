// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// describe / to_text / to_json: the model of a file written here (two parts, three layers,
// manifests inline, sidecar and none, a hash collision, a broken layer), checked field by field
// against what the test wrote, and both renderings against that model.
#include <idmatte/file.h>
#include <idmatte/hash.h>
#include <idmatte/info.h>

#include "test_util.h"

#include <nlohmann/json.hpp>

using namespace idmatte;
using namespace idtest;

namespace {

struct Fixture {
    std::string dir, path;
    FileRef file;
};

Fixture two_parts()
{
    Fixture f;
    f.dir = temp_dir();
    f.path = f.dir + "/info.exr";
    const uint32_t a = hash_name("a"), b = hash_name("b");
    // Inline: three names, two of them sharing one id (a collision), so 3 names and 2 ids.
    TinyLayer inl { "Inl", pattern_ranks(6, 4, 2, { a, b }) };
    inl.manifest = "{\"a\":\"" + id_hex(a) + "\",\"b\":\"" + id_hex(b) + "\",\"c\":\"" + id_hex(b)
                   + "\"}";
    TinyLayer side { "Side", pattern_ranks(6, 4, 2, { a, b }) };
    side.sidecar = "side.json";
    side.conversion = "";
    write_text(f.dir + "/side.json", "{\"a\":\"" + id_hex(a) + "\"}");
    TinyPart p0 = one_layer_part(inl, 2, 1);
    p0.full_width = 20, p0.full_height = 10;
    p0.layers.push_back(side);
    TinyLayer bare { "Bare", pattern_ranks(3, 3, 1, { a }) };
    bare.hash = "";
    TinyPart p1 = one_layer_part(bare);
    p1.full_width = 20, p1.full_height = 10;  // the parts of a file share one display window
    p1.part_name = "second";
    write_exr(f.path, { p0, p1 });
    f.file = File::open(f.path);
    return f;
}

const LayerSummary& find(const FileInfo& info, const std::string& name)
{
    for (const LayerSummary& l : info.layers)
        if (l.name == name)
            return l;
    throw std::runtime_error("no layer " + name);
}

}  // namespace

TEST(Describe, Model)
{
    const Fixture f = two_parts();
    const FileInfo info = describe(*f.file);
    EXPECT_EQ(info.path, f.path);
    ASSERT_EQ(info.parts.size(), 2u);
    EXPECT_EQ(info.parts[0].name, "rgba");
    EXPECT_EQ(info.parts[0].nchannels, 8);
    EXPECT_FALSE(info.parts[0].tiled);
    EXPECT_EQ(info.parts[0].data_window, OIIO::ROI(2, 8, 1, 5));
    EXPECT_EQ(info.parts[0].display_window, OIIO::ROI(0, 20, 0, 10));
    EXPECT_EQ(info.parts[1].name, "second");
    EXPECT_FALSE(info.parts[1].tiled);
    EXPECT_FALSE(info.checked);
    EXPECT_TRUE(info.problems.empty());

    ASSERT_EQ(info.layers.size(), 3u);
    const LayerSummary& inl = find(info, "Inl");
    EXPECT_EQ(inl.key, layer_key("Inl"));
    EXPECT_EQ(inl.subimage, 0);
    EXPECT_EQ(inl.hash, "MurmurHash3_32");
    EXPECT_EQ(inl.conversion, "uint32_to_float32");
    EXPECT_EQ(inl.depth, 2);
    EXPECT_EQ(inl.channels, (std::vector<std::string> { "Inl00.R", "Inl00.G", "Inl00.B", "Inl00.A" }));
    EXPECT_EQ(inl.id_channel_type, "float");
    EXPECT_EQ(inl.manifest_source, ManifestSource::Inline);
    EXPECT_EQ(inl.manifest_names, 3u);
    EXPECT_EQ(inl.manifest_ids, 2u);
    EXPECT_TRUE(any_contains(inl.warnings, "hash collision"));
    const LayerSummary& side = find(info, "Side");
    EXPECT_EQ(side.manifest_source, ManifestSource::Sidecar);
    EXPECT_EQ(side.manifest_path, "side.json");
    EXPECT_EQ(side.manifest_names, 1u);
    EXPECT_EQ(side.conversion, "");
    const LayerSummary& bare = find(info, "Bare");
    EXPECT_EQ(bare.subimage, 1);
    EXPECT_EQ(bare.hash, "");
    EXPECT_EQ(bare.manifest_source, ManifestSource::None);
    EXPECT_TRUE(any_contains(bare.warnings, "no hash metadata"));
}

TEST(Describe, CheckAddsProblems)
{
    const Fixture f = two_parts();
    const FileInfo info = describe(*f.file, { true, 1 });
    EXPECT_TRUE(info.checked);
    // The collision, the missing conversion, the missing manifest are problems.
    EXPECT_TRUE(any_contains(info.problems, "hash collision"));
    EXPECT_TRUE(any_contains(info.problems, "'Side'"));
    EXPECT_TRUE(any_contains(info.problems, "'Bare'"));
    const std::string text = to_text(info);
    EXPECT_TRUE(contains(text, "  check: " + std::to_string(info.problems.size()) + " problem(s)\n"));
    for (const std::string& p : info.problems)
        EXPECT_TRUE(contains(text, "  problem: " + p + "\n"));
}

TEST(Describe, JsonRendersTheModel)
{
    const Fixture f = two_parts();
    const FileInfo info = describe(*f.file, { true, 0 });
    const nlohmann::json j = nlohmann::json::parse(to_json(info));
    EXPECT_EQ(j["file"], f.path);
    ASSERT_EQ(j["subimages"].size(), 2u);
    EXPECT_EQ(j["subimages"][0]["data_window"],
              (nlohmann::json { { "x", 2 }, { "y", 1 }, { "width", 6 }, { "height", 4 } }));
    EXPECT_EQ(j["subimages"][1]["tiled"], false);
    EXPECT_EQ(j["subimages"][1]["name"], "second");
    ASSERT_EQ(j["layers"].size(), 3u);
    for (size_t i = 0; i < info.layers.size(); ++i) {
        const LayerSummary& l = info.layers[i];
        const nlohmann::json& lj = j["layers"][i];
        EXPECT_EQ(lj["name"], l.name);
        EXPECT_EQ(lj["subimage"], l.subimage);
        EXPECT_EQ(lj["hash"], l.hash.empty() ? nlohmann::json(nullptr) : nlohmann::json(l.hash));
        EXPECT_EQ(lj["manifest"]["names"], l.manifest_names);
        EXPECT_EQ(lj["manifest"]["source"], manifest_source_name(l.manifest_source));
        EXPECT_EQ(lj["warnings"].size(), l.warnings.size());
    }
    EXPECT_EQ(j["problems"].size(), info.problems.size());
    // Unchecked: no "problems" key at all; one line with indent -1.
    const std::string line = to_json(describe(*f.file), -1);
    EXPECT_EQ(line.find('\n'), std::string::npos);
    EXPECT_FALSE(nlohmann::json::parse(line).contains("problems"));
}

TEST(Describe, Text)
{
    const Fixture f = two_parts();
    const std::string t = to_text(describe(*f.file));
    EXPECT_EQ(t.rfind(f.path + ": 2 part(s), 3 layer(s)\n", 0), 0u);
    EXPECT_TRUE(contains(t, "  part 0 'rgba': data 6x4 at (2,1), display 20x10 at (0,0), 8 channels, scanline\n"));
    EXPECT_TRUE(contains(t, "  part 1 'second': data 3x3 at (0,0), display 20x10 at (0,0), 2 channels, scanline\n"));
    EXPECT_TRUE(contains(t, "  layer 'Inl' (key " + layer_key("Inl")
                                + ", part 0): MurmurHash3_32, uint32_to_float32, depth 2, id channels float\n"));
    EXPECT_TRUE(contains(t, "    manifest: inline, 3 names, 2 ids\n"));
    EXPECT_TRUE(contains(t, "    manifest: sidecar 'side.json', 1 names, 1 ids\n"));
    EXPECT_TRUE(contains(t, "  layer 'Bare' (key " + layer_key("Bare") + ", part 1): no hash, "));
    EXPECT_FALSE(contains(t, "check:"));
}
