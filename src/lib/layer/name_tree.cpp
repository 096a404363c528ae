// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The names tree: names split on '/' and ':' into a trie with counts, built in one pass over
// the manifest (no sort: children are sorted once at the end).
#include <idmatte/matte_list.h>
#include <idmatte/name_tree.h>

#include <algorithm>
#include <map>
#include <memory>

namespace idmatte {

namespace {

constexpr std::string_view separators = "/:";

/// The non-empty parts of a name, one at a time: [begin, end) of each.
class Parts {
public:
    explicit Parts(std::string_view name) : m_name(name) {}
    bool next()
    {
        m_begin = m_name.find_first_not_of(separators, m_end);
        if (m_begin == std::string_view::npos)
            return false;
        m_end = std::min(m_name.find_first_of(separators, m_begin), m_name.size());
        return true;
    }
    std::string_view part() const { return m_name.substr(m_begin, m_end - m_begin); }
    size_t end() const { return m_end; }

private:
    std::string_view m_name;
    size_t m_begin = 0, m_end = 0;
};

struct Builder {
    size_t count = 0;
    bool is_name = false;
    bool has_children = false;
    std::string path;
    // What the entries are made of: names that end here, and the beginnings (up to and with
    // the separator) that names below go on from. Names of one group usually come together,
    // so repeats are mostly caught against the last one; the rest go at the end.
    std::vector<std::string> exact, below;
    std::map<std::string, std::unique_ptr<Builder>, std::less<>> children;

    /// `name` is at or under this node, whose part of it ends at `end`.
    void add(std::string_view name, size_t end)
    {
        const std::string_view spelled = name.substr(0, end);
        if (count == 0 || spelled < path)  // the first in byte order, whatever the name order
            path = std::string(spelled);
        ++count;
        if (name.find_first_not_of(separators, end) == std::string_view::npos) {
            is_name = true;
            remember(exact, name);
        } else {
            has_children = true;
            remember(below, name.substr(0, end + 1));
        }
    }

    static void remember(std::vector<std::string>& seen, std::string_view s)
    {
        if (seen.empty() || seen.back() != s)
            seen.emplace_back(s);
    }

    NameTree finish(std::string name, bool with_entries)
    {
        NameTree t;
        t.name = std::move(name);
        t.path = std::move(path);
        t.count = count;
        t.is_name = is_name;
        t.has_children = has_children;
        if (with_entries) {
            for (const std::string& n : exact)
                t.entries.push_back(escape_name(n));
            for (const std::string& b : below)
                t.entries.push_back(escape_name(b) + "*");
            std::sort(t.entries.begin(), t.entries.end());
            t.entries.erase(std::unique(t.entries.begin(), t.entries.end()), t.entries.end());
        }
        t.children.reserve(children.size());
        for (auto& [child_name, child] : children)  // std::map: already sorted by name
            t.children.push_back(child->finish(child_name, true));
        return t;
    }
};

}  // namespace

NameTree name_tree(const Manifest& manifest, int depth, std::string_view under)
{
    std::vector<std::string_view> root_parts;
    for (Parts p(under); p.next();)
        root_parts.push_back(p.part());

    Builder root;
    manifest.for_each([&](std::string_view name, uint32_t) {
        Parts parts(name);
        for (std::string_view want : root_parts)
            if (!parts.next() || parts.part() != want)
                return;
        if (root_parts.empty()) {  // the whole manifest: no path, no entries
            ++root.count;
            root.has_children |= name.find_first_not_of(separators) != std::string_view::npos;
        } else
            root.add(name, parts.end());
        Builder* node = &root;
        for (int level = 0; (depth < 0 || level < depth) && parts.next(); ++level) {
            auto it = node->children.find(parts.part());
            if (it == node->children.end())
                it = node->children.emplace(std::string(parts.part()), std::make_unique<Builder>())
                         .first;
            node = it->second.get();
            node->add(name, parts.end());
        }
    });
    return root.finish(root_parts.empty() ? std::string() : std::string(root_parts.back()),
                       !root_parts.empty());
}

}  // namespace idmatte
