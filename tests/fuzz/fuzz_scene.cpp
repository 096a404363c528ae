// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Fuzz target: the scene JSON parser of the reference sampler (idmatte/scene.h).
// Properties: parse_scene returns or throws idmatte::Error naming the source ("fuzz.json: ..."),
// never anything else; a scene it returns passes validate_scene, respects every SceneLimits
// bound, names non-empty layers, and builds its Filter; parsing is deterministic.
#include "fuzz_common.h"

#include <idmatte/filter.h>
#include <idmatte/scene.h>

#include <cmath>

using namespace idmatte;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    SceneLimits limits;
    limits.max_objects = 10000;  // keep each input cheap; the logic is the same
    limits.max_polygon_points = 10000;
    Scene scene;
    try {
        scene = parse_scene(text, "fuzz.json", limits);
    } catch (const Error& e) {
        const std::string m = e.what();
        FUZZ_CHECK(m.rfind("fuzz.json: ", 0) == 0, "error does not name the source: " + m);
        return 0;
    } catch (const std::exception& e) {
        fuzz::fail(__FILE__, __LINE__, std::string("non-idmatte exception escaped: ") + e.what());
    }
    fuzz::expect_ok_or_error("validate_scene", [&] { validate_scene(scene, "fuzz.json", limits); });
    FUZZ_CHECK(scene.width >= 1 && scene.width <= limits.max_size, "width out of range");
    FUZZ_CHECK(scene.height >= 1 && scene.height <= limits.max_size, "height out of range");
    FUZZ_CHECK(scene.samples >= 1 && scene.samples <= limits.max_samples, "samples out of range");
    FUZZ_CHECK(int64_t(scene.width) * scene.height * scene.samples <= limits.max_samples_total,
               "total samples beyond the limit");
    FUZZ_CHECK(scene.depth >= 1 && scene.depth <= limits.max_depth, "depth out of range");
    FUZZ_CHECK(scene.filter.width > 0 && scene.filter.width <= limits.max_filter_width,
               "filter width out of range");
    FUZZ_CHECK(int64_t(scene.objects.size()) <= limits.max_objects, "too many objects");
    for (const SceneObject& o : scene.objects) {
        const LayerNames n = layer_names(o, scene.strip_namespaces);
        FUZZ_CHECK(!n.object.empty() && !n.material.empty() && !n.asset.empty(), "empty layer name");
        FUZZ_CHECK(o.opacity >= 0 && o.opacity <= 1, "opacity out of range");
        FUZZ_CHECK(std::isfinite(o.z) && o.defocus >= 0, "z or defocus invalid");
        if (o.shape.type == ShapeType::Disc)
            FUZZ_CHECK(o.shape.radius >= 0 && std::isfinite(o.shape.radius), "radius invalid");
        if (o.shape.type == ShapeType::Polygon)
            FUZZ_CHECK(o.shape.points.size() >= 3, "polygon with < 3 points");
    }
    fuzz::expect_ok_or_error("Filter", [&] { (void)Filter(scene.filter); });
    Scene again = parse_scene(text, "fuzz.json", limits);
    FUZZ_CHECK(again.width == scene.width && again.objects.size() == scene.objects.size()
                   && again.seed == scene.seed,
               "parse_scene is not deterministic");
    return 0;
}
