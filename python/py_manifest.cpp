// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The manifest as Python sees it (manifest.h, name_tree.h): a read-only view that makes a
// Python string only for the names asked for (idmatte.Manifest, in __init__.py, makes it a
// collections.abc.Mapping), Layer.tree(), the names as a tree, and Layer.find_names().
#include "py_common.h"

#include <idmatte/name_search.h>
#include <idmatte/name_tree.h>

using namespace idmatte;
using namespace idmatte::python;

namespace {

// The layer keeps its manifest alive (and immutable) as long as the view holds it.
struct ManifestView {
    LayerRef layer;
    const Manifest* manifest = nullptr;
};

struct NameIterator {
    ManifestView view;
    size_t next = 0;
};

ManifestView view_of(const PyLayer& l)
{
    py::gil_scoped_release release;
    return { l.layer, &l.layer->manifest() };
}

py::dict tree_dict(const NameTree& node)
{
    py::dict children;
    for (const NameTree& child : node.children)
        children[py::str(child.name)] = tree_dict(child);
    py::dict d;
    d["path"] = node.path;
    d["count"] = node.count;
    d["is_name"] = node.is_name;
    d["has_children"] = node.has_children;
    d["entries"] = node.entries;
    d["children"] = children;
    return d;
}

}  // namespace

namespace idmatte::python {

py::object manifest_mapping(const PyLayer& layer)
{
    return py::module_::import("idmatte").attr("Manifest")(view_of(layer));
}

}  // namespace idmatte::python

void declare_manifest(py::module_& m)
{
    py::class_<NameIterator>(m, "_ManifestNames")
        .def("__iter__", [](NameIterator& it) -> NameIterator& { return it; })
        .def("__next__", [](NameIterator& it) {
            const std::vector<Manifest::Entry>& entries = it.view.manifest->entries();
            if (it.next >= entries.size())
                throw py::stop_iteration();
            return py::str(entries[it.next++].name);
        });
    py::class_<ManifestView>(m, "_ManifestView",
                             "The C++ side of idmatte.Manifest: use that mapping instead.")
        .def("__len__", [](const ManifestView& v) {
            py::gil_scoped_release release;  // the first call sorts the names
            return v.manifest->size();
        })
        .def("find", [](const ManifestView& v, std::string_view name) -> py::object {
            std::optional<uint32_t> id;
            {
                py::gil_scoped_release release;
                id = v.manifest->find_id(name);
            }
            return id ? py::object(py::str(id_hex(*id))) : py::object(py::none());
        })
        .def("__iter__", [](const ManifestView& v) {
            {
                py::gil_scoped_release release;
                (void)v.manifest->entries();
            }
            return NameIterator{ v, 0 };
        });

    auto layer = py::reinterpret_borrow<py::class_<PyLayer>>(m.attr("Layer"));
    layer.def(
        "tree",
        [](const PyLayer& l, std::optional<int> depth, std::optional<std::string> under) {
            if (depth && *depth < 1)
                throw Error(ErrorKind::Usage, "tree", "depth must be 1 or more (or None for all)");
            NameTree tree;
            {
                py::gil_scoped_release release;
                tree = name_tree(l.layer->manifest(), depth.value_or(-1), under.value_or(""));
            }
            return tree_dict(tree);
        },
        py::arg("depth") = py::none(), py::arg("under") = py::none(),
        R"doc(The manifest's names as a tree: names split on "/" and ":" (namespaces).

Each node is a dict {"path", "count", "is_name", "has_children", "entries", "children": {part:
node}}: "path" is the names' beginning up to the node ("/city/block_0003"), "count" the names
at or under it, "is_name" whether a name ends there, "has_children" whether names go on below
it, and "entries" the matte-list entries that select exactly its names (["/city/block_0003/*"];
idmatte.format_list makes list text of them). ``depth`` limits the levels (None: all); counts,
has_children and entries always describe every name. ``under`` returns the subtree at that path
instead ("/city/block_0003": its parts are matched, so "city:block_0003" is the same node); a
path no name is under has count 0. The root of the whole tree has path "" and no entries. The
same structure as ``--info:tree=1:format=json``'s "tree". GIL released while it is built.

>>> L.tree(depth=1, under="/city")["children"]["block_0003"]["entries"]
['/city/block_0003/*']
)doc");
    layer.def(
        "find_names",
        [](const PyLayer& l, const std::string& query, long limit) {
            if (limit < 0)
                throw Error(ErrorKind::Usage, "find_names", "limit must be 0 or more");
            NameSearch found;
            {
                py::gil_scoped_release release;
                found = find_names(l.layer->manifest(), query, size_t(limit));
            }
            py::dict d;
            d["total"] = found.total;
            d["names"] = found.names;
            return d;
        },
        py::arg("query"), py::arg("limit") = 100,
        R"doc(The manifest names that match ``query``: {"total": how many, "names": the first
``limit`` of them in name order}.

A query with a wildcard (* ? [...]) is a matte-list pattern: the names found are exactly those
it keys. Any other query is text found anywhere in a name, ignoring ASCII case. One pass over
the names (about 10 ms for 250,000), GIL released.

>>> L.find_names("lamp")
{'total': 2, 'names': ['/set/Lamp_01', '/set/lamp_02']}
)doc");
}
