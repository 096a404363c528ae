// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file name_tree.h
/// A manifest's names as a tree, for browsing a scene of hundreds of thousands of objects
/// (Gaffer's HierarchyView): names are paths (`/city/block_0003/prop_017/geo`) and namespaced
/// (`bunny1:body`), so they are split on '/' and on ':'. Each node counts the names at or under
/// it. The CLI's --info:tree=1, Python's Layer.tree() and the viewer's names panel all use this.

#include <idmatte/manifest.h>

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

struct NameTree {
    std::string name;   ///< this node's part of the names (empty for the root)
    std::string path;   ///< the names' beginning up to this node ("/city/block_0003"; the
                        ///< first in byte order when names spell it differently): `path` +
                        ///< separator + "*" lists the names under it
    size_t count = 0;   ///< names at or under this node
    bool is_name = false;             ///< a name ends here (the node is an object, not a group)
    std::vector<NameTree> children;   ///< sorted by name; empty below the depth asked for
};

/// The tree of `manifest`'s names. Empty parts (a leading '/', "a//b") are skipped, so "/a" and
/// "a" are one node. `depth` < 0: the whole tree; else only that many levels below the root
/// (the counts still count every name under each node).
NameTree name_tree(const Manifest& manifest, int depth = -1);

/// The child of `tree` at `path` (as NameTree::path spells it), or null.
const NameTree* find_node(const NameTree& tree, std::string_view path);

}  // namespace idmatte
