// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The names tree: names split on '/' and ':' into a trie with counts, built in one pass over
// the manifest (no sort: children are sorted once at the end).
#include <idmatte/name_tree.h>

#include <algorithm>
#include <map>
#include <memory>

namespace idmatte {

namespace {

bool is_separator(char c) { return c == '/' || c == ':'; }

struct Builder {
    size_t count = 0;
    bool is_name = false;
    std::string path;
    std::map<std::string, std::unique_ptr<Builder>, std::less<>> children;

    NameTree finish(std::string name)
    {
        NameTree t;
        t.name = std::move(name);
        t.path = std::move(path);
        t.count = count;
        t.is_name = is_name;
        t.children.reserve(children.size());
        for (auto& [child_name, child] : children)  // std::map: already sorted by name
            t.children.push_back(child->finish(child_name));
        return t;
    }
};

}  // namespace

NameTree name_tree(const Manifest& manifest, int depth)
{
    Builder root;
    manifest.for_each([&](std::string_view name, uint32_t) {
        ++root.count;
        Builder* node = &root;
        int level = 0;
        for (size_t begin = 0; begin < name.size() && (depth < 0 || level < depth);) {
            if (is_separator(name[begin])) {
                ++begin;
                continue;
            }
            size_t end = begin;
            while (end < name.size() && !is_separator(name[end]))
                ++end;
            const std::string_view part = name.substr(begin, end - begin);
            auto it = node->children.find(part);
            if (it == node->children.end())
                it = node->children.emplace(std::string(part), std::make_unique<Builder>()).first;
            node = it->second.get();
            // Names spell a node's path in several ways ("/a/b", "a:b"): keep the first in
            // byte order, whatever order the names come in.
            const std::string_view path = name.substr(0, end);
            if (node->count == 0 || path < node->path)
                node->path = std::string(path);
            ++node->count;
            ++level;
            if (name.find_first_not_of("/:", end) == std::string_view::npos)
                node->is_name = true;
            begin = end;
        }
    });
    return root.finish({});
}

const NameTree* find_node(const NameTree& tree, std::string_view path)
{
    const NameTree* node = &tree;
    while (node && node->path != path) {
        const NameTree* next = nullptr;
        for (const NameTree& child : node->children)
            if (path.substr(0, child.path.size()) == child.path
                && (path.size() == child.path.size() || is_separator(path[child.path.size()]))) {
                next = &child;
                break;
            }
        node = next;
    }
    return node;
}

}  // namespace idmatte
