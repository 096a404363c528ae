// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The transform schema: JSON transform objects checked (check_transform) and turned into
// OpenColorIO transforms (make_transform).
#include <idmatte/error.h>
#include <idmatte/nodes/color.h>

#include "transform_pvt.h"

#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <vector>

namespace idmatte::nodes {

namespace {

struct TransformKind {
    const char* type;
    std::vector<const char*> numbers3;  // [r, g, b] arrays
    std::vector<const char*> numbers;   // plain numbers
    std::vector<const char*> strings;
    std::vector<const char*> required;
};

const std::vector<TransformKind>& kinds()
{
    static const std::vector<TransformKind> k = {
        { "cdl", { "slope", "offset", "power" }, { "sat" }, {}, {} },
        { "exposure_contrast", {}, { "exposure", "contrast", "pivot" }, {}, {} },
        { "colorspace", {}, {}, { "src", "dst" }, { "dst" } },
        { "look", {}, {}, { "name", "src", "dst" }, { "name" } },
        { "display", {}, {}, { "src", "display", "view" }, { "display" } },
    };
    return k;
}

bool listed(const std::vector<const char*>& names, const std::string& key)
{
    for (const char* n : names)
        if (key == n)
            return true;
    return false;
}

double number(const Value& t, const char* key, double fallback)
{
    return t.contains(key) ? t[key].get<double>() : fallback;
}

void triple(const Value& t, const char* key, double fallback, double out[3])
{
    for (int i = 0; i < 3; ++i)
        out[i] = t.contains(key) ? t[key][size_t(i)].get<double>() : fallback;
}

std::string text(const Value& t, const char* key, const char* fallback)
{
    return t.contains(key) ? t[key].get<std::string>() : std::string(fallback);
}

// OCIO's own error for a display or view the config lacks names neither ("empty view name"):
// say what was asked for and what the config offers instead.
void check_display_view(const OCIO::ConstConfigRcPtr& config, const std::string& display,
                        const std::string& view)
{
    std::vector<std::string> displays;
    for (int i = 0; i < config->getNumDisplays(); ++i)
        displays.emplace_back(config->getDisplay(i));
    if (std::find(displays.begin(), displays.end(), display) == displays.end())
        throw Error(ErrorKind::Usage, "OCIO",
                    "no display '" + display + "' in the config (displays: "
                        + OIIO::Strutil::join(displays, ", ") + ")");
    std::vector<std::string> views;
    for (int i = 0; i < config->getNumViews(display.c_str()); ++i)
        views.emplace_back(config->getView(display.c_str(), i));
    if (!view.empty() && std::find(views.begin(), views.end(), view) == views.end())
        throw Error(ErrorKind::Usage, "OCIO",
                    "no view '" + view + "' for display '" + display + "' (views: "
                        + OIIO::Strutil::join(views, ", ") + ")");
}

}  // namespace

OCIO::ConstTransformRcPtr make_transform(const Value& t, const OCIO::ConstConfigRcPtr& config)
{
    const std::string type = t["type"].get<std::string>();
    if (type == "cdl") {
        OCIO::CDLTransformRcPtr cdl = OCIO::CDLTransform::Create();
        double v[3];
        triple(t, "slope", 1.0, v);
        cdl->setSlope(v);
        triple(t, "offset", 0.0, v);
        cdl->setOffset(v);
        triple(t, "power", 1.0, v);
        cdl->setPower(v);
        cdl->setSat(number(t, "sat", 1.0));
        return cdl;
    }
    if (type == "exposure_contrast") {
        OCIO::ExposureContrastTransformRcPtr ec = OCIO::ExposureContrastTransform::Create();
        ec->setStyle(OCIO::EXPOSURE_CONTRAST_LINEAR);
        ec->setExposure(number(t, "exposure", 0.0));
        ec->setContrast(number(t, "contrast", 1.0));
        ec->setPivot(number(t, "pivot", 0.18));
        return ec;
    }
    if (type == "colorspace") {
        OCIO::ColorSpaceTransformRcPtr cs = OCIO::ColorSpaceTransform::Create();
        cs->setSrc(text(t, "src", OCIO::ROLE_SCENE_LINEAR).c_str());
        cs->setDst(text(t, "dst", "").c_str());
        return cs;
    }
    if (type == "look") {
        OCIO::LookTransformRcPtr look = OCIO::LookTransform::Create();
        look->setSrc(text(t, "src", OCIO::ROLE_SCENE_LINEAR).c_str());
        look->setDst(text(t, "dst", OCIO::ROLE_SCENE_LINEAR).c_str());
        look->setLooks(text(t, "name", "").c_str());
        return look;
    }
    // display
    OCIO::DisplayViewTransformRcPtr dv = OCIO::DisplayViewTransform::Create();
    const std::string display = text(t, "display", "");
    std::string view = text(t, "view", "");
    check_display_view(config, display, view);
    if (view.empty())
        view = config->getDefaultView(display.c_str());
    dv->setSrc(text(t, "src", OCIO::ROLE_SCENE_LINEAR).c_str());
    dv->setDisplay(display.c_str());
    dv->setView(view.c_str());
    return dv;
}

void check_transform(const Value& t, std::string_view context)
{
    const std::string ctx(context);
    if (!t.is_object())
        throw Error(ErrorKind::Usage, ctx, std::string("a transform must be an object, got ") + value_type_name(t));
    if (!t.contains("type") || !t["type"].is_string())
        throw Error(ErrorKind::Usage, ctx, "a transform needs a \"type\" (cdl, exposure_contrast, colorspace, "
                         "look or display)");
    const std::string type = t["type"].get<std::string>();
    const TransformKind* kind = nullptr;
    for (const TransformKind& k : kinds())
        if (type == k.type)
            kind = &k;
    if (!kind)
        throw Error(ErrorKind::Usage, ctx, "unknown transform type '" + type
                             + "' (expected cdl, exposure_contrast, colorspace, look or display)");
    for (auto it = t.begin(); it != t.end(); ++it) {
        const std::string& key = it.key();
        const Value& v = it.value();
        if (key == "type")
            continue;
        if (listed(kind->numbers3, key)) {
            if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number()
                || !v[2].is_number())
                throw Error(ErrorKind::Usage, ctx, type + "." + key + ": expected 3 numbers, got " + v.dump());
        } else if (listed(kind->numbers, key)) {
            if (!v.is_number())
                throw Error(ErrorKind::Usage, ctx, type + "." + key + ": expected a number, got " + v.dump());
        } else if (listed(kind->strings, key)) {
            if (!v.is_string())
                throw Error(ErrorKind::Usage, ctx, type + "." + key + ": expected a string, got " + v.dump());
        } else {
            throw Error(ErrorKind::Usage, ctx, "unknown key '" + key + "' in a " + type + " transform");
        }
    }
    for (const char* r : kind->required)
        if (!t.contains(r) || t[r].get<std::string>().empty())
            throw Error(ErrorKind::Usage, ctx, std::string("a ") + type + " transform needs \"" + r + "\"");
}

}  // namespace idmatte::nodes
