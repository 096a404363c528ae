// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#include <idmatte/error.h>
#include <idmatte/matte_list.h>
#include <idmatte/scene.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace idmatte {

using nlohmann::json;

const char* shape_type_name(ShapeType type)
{
    switch (type) {
    case ShapeType::Disc: return "disc";
    case ShapeType::Rect: return "rect";
    case ShapeType::Polygon: return "polygon";
    }
    return "?";
}

const char* filter_type_name(FilterType type)
{
    switch (type) {
    case FilterType::Box: return "box";
    case FilterType::Triangle: return "triangle";
    case FilterType::Gaussian: return "gaussian";
    case FilterType::BlackmanHarris: return "blackman-harris";
    case FilterType::Mitchell: return "mitchell";
    }
    return "?";
}

const char* manifest_mode_name(ManifestMode mode)
{
    return mode == ManifestMode::Sidecar ? "sidecar" : "embedded";
}

LayerNames layer_names(const SceneObject& object, bool strip_namespaces)
{
    LayerNames names;
    const std::string& full = object.name;
    const size_t first = full.find(':');
    names.asset = first == std::string::npos ? "default" : full.substr(0, first);
    const size_t last = full.rfind(':');
    names.object = (strip_namespaces && last != std::string::npos) ? full.substr(last + 1) : full;
    const size_t mlast = object.material.rfind(':');
    names.material = (strip_namespaces && mlast != std::string::npos)
                         ? object.material.substr(mlast + 1)
                         : object.material;
    return names;
}

namespace {

    // Reads one JSON object, remembering the key path for messages and which keys were used,
    // so that a misspelt key is reported instead of silently taking its default.
    class ObjectReader {
    public:
        ObjectReader(const json& value, std::string path, std::string_view context)
            : m_value(value), m_path(std::move(path)), m_context(context)
        {
            if (!m_value.is_object())
                fail(m_path, "must be an object");
        }

        [[noreturn]] void fail(const std::string& path, const std::string& message) const
        {
            throw Error(ErrorKind::Usage, m_context, (path.empty() ? std::string("scene") : path) + ": " + message);
        }

        std::string key_path(const std::string& key) const
        {
            return m_path.empty() ? key : m_path + "." + key;
        }

        const json* find(const std::string& key)
        {
            m_known.push_back(key);
            auto it = m_value.find(key);
            return it == m_value.end() ? nullptr : &*it;
        }

        const json& require(const std::string& key)
        {
            const json* v = find(key);
            if (!v)
                fail(key_path(key), "missing (required)");
            return *v;
        }

        double number(const json& v, const std::string& path) const
        {
            if (!v.is_number())
                fail(path, "must be a number");
            const double d = v.get<double>();
            if (!std::isfinite(d))
                fail(path, "must be finite");
            return d;
        }

        int64_t integer(const json& v, const std::string& path) const
        {
            if (!v.is_number_integer())
                fail(path, "must be an integer");
            if (v.is_number_unsigned()
                && v.get<uint64_t>() > uint64_t(std::numeric_limits<int64_t>::max()))
                fail(path, "is too large");
            return v.get<int64_t>();
        }

        void get(const std::string& key, double& out)
        {
            if (const json* v = find(key))
                out = number(*v, key_path(key));
        }

        void get(const std::string& key, bool& out)
        {
            if (const json* v = find(key)) {
                if (!v->is_boolean())
                    fail(key_path(key), "must be true or false");
                out = v->get<bool>();
            }
        }

        void get(const std::string& key, std::string& out)
        {
            if (const json* v = find(key)) {
                if (!v->is_string())
                    fail(key_path(key), "must be a string");
                out = v->get<std::string>();
            }
        }

        // An int in [lo, hi]; `limit_hint` says where a larger maximum comes from.
        void get_int(const std::string& key, int& out, int64_t lo, int64_t hi,
                     const char* limit_hint = nullptr)
        {
            if (const json* v = find(key))
                out = int(checked_int(*v, key_path(key), lo, hi, limit_hint));
        }

        int64_t checked_int(const json& v, const std::string& path, int64_t lo, int64_t hi,
                            const char* limit_hint) const
        {
            const int64_t i = integer(v, path);
            if (i < lo)
                fail(path, lo == 1 ? std::string("must be > 0")
                                   : "must be >= " + std::to_string(lo));
            if (i > hi)
                fail(path, "must be <= " + std::to_string(hi)
                               + (limit_hint ? std::string(" (") + limit_hint + ")" : ""));
            return i;
        }

        template<size_t N>
        void get(const std::string& key, std::array<double, N>& out)
        {
            if (const json* v = find(key))
                out = vec<N>(*v, key_path(key));
        }

        template<size_t N> std::array<double, N> vec(const json& v, const std::string& path) const
        {
            if (!v.is_array() || v.size() != N)
                fail(path, "must be an array of " + std::to_string(N) + " numbers");
            std::array<double, N> out {};
            for (size_t i = 0; i < N; ++i)
                out[i] = number(v[i], path + "[" + std::to_string(i) + "]");
            return out;
        }

        // Every key present must have been asked for.
        void finish() const
        {
            for (auto it = m_value.begin(); it != m_value.end(); ++it) {
                bool known = false;
                for (const auto& k : m_known)
                    known = known || k == it.key();
                if (!known)
                    fail(key_path(it.key()), "unknown key");
            }
        }

        const std::string& path() const { return m_path; }

    private:
        const json& m_value;
        std::string m_path;
        std::string_view m_context;
        std::vector<std::string> m_known;
    };

    Shape parse_shape(const json& value, const std::string& path, std::string_view context,
                      const SceneLimits& limits)
    {
        ObjectReader r(value, path, context);
        std::string type;
        const json& t = r.require("type");
        if (!t.is_string())
            r.fail(r.key_path("type"), "must be a string");
        type = t.get<std::string>();
        Shape shape;
        if (type == "disc") {
            shape.type = ShapeType::Disc;
            shape.center = r.vec<2>(r.require("center"), r.key_path("center"));
            shape.radius = r.number(r.require("radius"), r.key_path("radius"));
        } else if (type == "rect") {
            shape.type = ShapeType::Rect;
            shape.min = r.vec<2>(r.require("min"), r.key_path("min"));
            shape.max = r.vec<2>(r.require("max"), r.key_path("max"));
        } else if (type == "polygon") {
            shape.type = ShapeType::Polygon;
            const json& pts = r.require("points");
            const std::string ppath = r.key_path("points");
            if (!pts.is_array())
                r.fail(ppath, "must be an array of [x, y] points");
            if (int64_t(pts.size()) > limits.max_polygon_points)
                r.fail(ppath, "has " + std::to_string(pts.size()) + " points, more than the limit "
                                  + std::to_string(limits.max_polygon_points)
                                  + " (SceneLimits::max_polygon_points)");
            for (size_t i = 0; i < pts.size(); ++i)
                shape.points.push_back(r.vec<2>(pts[i], ppath + "[" + std::to_string(i) + "]"));
        } else {
            r.fail(r.key_path("type"),
                   "unknown shape '" + type + "' (expected disc, rect or polygon)");
        }
        r.finish();
        return shape;
    }

    SceneObject parse_object(const json& value, const std::string& path,
                             std::string_view context, const SceneLimits& limits)
    {
        ObjectReader r(value, path, context);
        SceneObject obj;
        const json& name = r.require("name");
        if (!name.is_string())
            r.fail(r.key_path("name"), "must be a string");
        obj.name = name.get<std::string>();
        r.get("material", obj.material);
        r.get("z", obj.z);
        r.get("color", obj.color);
        r.get("opacity", obj.opacity);
        r.get("motion", obj.motion);
        r.get("defocus", obj.defocus);
        r.get("holdout", obj.holdout);
        obj.shape = parse_shape(r.require("shape"), r.key_path("shape"), context, limits);
        r.finish();
        return obj;
    }

    FilterSpec parse_filter(const json& value, const std::string& path, std::string_view context)
    {
        ObjectReader r(value, path, context);
        FilterSpec spec;
        std::string type = filter_type_name(spec.type);
        r.get("type", type);
        if (type == "box")
            spec.type = FilterType::Box;
        else if (type == "triangle")
            spec.type = FilterType::Triangle;
        else if (type == "gaussian")
            spec.type = FilterType::Gaussian;
        else if (type == "blackman-harris")
            spec.type = FilterType::BlackmanHarris;
        else if (type == "mitchell")
            spec.type = FilterType::Mitchell;
        else
            r.fail(r.key_path("type"), "unknown filter '" + type
                                           + "' (expected box, triangle, gaussian, "
                                             "blackman-harris or mitchell)");
        r.get("width", spec.width);
        r.finish();
        return spec;
    }

    std::string index_path(const char* key, size_t i)
    {
        return std::string(key) + "[" + std::to_string(i) + "]";
    }

    [[noreturn]] void fail(std::string_view context, const std::string& path,
                           const std::string& message)
    {
        throw Error(ErrorKind::Usage, context, path + ": " + message);
    }

    // `value` <= `limit`, else an error that names the SceneLimits field to raise.
    void check_limit(std::string_view context, const char* path, int64_t value, int64_t limit,
                     const char* field)
    {
        if (value > limit)
            fail(context, path, "must be <= " + std::to_string(limit) + " (SceneLimits::" + field
                                    + "; pass larger limits to raise it)");
    }

    // The scene-wide settings: version, size, sampling, depth, filter, shutter.
    void validate_settings(const Scene& scene, std::string_view context, const SceneLimits& limits)
    {
        if (scene.version != 1)
            fail(context, "version", "unsupported version " + std::to_string(scene.version)
                                         + " (this build reads version 1)");
        for (auto [key, value] : { std::pair<const char*, int>("width", scene.width),
                                   std::pair<const char*, int>("height", scene.height) }) {
            if (value <= 0)
                fail(context, key, "must be > 0");
            check_limit(context, key, value, limits.max_size, "max_size");
        }
        if (scene.samples <= 0)
            fail(context, "samples", "must be > 0");
        check_limit(context, "samples", scene.samples, limits.max_samples, "max_samples");
        const int64_t total = int64_t(scene.width) * scene.height * scene.samples;
        if (total > limits.max_samples_total)
            fail(context, "samples",
                 "width*height*samples = " + std::to_string(total) + " is more than the limit "
                     + std::to_string(limits.max_samples_total)
                     + " (SceneLimits::max_samples_total; pass larger limits to raise it)");
        if (scene.depth < 1)
            fail(context, "depth", "must be >= 1");
        check_limit(context, "depth", scene.depth, limits.max_depth, "max_depth");
        if (!(scene.filter.width > 0.0) || !std::isfinite(scene.filter.width))
            fail(context, "filter.width", "must be > 0");
        if (scene.filter.width > limits.max_filter_width)
            fail(context, "filter.width",
                 "must be <= " + std::to_string(limits.max_filter_width)
                     + " (SceneLimits::max_filter_width; pass larger limits to raise it)");
        if (!std::isfinite(scene.shutter[0]) || !std::isfinite(scene.shutter[1]))
            fail(context, "shutter", "must be finite");
        if (scene.shutter[0] > scene.shutter[1])
            fail(context, "shutter", "open must be <= close");
        if (int64_t(scene.objects.size()) > limits.max_objects)
            fail(context, "objects",
                 "has " + std::to_string(scene.objects.size()) + " objects, more than the limit "
                     + std::to_string(limits.max_objects)
                     + " (SceneLimits::max_objects; pass larger limits to raise it)");
    }

    void validate_shape(const Shape& s, const std::string& sp, std::string_view context,
                        const SceneLimits& limits)
    {
        switch (s.type) {
        case ShapeType::Disc:
            if (!std::isfinite(s.center[0]) || !std::isfinite(s.center[1]))
                fail(context, sp + ".center", "must be finite");
            if (!(s.radius >= 0.0) || !std::isfinite(s.radius))
                fail(context, sp + ".radius", "must be >= 0");
            break;
        case ShapeType::Rect:
            for (int a = 0; a < 2; ++a)
                if (!std::isfinite(s.min[a]) || !std::isfinite(s.max[a]))
                    fail(context, sp, "min and max must be finite");
            if (s.max[0] < s.min[0] || s.max[1] < s.min[1])
                fail(context, sp + ".max", "must be >= min on both axes");
            break;
        case ShapeType::Polygon:
            if (s.points.size() < 3)
                fail(context, sp + ".points", "must have at least 3 points");
            if (int64_t(s.points.size()) > limits.max_polygon_points)
                fail(context, sp + ".points",
                     "has more points than the limit " + std::to_string(limits.max_polygon_points)
                         + " (SceneLimits::max_polygon_points)");
            for (const auto& pt : s.points)
                if (!std::isfinite(pt[0]) || !std::isfinite(pt[1]))
                    fail(context, sp + ".points", "must be finite");
            break;
        }
    }

    void validate_object(const Scene& scene, size_t i, std::string_view context,
                         const SceneLimits& limits)
    {
        const SceneObject& o = scene.objects[i];
        const std::string p = index_path("objects", i);
        if (o.name.empty())
            fail(context, p + ".name", "must not be empty");
        if (o.material.empty())
            fail(context, p + ".material", "must not be empty");
        const LayerNames names = layer_names(o, scene.strip_namespaces);
        if (names.object.empty())
            fail(context, p + ".name",
                 "'" + o.name + "' has an empty object name after its namespace");
        if (names.asset.empty())
            fail(context, p + ".name", "'" + o.name + "' has an empty namespace before ':'");
        if (names.material.empty())
            fail(context, p + ".material",
                 "'" + o.material + "' has an empty material name after its namespace");
        auto finite = [&](const char* key, double v) {
            if (!std::isfinite(v))
                fail(context, p + "." + key, "must be finite");
        };
        finite("z", o.z);
        for (double c : o.color)
            finite("color", c);
        finite("motion", o.motion[0]);
        finite("motion", o.motion[1]);
        if (!(o.opacity >= 0.0 && o.opacity <= 1.0))
            fail(context, p + ".opacity", "must be in [0, 1]");
        if (!(o.defocus >= 0.0) || !std::isfinite(o.defocus))
            fail(context, p + ".defocus", "must be >= 0");
        validate_shape(o.shape, p + ".shape", context, limits);
    }

}  // namespace

void validate_scene(const Scene& scene, std::string_view context, const SceneLimits& limits)
{
    validate_settings(scene, context, limits);
    for (size_t i = 0; i < scene.objects.size(); ++i)
        validate_object(scene, i, context, limits);
}

Scene parse_scene(std::string_view json_text, std::string_view context, const SceneLimits& limits)
{
    json doc;
    try {
        doc = json::parse(json_text.begin(), json_text.end());
    } catch (const json::exception& e) {
        // parse_error, and out_of_range 406 for a number too large for a double ("1e400").
        // nlohmann's message starts with "[json.exception.parse_error.101] parse error at ...":
        // keep the part a user can act on.
        std::string what = e.what();
        const size_t at = what.find("] ");
        throw Error(ErrorKind::Usage, context,
                    "invalid JSON: " + (at == std::string::npos ? what : what.substr(at + 2)));
    }
    ObjectReader r(doc, "", context);
    Scene scene;

    // The version first: a future file must be refused for its version, not for a new key.
    r.get_int("version", scene.version, std::numeric_limits<int>::min(),
              std::numeric_limits<int>::max());
    if (scene.version != 1)
        r.fail("version", "unsupported version " + std::to_string(scene.version)
                              + " (this build reads version 1)");

    scene.width = int(r.checked_int(r.require("width"), "width", 1, limits.max_size,
                                    "SceneLimits::max_size; pass larger limits to raise it"));
    scene.height = int(r.checked_int(r.require("height"), "height", 1, limits.max_size,
                                     "SceneLimits::max_size; pass larger limits to raise it"));
    r.get_int("samples", scene.samples, 1, limits.max_samples,
              "SceneLimits::max_samples; pass larger limits to raise it");
    if (const json* v = r.find("seed")) {
        if (!v->is_number_integer() || (!v->is_number_unsigned() && v->get<int64_t>() < 0))
            r.fail("seed", "must be an integer >= 0");
        scene.seed = v->get<uint64_t>();
    }
    if (const json* v = r.find("filter"))
        scene.filter = parse_filter(*v, "filter", context);
    r.get_int("depth", scene.depth, 1, limits.max_depth,
              "SceneLimits::max_depth; pass larger limits to raise it");
    r.get("shutter", scene.shutter);
    r.get("strip_namespaces", scene.strip_namespaces);
    std::string hash = "murmur3";
    r.get("hash", hash);
    if (hash == "murmur3")
        scene.hash = HashKind::Murmur3;
    else if (hash == "djb2")
        scene.hash = HashKind::DJB2;
    else
        r.fail("hash", "unknown hash '" + hash + "' (expected murmur3 or djb2)");
    std::string manifest = "embedded";
    r.get("manifest", manifest);
    if (manifest == "embedded")
        scene.manifest = ManifestMode::Embedded;
    else if (manifest == "sidecar")
        scene.manifest = ManifestMode::Sidecar;
    else
        r.fail("manifest",
               "unknown manifest mode '" + manifest + "' (expected embedded or sidecar)");
    r.get("split", scene.split);

    const json& objects = r.require("objects");
    if (!objects.is_array())
        r.fail("objects", "must be an array");
    if (int64_t(objects.size()) > limits.max_objects)
        r.fail("objects", "has " + std::to_string(objects.size()) + " objects, more than the limit "
                              + std::to_string(limits.max_objects)
                              + " (SceneLimits::max_objects; pass larger limits to raise it)");
    scene.objects.reserve(objects.size());
    for (size_t i = 0; i < objects.size(); ++i)
        scene.objects.push_back(
            parse_object(objects[i], index_path("objects", i), context, limits));
    r.finish();

    // The checks that span keys (width*height*samples, names, shape ranges) live in one place.
    validate_scene(scene, context, limits);
    return scene;
}

Scene load_scene(const std::string& path, const SceneLimits& limits)
{
    std::ifstream in(path, std::ios::binary);
    if (!in)
        throw Error(ErrorKind::Input, path, "cannot open scene file");
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad())
        throw Error(ErrorKind::Input, path, "cannot read scene file");
    return parse_scene(text.str(), path, limits);
}

void set_holdouts(Scene& scene, std::string_view list, std::string_view context)
{
    for (const std::string& entry : parse_list(list)) {
        uint32_t raw = 0;
        if (parse_raw_id_entry(entry, raw))
            throw Error(ErrorKind::Usage, context,
                        "holdout entry '" + entry + "': objects are held out by name, not by id");
        const Pattern pattern(entry);
        bool matched = false;
        for (SceneObject& object : scene.objects)
            if (pattern.matches(object.name)) {
                object.holdout = true;
                matched = true;
            }
        if (!matched)
            throw Error(ErrorKind::Usage, context,
                        "holdout entry '" + entry + "' matches no object of the scene");
    }
}

}  // namespace idmatte
