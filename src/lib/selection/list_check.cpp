// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// A list checked against a layer: the match diagnostics every front end reports.
#include <idmatte/error.h>
#include <idmatte/list_check.h>
#include <idmatte/suggest.h>

namespace idmatte {

CheckedList check_list(const Layer& layer, const std::vector<std::string>& entries)
{
    CheckedList out;
    out.entries = entries;
    out.selection = layer.select(entries, &out.unmatched);
    if (entries.empty())
        out.diagnostics.push_back("the list is empty: the matte is black");
    if (out.unmatched.empty())
        return out;
    // One pass over the names for every unmatched entry, without copying or sorting them: a
    // city's manifest has hundreds of thousands (suggest.h's ClosestName).
    std::vector<ClosestName> closest;
    for (const std::string& u : out.unmatched)
        closest.emplace_back(has_wildcards(u) ? u : unescape_entry(u));
    layer.manifest().for_each([&](std::string_view name, uint32_t) {
        for (ClosestName& c : closest)
            c.offer(name);
    });
    for (size_t i = 0; i < out.unmatched.size(); ++i) {
        const std::string& u = out.unmatched[i];
        const std::string hint = closest[i].did_you_mean();
        if (has_wildcards(u))
            out.diagnostics.push_back("pattern '" + u + "' matches no name" + hint);
        else
            out.diagnostics.push_back("'" + u + "' is not in the manifest" + hint
                                      + " (matched by its hash)");
    }
    return out;
}

void check_raw_ids(const std::vector<std::string>& entries, std::string_view where)
{
    try {
        uint32_t id = 0;
        for (const std::string& e : entries)
            (void)parse_raw_id_entry(e, id);
    } catch (const Error& e) {
        throw Error(e.kind(), where, e.what());
    }
}

std::vector<std::string> parse_checked_list(std::string_view text, std::string_view where)
{
    std::vector<std::string> entries;
    try {
        entries = parse_list(text);
    } catch (const Error& e) {
        throw Error(e.kind(), where, e.what());
    }
    check_raw_ids(entries, where);
    return entries;
}

}  // namespace idmatte
