// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#include <idmatte/matte_list.h>

#include <algorithm>

namespace idmatte {

Selection::Selection(std::vector<uint32_t> ids) : m_ids(std::move(ids))
{
    std::sort(m_ids.begin(), m_ids.end());
    m_ids.erase(std::unique(m_ids.begin(), m_ids.end()), m_ids.end());
}

Selection Selection::resolve(const std::vector<std::string>& entries, const Manifest& manifest,
                             HashKind hash, std::vector<std::string>* unmatched)
{
    std::vector<uint32_t> ids;
    for (const std::string& entry : entries) {
        uint32_t raw;
        if (parse_raw_id_entry(entry, raw)) {
            ids.push_back(raw);
        } else if (const Pattern pattern(entry); pattern.has_wildcards()) {
            const size_t before = ids.size();
            manifest.for_each([&](std::string_view name, uint32_t id) {
                if (pattern.matches(name))
                    ids.push_back(id);
            });
            if (ids.size() == before && unmatched)
                unmatched->push_back(entry);
        } else {
            // The manifest is authoritative for names it lists (some writers store ids made
            // another way); any other name is hashed, so a missing manifest still works.
            const std::string name = unescape_entry(entry);
            const auto listed = manifest.find_id(name);
            ids.push_back(listed ? *listed : hash_name(name, hash));
            // A name a manifest lacks is most likely a typo, although its hash may still be
            // in the pixels (Nuke matches it the same way); without a manifest there is no
            // list to check against.
            if (!listed && !manifest.empty() && unmatched)
                unmatched->push_back(entry);
        }
    }
    return Selection(std::move(ids));
}

bool Selection::contains(uint32_t id) const
{
    return std::binary_search(m_ids.begin(), m_ids.end(), id);
}

}  // namespace idmatte
