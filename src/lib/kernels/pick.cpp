// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The eyedropper: which id is under the cursor, and how it edits a list.
#include <idmatte/error.h>
#include <idmatte/matte.h>

#include <OpenImageIO/strutil.h>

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

Pick pick(const RankImage& ranks, int x, int y, PickMode mode, const Selection& current)
{
    Pick result;
    const uint32_t* ids = ranks.ids(x, y);
    const float* cov = ranks.coverage(x, y);
    if (!ids) {
        // Inside the display window but off the data there is simply no id; outside both the
        // coordinates cannot be meant for this image (often the other y convention, or
        // another resolution's numbers).
        const OIIO::ROI& d = ranks.display_window();
        if (!d.contains(x, y))
            throw Error(ErrorKind::Usage, ranks.context(),
                        OIIO::Strutil::fmt::format(
                            "pick {},{} is outside the image: {}x{} (x {}..{}, y {}..{}, y counts "
                            "from the top)",
                            x, y, d.width(), d.height(), d.xbegin, d.xend - 1, d.ybegin, d.yend - 1));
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

}  // namespace idmatte
