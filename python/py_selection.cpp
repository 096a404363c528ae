// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Selection (matte_list.h): a list resolved once against one layer, reused by every kernel.
#include "py_common.h"

using namespace idmatte;
using namespace idmatte::python;

void declare_selection(py::module_& m)
{
    py::class_<PySelection>(m, "Selection", R"doc(A matte list resolved once against one layer.

Made by Layer.select(). Resolution hashes plain names (so names missing from the manifest still
work), matches wildcard patterns against the manifest names and reads raw ``<float>`` ids; after
that, mattes, previews and picks only compare integers. Pass a Selection wherever a list is
accepted to skip resolving again. Immutable.
)doc")
        .def_property_readonly(
            "entries", [](const PySelection& s) { return s.entries; },
            "The list as entries (one pattern each).")
        .def_property_readonly(
            "ids",
            [](const PySelection& s) {
                std::vector<std::string> out;
                for (uint32_t id : s.selection.ids())
                    out.push_back(id_hex(id));
                return out;
            },
            "The selected ids as sorted manifest spellings (\"%08x\" of the bits).")
        .def_property_readonly(
            "unmatched", [](const PySelection& s) { return s.unmatched; },
            "Entries that name nothing in the manifest: patterns that match no name (they select "
            "nothing) and names it lacks (still matched by their hash).")
        .def_property_readonly(
            "diagnostics", [](const PySelection& s) { return s.diagnostics; },
            "What is doubtful about the list, in words (the CLI's warnings, without the layer's "
            "name): each unmatched entry with the closest manifest name, an empty list.")
        .def_property_readonly(
            "layer", [](const PySelection& s) { return s.layer; },
            "The name of the layer it was resolved against.")
        .def_property_readonly(
            "text", [](const PySelection& s) { return format_list(s.entries); },
            "The list as list text (format_list of the entries).")
        .def("__len__", [](const PySelection& s) { return s.selection.size(); })
        .def(
            "__contains__",
            [](const PySelection& s, const std::string& id_or_name) {
                uint32_t bits = 0;
                if (parse_id_hex(id_or_name, bits))
                    return s.selection.contains(bits);
                return false;
            },
            py::arg("id_hex"), "Whether the id (its \"%08x\" spelling) is selected.")
        .def("__repr__", [](const PySelection& s) {
            return "<idmatte.Selection " + std::to_string(s.selection.size()) + " id(s) of layer '"
                   + s.layer + "': " + format_list(s.entries) + ">";
        });
}
