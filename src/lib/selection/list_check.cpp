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
    std::vector<std::string> names;
    for (const Manifest::Entry& e : layer.manifest().entries())
        names.push_back(e.name);
    for (const std::string& u : out.unmatched) {
        if (has_wildcards(u))
            out.diagnostics.push_back("pattern '" + u + "' matches no name" + did_you_mean(u, names));
        else
            out.diagnostics.push_back("'" + u + "' is not in the manifest"
                                      + did_you_mean(unescape_entry(u), names)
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
