// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file pick.h
/// The eyedropper (FORMAT.md "Picking"): which id is under the cursor, how it edits a list, and
/// the one record of a pick that every front end shows (the CLI's --pick, Python's Layer.pick
/// and Keyer.pick, the nodes, the viewer's hover). Coordinates are OIIO's (y counts down from
/// the top of the display window) unless a call says it flips them from Nuke's (y up from the
/// bottom). Errors are idmatte::Error naming the layer.

#include <idmatte/hash.h>
#include <idmatte/manifest.h>
#include <idmatte/matte_list.h>
#include <idmatte/rank_image.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

enum class PickMode { Add, Remove };
/// "add" / "remove"; throws Error otherwise.
PickMode parse_pick_mode(std::string_view text);
/// "add" / "remove".
const char* pick_mode_name(PickMode mode);

struct Pick {
    bool found = false;  ///< false: nothing to add or remove at that pixel
    uint32_t id = 0;
    float coverage = 0.f;
    int rank = -1;
};

/// The rank walk. Add: the highest-ranked id at (x, y) that is not 0, has coverage > 0 and is
/// not in `current` (so repeated picks on an edge walk down the ranks). Remove: the
/// highest-ranked id there that is in `current`. Off the data window inside the display window
/// nothing is found; outside both, throws Error naming the image's size.
Pick pick(const RankImage& ranks, int x, int y, PickMode mode, const Selection& current = {});

/// Edit list entries by a pick: Add appends the id's entry; Remove drops every entry that
/// selects exactly that id by name or raw id. Wildcard entries are kept (they name no single id).
std::vector<std::string> apply_pick(const std::vector<std::string>& entries, const Pick& picked,
                                    PickMode mode, const Manifest& manifest,
                                    HashKind hash = HashKind::Murmur3);

/// The y of OIIO's convention for a y counted up from the bottom of `display` (Nuke's).
int flip_bottom_origin(const OIIO::ROI& display, int y);

/// One rank of the picked pixel, as a hover shows it.
struct PickRank {
    int rank = 0;
    uint32_t id = 0;
    float coverage = 0.f;
    bool named = false;   ///< the manifest names the id
    std::string name;     ///< its manifest name ("" when not named)
    std::string entry;    ///< the entry the id is picked as (entry_for_id)
    bool selected = false;  ///< the current list selects it
};

/// Everything about one pick, assembled once for every front end.
struct PickRecord {
    int x = 0, y = 0;            ///< as the caller gave them
    bool bottom_origin = false;  ///< y counted up from the bottom (flipped before picking)
    PickMode mode = PickMode::Add;
    Pick pick;                   ///< what the rank walk found
    bool named = false;          ///< the manifest names pick.id
    std::string name;            ///< its name ("" when not named or nothing found)
    std::string entry;           ///< its entry ("" when nothing found)
    std::vector<std::string> entries;  ///< the current list edited by the pick
    std::vector<PickRank> ranks;  ///< the pixel's ranks that hold an id or coverage, top first

    /// {"x", "y", "origin": "top"|"bottom", "mode", "found", "id" ("%08x"), "name", "coverage",
    /// "rank", "entry" (each null when nothing is found, "name" also when not named),
    /// "entries", "list" (the entries as list text), "ranks": [{"rank", "id", "name", "coverage",
    /// "entry", "selected"}]}, on one line.
    std::string to_json() const;
};

/// The eyedropper at (x, y) of decoded `ranks` named by `manifest` (ids hashed with `hash`): y
/// flipped first when `bottom_origin`; `current` (list entries) resolved; the rank walk (pick);
/// the list edited (apply_pick); every rank of the pixel named. `selected`, when given, is what
/// the current list selects, resolved already (a caller holding a Selection without entries).
/// Outside both windows throws Error naming the image's size and the y convention used.
PickRecord pick_record(const RankImage& ranks, const Manifest& manifest, HashKind hash, int x,
                       int y, PickMode mode, const std::vector<std::string>& current,
                       bool bottom_origin = false, const Selection* selected = nullptr);

}  // namespace idmatte
