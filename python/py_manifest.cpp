// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The manifest as Python sees it (manifest.h, name_tree.h): a read-only view that makes a
// Python string only for the names asked for (idmatte.Manifest, in __init__.py, makes it a
// collections.abc.Mapping), and Layer.tree(), the names as a tree.
#include "py_common.h"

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
    for (const NameTree& child : node.children) {
        py::dict c = tree_dict(child);
        c["path"] = child.path;
        c["is_name"] = child.is_name;
        children[py::str(child.name)] = c;
    }
    py::dict d;
    d["count"] = node.count;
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
        [](const PyLayer& l, std::optional<int> depth) {
            if (depth && *depth < 1)
                throw Error(ErrorKind::Usage, "tree", "depth must be 1 or more (or None for all)");
            NameTree tree;
            {
                py::gil_scoped_release release;
                tree = name_tree(l.layer->manifest(), depth.value_or(-1));
            }
            return tree_dict(tree);
        },
        py::arg("depth") = py::none(),
        R"doc(The manifest's names as a tree: names split on "/" and ":" (namespaces).

A dict {"count": names in all, "children": {part: node}}, each node {"path", "count",
"is_name", "children"}: "path" is the names' beginning up to the node ("/city/block_0003"; add
"/*" or ":*" for a list entry), "count" the names at or under it, "is_name" whether a name
ends there. ``depth`` limits the levels (None: all); counts always count every name. The same
structure as ``--info:tree=1:format=json``'s "tree". GIL released while it is built.
)doc");
}
