// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The eyedropper: which id is under the cursor, how it edits a list, and the record of a pick
// that every front end prints or returns.
#include <idmatte/error.h>
#include <idmatte/hash.h>
#include <idmatte/pick.h>

#include <OpenImageIO/strutil.h>

#include <nlohmann/json.hpp>

#include <algorithm>

namespace idmatte {

PickMode parse_pick_mode(std::string_view text)
{
    if (text == "add")
        return PickMode::Add;
    if (text == "remove")
        return PickMode::Remove;
    throw Error(ErrorKind::Usage, {},
                "unknown pick mode '" + std::string(text) + "' (expected add or remove)");
}

const char* pick_mode_name(PickMode mode) { return mode == PickMode::Add ? "add" : "remove"; }

int flip_bottom_origin(const OIIO::ROI& display, int y) { return display.yend - 1 - (y - display.ybegin); }

namespace {

// "pick x,y is outside the image: ..." for (x, y) outside both windows, naming the convention.
void check_inside(const RankImage& ranks, int x, int y, int image_y, bool bottom_origin)
{
    const OIIO::ROI& d = ranks.display_window();
    if (d.contains(x, image_y) || ranks.ids(x, image_y))
        return;
    throw Error(ErrorKind::Usage, ranks.context(),
                OIIO::Strutil::fmt::format(
                    "pick {},{} is outside the image: {}x{} (x {}..{}, y {}..{} counted from the {})",
                    x, y, d.width(), d.height(), d.xbegin, d.xend - 1, d.ybegin, d.yend - 1,
                    bottom_origin ? "bottom" : "top"));
}

}  // namespace

Pick pick(const RankImage& ranks, int x, int y, PickMode mode, const Selection& current)
{
    Pick result;
    const uint32_t* ids = ranks.ids(x, y);
    const float* cov = ranks.coverage(x, y);
    if (!ids) {
        // Inside the display window but off the data there is simply no id; outside both the
        // coordinates cannot be meant for this image (often the other y convention, or
        // another resolution's numbers).
        check_inside(ranks, x, y, y, false);
        return result;
    }
    for (int k = 0; k < ranks.depth(); ++k) {
        const bool wanted = mode == PickMode::Add
                                ? (ids[k] != 0 && cov[k] > 0.f && !current.contains(ids[k]))
                                : current.contains(ids[k]);
        if (wanted) {
            result.found = true;
            result.id = ids[k];
            result.coverage = cov[k];
            result.rank = k;
            return result;
        }
    }
    return result;
}

std::vector<std::string> apply_pick(const std::vector<std::string>& entries, const Pick& picked,
                                    PickMode mode, const Manifest& manifest, HashKind hash)
{
    if (!picked.found)
        return entries;
    if (mode == PickMode::Add) {
        std::vector<std::string> out = entries;
        out.push_back(entry_for_id(picked.id, manifest));
        return out;
    }
    std::vector<std::string> out;
    for (const std::string& e : entries) {
        const bool names_it = !has_wildcards(e)
                              && Selection::resolve({ e }, manifest, hash).contains(picked.id);
        if (!names_it)
            out.push_back(e);
    }
    return out;
}

PickRecord pick_record(const RankImage& ranks, const Manifest& manifest, HashKind hash, int x,
                       int y, PickMode mode, const std::vector<std::string>& current,
                       bool bottom_origin, const Selection* resolved)
{
    PickRecord r;
    r.x = x, r.y = y, r.bottom_origin = bottom_origin, r.mode = mode;
    const int image_y = bottom_origin ? flip_bottom_origin(ranks.display_window(), y) : y;
    check_inside(ranks, x, y, image_y, bottom_origin);
    const Selection selected = resolved ? *resolved : Selection::resolve(current, manifest, hash);
    r.pick = pick(ranks, x, image_y, mode, selected);
    r.entries = apply_pick(current, r.pick, mode, manifest, hash);
    const auto name_of = [&](uint32_t id, bool& named, std::string& name) {
        const std::string* found = manifest.find_name(id);
        named = found != nullptr;
        name = found ? *found : std::string();
    };
    if (r.pick.found) {
        name_of(r.pick.id, r.named, r.name);
        r.entry = entry_for_id(r.pick.id, manifest);
    }
    const uint32_t* ids = ranks.ids(x, image_y);
    const float* coverage = ranks.coverage(x, image_y);
    for (int k = 0; ids && k < ranks.depth(); ++k) {
        if (ids[k] == 0 && coverage[k] == 0.f)
            continue;  // an empty rank
        PickRank rank;
        rank.rank = k, rank.id = ids[k], rank.coverage = coverage[k];
        name_of(ids[k], rank.named, rank.name);
        rank.entry = entry_for_id(ids[k], manifest);
        rank.selected = selected.contains(ids[k]);
        r.ranks.push_back(std::move(rank));
    }
    return r;
}

std::string PickRecord::to_json() const
{
    using json = nlohmann::ordered_json;
    const auto or_null = [&](auto value) { return pick.found ? json(value) : json(nullptr); };
    json j;
    j["x"] = x;
    j["y"] = y;
    j["origin"] = bottom_origin ? "bottom" : "top";
    j["mode"] = pick_mode_name(mode);
    j["found"] = pick.found;
    j["id"] = or_null(id_hex(pick.id));
    j["name"] = named ? json(name) : json(nullptr);
    j["coverage"] = or_null(pick.coverage);
    j["rank"] = or_null(pick.rank);
    j["entry"] = or_null(entry);
    j["entries"] = entries;
    j["list"] = format_list(entries);
    json all = json::array();
    for (const PickRank& k : ranks)
        all.push_back({ { "rank", k.rank }, { "id", id_hex(k.id) },
                        { "name", k.named ? json(k.name) : json(nullptr) },
                        { "coverage", k.coverage }, { "entry", k.entry }, { "selected", k.selected } });
    j["ranks"] = std::move(all);
    // Names come from files and need not be UTF-8: invalid bytes become U+FFFD, not an error.
    return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace idmatte
