// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file name_tree.h
/// A manifest's names as a tree, for browsing a scene of hundreds of thousands of objects
/// (Gaffer's HierarchyView): names are paths (`/city/block_0003/prop_017/geo`) and namespaced
/// (`bunny1:body`), so they are split on '/' and on ':'. Each node counts the names at or under
/// it and knows the list entries that select them. The CLI's --info:tree=1, Python's
/// Layer.tree() and the viewer's names panel (one level at a time, with `under`) use this.

#include <idmatte/manifest.h>

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

struct NameTree {
    std::string name;   ///< this node's part of the names (the root: the last part of `under`)
    std::string path;   ///< the names' beginning up to this node ("/city/block_0003"; the
                        ///< first in byte order when names spell it differently)
    size_t count = 0;   ///< names at or under this node
    bool is_name = false;       ///< a name ends here (the node is an object, not only a group)
    bool has_children = false;  ///< names go on below this node, even where `children` stops
                                ///< at the depth asked for
    /// The matte-list entries (matte_list.h) that select exactly the names at or under this
    /// node: the escaped name of each name that ends here, and `path/*` or `path:*` (as its
    /// names spell it) for the names below. Sorted; format_list() makes them list text. Empty
    /// for the root of the whole manifest (no `under`).
    std::vector<std::string> entries;
    std::vector<NameTree> children;   ///< sorted by name; empty below the depth asked for
};

/// The tree of `manifest`'s names, or with `under` its subtree at that path: the names whose
/// parts begin with the parts of `under` ("/city/block_0003", "city:block_0003/" and
/// "city/block_0003" are one node). Empty parts (a leading '/', "a//b") are skipped, so "/a"
/// and "a" are one node. `depth` < 0: the whole (sub)tree; else only that many levels below its
/// root (counts, has_children and entries still describe every name under each node). A path
/// no name is under gives a root of count 0.
NameTree name_tree(const Manifest& manifest, int depth = -1, std::string_view under = {});

}  // namespace idmatte
