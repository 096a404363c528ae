// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Scene JSON v1: defaults, values, and every kind of bad input with its exact message.
#include "test_util.h"

#include <idmatte/scene.h>

#include <nlohmann/json.hpp>

#include <functional>

using idmatte::Scene;
using nlohmann::json;

namespace {

json minimal()
{
    return json::parse(R"({"width": 8, "height": 4, "objects": [
        {"name": "a", "shape": {"type": "disc", "center": [1, 2], "radius": 1}},
        {"name": "b", "shape": {"type": "rect", "min": [0, 0], "max": [2, 2]}},
        {"name": "c", "shape": {"type": "polygon", "points": [[0, 0], [3, 0], [0, 3]]}}]})");
}

Scene parse(const json& j) { return idmatte::parse_scene(j.dump(), "scene.json"); }

}  // namespace

TEST(Scene, DefaultsOfMissingKeys)
{
    const Scene s = parse(minimal());
    EXPECT_EQ(s.version, 1);
    EXPECT_EQ(s.width, 8);
    EXPECT_EQ(s.height, 4);
    EXPECT_EQ(s.samples, 64);
    EXPECT_EQ(s.seed, 0u);
    EXPECT_EQ(s.filter.type, idmatte::FilterType::Gaussian);
    EXPECT_EQ(s.filter.width, 2.0);
    EXPECT_EQ(s.depth, 6);
    EXPECT_EQ(s.shutter[0], 0.0);
    EXPECT_EQ(s.shutter[1], 1.0);
    EXPECT_TRUE(s.strip_namespaces);
    EXPECT_EQ(s.hash, idmatte::HashKind::Murmur3);
    EXPECT_EQ(s.manifest, idmatte::ManifestMode::Embedded);
    EXPECT_FALSE(s.split);
    ASSERT_EQ(s.objects.size(), 3u);
    const auto& a = s.objects[0];
    EXPECT_EQ(a.name, "a");
    EXPECT_EQ(a.material, "default");
    EXPECT_EQ(a.z, 0.0);
    EXPECT_EQ(a.color, (std::array<double, 3> { 1, 1, 1 }));
    EXPECT_EQ(a.opacity, 1.0);
    EXPECT_EQ(a.motion, (std::array<double, 2> { 0, 0 }));
    EXPECT_EQ(a.defocus, 0.0);
    EXPECT_EQ(a.shape.type, idmatte::ShapeType::Disc);
    EXPECT_EQ(a.shape.center, (std::array<double, 2> { 1, 2 }));
    EXPECT_EQ(a.shape.radius, 1.0);
    EXPECT_EQ(s.objects[1].shape.type, idmatte::ShapeType::Rect);
    EXPECT_EQ(s.objects[1].shape.max, (std::array<double, 2> { 2, 2 }));
    EXPECT_EQ(s.objects[2].shape.type, idmatte::ShapeType::Polygon);
    EXPECT_EQ(s.objects[2].shape.points.size(), 3u);
}

TEST(Scene, EveryKeyIsRead)
{
    // The example of INTERFACE.md, with the non-default value of every key.
    const Scene s = idmatte::parse_scene(R"({ "version": 1, "width": 320, "height": 240,
        "samples": 16, "seed": 7, "filter": {"type": "mitchell", "width": 3.5},
        "depth": 5, "shutter": [-0.5, 0.5], "strip_namespaces": false,
        "hash": "djb2", "manifest": "sidecar", "split": true,
        "objects": [
          {"name": "bunny1:body", "material": "fur", "z": 1.0, "color": [0.8, 0.7, 0.6],
           "opacity": 0.25, "motion": [3, -1], "defocus": 2.5,
           "shape": {"type": "disc", "center": [100.5, 80], "radius": 30}}
        ] })",
                                         "x.json");
    EXPECT_EQ(s.samples, 16);
    EXPECT_EQ(s.seed, 7u);
    EXPECT_EQ(s.filter.type, idmatte::FilterType::Mitchell);
    EXPECT_EQ(s.filter.width, 3.5);
    EXPECT_EQ(s.depth, 5);
    EXPECT_EQ(s.shutter[0], -0.5);
    EXPECT_FALSE(s.strip_namespaces);
    EXPECT_EQ(s.hash, idmatte::HashKind::DJB2);
    EXPECT_EQ(s.manifest, idmatte::ManifestMode::Sidecar);
    EXPECT_TRUE(s.split);
    const auto& o = s.objects.at(0);
    EXPECT_EQ(o.material, "fur");
    EXPECT_EQ(o.z, 1.0);
    EXPECT_EQ(o.color[1], 0.7);
    EXPECT_EQ(o.opacity, 0.25);
    EXPECT_EQ(o.motion[1], -1.0);
    EXPECT_EQ(o.defocus, 2.5);
    EXPECT_EQ(o.shape.center[0], 100.5);
}

TEST(Scene, FilterTypesAndWidthDefault)
{
    for (auto [name, type] : { std::pair { "box", idmatte::FilterType::Box },
                               std::pair { "triangle", idmatte::FilterType::Triangle },
                               std::pair { "gaussian", idmatte::FilterType::Gaussian },
                               std::pair { "blackman-harris", idmatte::FilterType::BlackmanHarris },
                               std::pair { "mitchell", idmatte::FilterType::Mitchell } }) {
        json j = minimal();
        j["filter"] = { { "type", name } };
        const Scene s = parse(j);
        EXPECT_EQ(s.filter.type, type) << name;
        EXPECT_EQ(s.filter.width, 2.0) << name;
        EXPECT_STREQ(idmatte::filter_type_name(type), name);
    }
}

TEST(Scene, EmptyObjectListIsAScene)
{
    json j = minimal();
    j["objects"] = json::array();
    EXPECT_TRUE(parse(j).objects.empty());
}

// Each bad input, the exact message it must give.
TEST(Scene, BadValuesNameTheKeyPath)
{
    struct Case {
        const char* what;
        std::function<void(json&)> edit;
        std::string message;
    };
    const std::vector<Case> cases = {
        { "negative radius", [](json& j) { j["objects"][0]["shape"]["radius"] = -1; },
          "scene.json: objects[0].shape.radius: must be >= 0" },
        { "radius of the third object",
          [](json& j) {
              j["objects"][2] = json::parse(
                  R"({"name": "c", "shape": {"type": "disc", "center": [0, 0], "radius": -0.5}})");
          },
          "scene.json: objects[2].shape.radius: must be >= 0" },
        { "unknown top key", [](json& j) { j["sample"] = 4; }, "scene.json: sample: unknown key" },
        { "unknown object key", [](json& j) { j["objects"][1]["colour"] = { 1, 0, 0 }; },
          "scene.json: objects[1].colour: unknown key" },
        { "key of another shape", [](json& j) { j["objects"][0]["shape"]["min"] = { 0, 0 }; },
          "scene.json: objects[0].shape.min: unknown key" },
        { "unknown filter key", [](json& j) { j["filter"] = { { "radius", 1 } }; },
          "scene.json: filter.radius: unknown key" },
        { "width is a string", [](json& j) { j["width"] = "8"; },
          "scene.json: width: must be an integer" },
        { "width is fractional", [](json& j) { j["width"] = 8.5; },
          "scene.json: width: must be an integer" },
        { "width zero", [](json& j) { j["width"] = 0; }, "scene.json: width: must be > 0" },
        { "height negative", [](json& j) { j["height"] = -3; },
          "scene.json: height: must be > 0" },
        { "samples zero", [](json& j) { j["samples"] = 0; }, "scene.json: samples: must be > 0" },
        { "depth zero", [](json& j) { j["depth"] = 0; }, "scene.json: depth: must be > 0" },
        { "unknown filter", [](json& j) { j["filter"] = { { "type", "lanczos" } }; },
          "scene.json: filter.type: unknown filter 'lanczos' (expected box, triangle, gaussian, "
          "blackman-harris or mitchell)" },
        { "filter width zero", [](json& j) { j["filter"] = { { "width", 0 } }; },
          "scene.json: filter.width: must be > 0" },
        { "unknown shape", [](json& j) { j["objects"][0]["shape"]["type"] = "star"; },
          "scene.json: objects[0].shape.type: unknown shape 'star' (expected disc, rect or "
          "polygon)" },
        { "unknown hash", [](json& j) { j["hash"] = "md5"; },
          "scene.json: hash: unknown hash 'md5' (expected murmur3 or djb2)" },
        { "unknown manifest", [](json& j) { j["manifest"] = "external"; },
          "scene.json: manifest: unknown manifest mode 'external' (expected embedded or "
          "sidecar)" },
        { "version 2", [](json& j) { j["version"] = 2; },
          "scene.json: version: unsupported version 2 (this build reads version 1)" },
        { "missing width", [](json& j) { j.erase("width"); },
          "scene.json: width: missing (required)" },
        { "missing objects", [](json& j) { j.erase("objects"); },
          "scene.json: objects: missing (required)" },
        { "missing shape", [](json& j) { j["objects"][1].erase("shape"); },
          "scene.json: objects[1].shape: missing (required)" },
        { "missing name", [](json& j) { j["objects"][2].erase("name"); },
          "scene.json: objects[2].name: missing (required)" },
        { "objects not an array", [](json& j) { j["objects"] = json::object(); },
          "scene.json: objects: must be an array" },
        { "object not an object", [](json& j) { j["objects"][0] = 3; },
          "scene.json: objects[0]: must be an object" },
        { "opacity above 1", [](json& j) { j["objects"][0]["opacity"] = 1.5; },
          "scene.json: objects[0].opacity: must be in [0, 1]" },
        { "negative defocus", [](json& j) { j["objects"][0]["defocus"] = -1; },
          "scene.json: objects[0].defocus: must be >= 0" },
        { "colour of two", [](json& j) { j["objects"][0]["color"] = { 1, 0 }; },
          "scene.json: objects[0].color: must be an array of 3 numbers" },
        { "colour component a string", [](json& j) { j["objects"][0]["color"] = { 1, "x", 0 }; },
          "scene.json: objects[0].color[1]: must be a number" },
        { "motion of three", [](json& j) { j["objects"][0]["motion"] = { 1, 2, 3 }; },
          "scene.json: objects[0].motion: must be an array of 2 numbers" },
        { "rect inverted", [](json& j) { j["objects"][1]["shape"]["max"] = { -1, 2 }; },
          "scene.json: objects[1].shape.max: must be >= min on both axes" },
        { "polygon of two points",
          [](json& j) { j["objects"][2]["shape"]["points"] = json::parse("[[0,0],[1,1]]"); },
          "scene.json: objects[2].shape.points: must have at least 3 points" },
        { "polygon point of one",
          [](json& j) { j["objects"][2]["shape"]["points"][1] = json::parse("[1]"); },
          "scene.json: objects[2].shape.points[1]: must be an array of 2 numbers" },
        { "strip_namespaces a string", [](json& j) { j["strip_namespaces"] = "yes"; },
          "scene.json: strip_namespaces: must be true or false" },
        { "split a number", [](json& j) { j["split"] = 1; },
          "scene.json: split: must be true or false" },
        { "seed negative", [](json& j) { j["seed"] = -1; },
          "scene.json: seed: must be an integer >= 0" },
        { "shutter reversed", [](json& j) { j["shutter"] = { 1, 0 }; },
          "scene.json: shutter: open must be <= close" },
        { "empty name", [](json& j) { j["objects"][0]["name"] = ""; },
          "scene.json: objects[0].name: must not be empty" },
        { "name is a number", [](json& j) { j["objects"][0]["name"] = 4; },
          "scene.json: objects[0].name: must be a string" },
        { "empty object after namespace", [](json& j) { j["objects"][0]["name"] = "ns:"; },
          "scene.json: objects[0].name: 'ns:' has an empty object name after its namespace" },
        { "empty namespace", [](json& j) { j["objects"][0]["name"] = ":obj"; },
          "scene.json: objects[0].name: ':obj' has an empty namespace before ':'" },
        { "shape type missing", [](json& j) { j["objects"][0]["shape"].erase("type"); },
          "scene.json: objects[0].shape.type: missing (required)" },
        { "not an object", [](json& j) { j = json::array(); },
          "scene.json: scene: must be an object" },
    };
    for (const Case& c : cases) {
        json j = minimal();
        c.edit(j);
        bool thrown = false;
        try {
            parse(j);
        } catch (const idmatte::Error& e) {
            thrown = true;
            EXPECT_EQ(std::string(e.what()), c.message) << c.what;
        }
        EXPECT_TRUE(thrown) << c.what << ": did not throw";
    }
}

TEST(Scene, InvalidJsonSaysWhere)
{
    EXPECT_ERROR_WITH(idmatte::parse_scene("{\"width\": 4,", "broken.json"),
                      "broken.json: invalid JSON: ", "parse error");
}

TEST(Scene, AbsurdSizesAreRefusedWithTheLimitToRaise)
{
    json j = minimal();
    j["width"] = 30000;
    j["height"] = 20000;
    j["samples"] = 64;  // 3.84e10 samples
    EXPECT_ERROR_WITH(parse(j),
                      "scene.json: samples: width*height*samples = 38400000000 is more than the "
                      "limit 4000000000 (SceneLimits::max_samples_total; pass larger limits to "
                      "raise it)");
    j["width"] = 100000;
    EXPECT_ERROR_WITH(parse(j), "scene.json: width: must be <= 32768 (SceneLimits::max_size");
    j = minimal();
    j["depth"] = 65;
    EXPECT_ERROR_WITH(parse(j), "scene.json: depth: must be <= 64 (SceneLimits::max_depth");
    j = minimal();
    j["filter"] = { { "width", 17 } };
    EXPECT_ERROR_WITH(parse(j), "scene.json: filter.width: must be <=",
                      "SceneLimits::max_filter_width");

    // Raising the limit in the C++ API accepts the same scene.
    j = minimal();
    j["width"] = 30000;
    j["height"] = 20000;
    idmatte::SceneLimits limits;
    limits.max_samples_total = int64_t(1) << 40;
    const Scene s = idmatte::parse_scene(j.dump(), "scene.json", limits);
    EXPECT_EQ(s.width, 30000);
    limits.max_samples_total = 1000;
    EXPECT_ERROR_WITH(idmatte::parse_scene(minimal().dump(), "small.json", limits),
                      "small.json: samples: width*height*samples = 2048 is more than the "
                      "limit 1000");
}

TEST(Scene, LoadFromFile)
{
    const std::string dir = idtest::temp_dir();
    const std::string path = dir + "/scene.json";
    idtest::write_text(path, minimal().dump(2));
    EXPECT_EQ(idmatte::load_scene(path).objects.size(), 3u);
    EXPECT_ERROR_WITH(idmatte::load_scene(dir + "/missing.json"),
                      dir + "/missing.json: cannot open scene file");
    json j = minimal();
    j["objects"][0]["shape"]["radius"] = -2;
    idtest::write_text(path, j.dump());
    EXPECT_ERROR_WITH(idmatte::load_scene(path), path + ": objects[0].shape.radius: must be >= 0");
}

TEST(Scene, ValidateSceneBuiltInCode)
{
    Scene s;
    EXPECT_ERROR_WITH(idmatte::validate_scene(s, "code"), "code: width: must be > 0");
    s.width = s.height = 4;
    idmatte::SceneObject o;
    o.name = "x";
    o.shape.radius = -1;
    s.objects.push_back(o);
    EXPECT_ERROR_WITH(idmatte::validate_scene(s, "code"),
                      "code: objects[0].shape.radius: must be >= 0");
    s.objects[0].shape.radius = 1;
    EXPECT_NO_THROW(idmatte::validate_scene(s, "code"));
}

TEST(Scene, LayerNamesFollowNamespaces)
{
    idmatte::SceneObject o;
    o.name = "bunny1:body";
    o.material = "shaders:fur";
    auto n = idmatte::layer_names(o, true);
    EXPECT_EQ(n.object, "body");
    EXPECT_EQ(n.material, "fur");
    EXPECT_EQ(n.asset, "bunny1");
    n = idmatte::layer_names(o, false);
    EXPECT_EQ(n.object, "bunny1:body");
    EXPECT_EQ(n.material, "shaders:fur");
    EXPECT_EQ(n.asset, "bunny1");  // the asset is the namespace either way
    o.name = "ground";
    o.material = "default";
    n = idmatte::layer_names(o, true);
    EXPECT_EQ(n.object, "ground");
    EXPECT_EQ(n.asset, "default");  // Arnold's convention
    // Nested namespaces: the asset is the outermost, the object the innermost name.
    o.name = "set:tree:leaf";
    n = idmatte::layer_names(o, true);
    EXPECT_EQ(n.asset, "set");
    EXPECT_EQ(n.object, "leaf");
}
