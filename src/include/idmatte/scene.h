// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file scene.h
/// The 2D test scenes the reference sampler renders (Scene JSON version 1, INTERFACE.md).
///
/// Shared rules:
/// - Coordinates are pixels, origin top-left, pixel centres at +0.5. Smaller `z` is nearer; at
///   equal `z` the object later in the list is nearer.
/// - Parsing is strict: an unknown key, a value of the wrong type or out of range is an
///   idmatte::Error whose message names the source and the key path, e.g.
///   `scene.json: objects[2].shape.radius: must be >= 0`. A missing optional key takes the
///   default written next to its member below.
/// - A scene is refused when it would cost more than SceneLimits allows (so a typo such as
///   `"samples": 6400000` fails fast instead of eating the machine); pass larger limits to
///   raise them.
/// - A Scene is plain data: build one in C++ and call validate_scene() before rendering it.

#include <idmatte/hash.h>

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

enum class ShapeType { Disc, Rect, Polygon };
/// "disc", "rect", "polygon".
const char* shape_type_name(ShapeType type);

/// A shape in pixel coordinates. Only the members of its type are used.
/// Insideness is half-open so that shapes sharing an edge tile the plane exactly:
/// disc |p - center| < radius; rect min <= p < max per axis; polygon by the nonzero winding
/// rule (a region wound twice is still inside once, as SVG's default fill rule).
struct Shape {
    ShapeType type = ShapeType::Disc;
    std::array<double, 2> center { 0.0, 0.0 };  ///< disc
    double radius = 0.0;                        ///< disc, >= 0
    std::array<double, 2> min { 0.0, 0.0 };     ///< rect, min <= max
    std::array<double, 2> max { 0.0, 0.0 };     ///< rect
    std::vector<std::array<double, 2>> points;  ///< polygon, >= 3 points
};

struct SceneObject {
    std::string name;                            ///< required; "ns:obj" has namespace "ns"
    std::string material = "default";
    double z = 0.0;
    std::array<double, 3> color { 1.0, 1.0, 1.0 };
    double opacity = 1.0;                        ///< in [0, 1]
    std::array<double, 2> motion { 0.0, 0.0 };  ///< displacement over one frame, pixels
    double defocus = 0.0;                        ///< blur radius in pixels, >= 0
    /// A holdout occludes what lies behind it as its opacity says, but what it hides (and its
    /// own weight) counts for the null id, and it is transparent black in the beauty. Sample
    /// positions and times do not depend on it, so renders split by holdouts sum to the full
    /// render (merge_layers' `plus`).
    bool holdout = false;
    Shape shape;
};

enum class FilterType { Box, Triangle, Gaussian, BlackmanHarris, Mitchell };
/// "box", "triangle", "gaussian", "blackman-harris", "mitchell".
const char* filter_type_name(FilterType type);

struct FilterSpec {
    FilterType type = FilterType::Gaussian;
    double width = 2.0;  ///< pixels, > 0; the filter reaches width/2 from a sample
};

enum class ManifestMode {
    Embedded,  ///< `cryptomatte/<key>/manifest` inline in the header
    Sidecar,   ///< `cryptomatte/<key>/manif_file`: a JSON file next to the EXR
};
/// "embedded", "sidecar".
const char* manifest_mode_name(ManifestMode mode);

struct Scene {
    int version = 1;
    int width = 0;   ///< required, > 0
    int height = 0;  ///< required, > 0
    int samples = 64;  ///< per pixel, > 0
    uint64_t seed = 0;
    FilterSpec filter;
    int depth = 6;  ///< ranks per layer, >= 1
    std::array<double, 2> shutter { 0.0, 1.0 };  ///< open <= close
    bool strip_namespaces = true;
    HashKind hash = HashKind::Murmur3;
    ManifestMode manifest = ManifestMode::Embedded;
    bool split = false;  ///< one EXR per layer instead of one multi-layer EXR
    std::vector<SceneObject> objects;  ///< required (may be empty)
};

/// What a scene may cost. The defaults allow a 4K frame at 256 samples per pixel.
struct SceneLimits {
    int max_size = 32768;                      ///< width and height each
    int64_t max_samples_total = 4'000'000'000;  ///< width * height * samples
    int max_samples = 65536;                   ///< per pixel
    int max_depth = 64;                        ///< ranks per layer
    double max_filter_width = 16.0;            ///< pixels
    int64_t max_objects = 1'000'000;
    int64_t max_polygon_points = 1'000'000;    ///< per polygon
};

/// Parse Scene JSON version 1. `context` names the source in error messages (a file name).
Scene parse_scene(std::string_view json_text, std::string_view context,
                  const SceneLimits& limits = {});

/// Read and parse a scene file; errors name `path`.
Scene load_scene(const std::string& path, const SceneLimits& limits = {});

/// Check a Scene built in code by the same rules parse_scene applies to JSON.
void validate_scene(const Scene& scene, std::string_view context, const SceneLimits& limits = {});

/// Make every object whose name matches an entry of `list` (matte-list grammar, matte_list.h:
/// wildcards or literal names, matched against SceneObject::name) a holdout. An entry that
/// matches no object, or a raw id entry, is a Usage error naming `context` and the entry: a
/// typo must not render the full scene as if it were a split.
void set_holdouts(Scene& scene, std::string_view list, std::string_view context);

/// The names an object contributes to the three layers, as the sampler writes them.
/// With namespaces, "ns:obj" -> asset "ns" (text before the first ':'), object "obj" (text
/// after the last ':', when strip_namespaces); no namespace -> asset "default" (Arnold's
/// convention). The material's namespace is stripped the same way.
struct LayerNames {
    std::string object;
    std::string material;
    std::string asset;
};
LayerNames layer_names(const SceneObject& object, bool strip_namespaces);

}  // namespace idmatte
