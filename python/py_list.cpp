// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Matte lists (matte_list.h): list text <-> entries <-> names.
#include "py_common.h"

using namespace idmatte;
using namespace idmatte::python;

namespace idmatte::python {
py::object float32(float value);
}

void declare_list(py::module_& m)
{
    // A warning class of our own, so that a pipeline can turn exactly this into an error
    // (warnings.simplefilter("error", idmatte.UnmatchedWarning)) or silence it.
    m.attr("UnmatchedWarning") = py::reinterpret_steal<py::object>(PyErr_NewExceptionWithDoc(
        "idmatte.UnmatchedWarning",
        "A matte list names something the layer does not have: a pattern that matches no "
        "manifest name, or a name the manifest lacks (still matched by its hash; the message "
        "offers the closest name). Emitted by Layer.matte(); strict=True raises "
        "idmatte.UsageError instead.",
        PyExc_UserWarning, nullptr));
    m.def(
        "parse_list",
        [](const std::string& text) { return idmatte::parse_list(text); }, py::arg("text"),
        R"doc(List text -> entries, exactly as Nuke's and Fusion's Cryptomatte tools read lists.

Entries are separated by commas; spaces after a comma are skipped; an entry may be wrapped in
double quotes (keeping commas and spaces); a backslash makes the next character literal.
Raises idmatte.Error on an unclosed quote or a dangling backslash.

>>> idmatte.parse_list('a, "b c", "with comma, and \\"quotes\\""')
['a', 'b c', 'with comma, and "quotes"']
)doc");

    m.def(
        "format_list",
        [](py::object entries) {
            return idmatte::format_list(string_sequence(entries, "format_list"));
        },
        py::arg("entries"),
        R"doc(Entries -> list text, quoting and escaping only where needed; parse_list inverts it.

An entry is quoted when it contains a space, a comma, a quote or a backslash; inside the quotes
every " and \ gets a backslash.

>>> idmatte.format_list(['a', 'b c'])
'a, "b c"'
)doc");

    m.def(
        "escape_name", [](const std::string& name) { return idmatte::escape_name(name); },
        py::arg("name"),
        R"doc(The entry that matches exactly ``name``: a backslash before each of \ * ? [ ].

Use it to put a name that contains wildcard characters into a list of entries.

>>> idmatte.escape_name('a*b')
'a\\*b'
)doc");

    m.def(
        "unescape_entry", [](const std::string& entry) { return idmatte::unescape_entry(entry); },
        py::arg("entry"),
        R"doc(The literal name of an entry without wildcards (escapes removed); escape_name inverts it.
)doc");

    m.def(
        "has_wildcards", [](const std::string& entry) { return idmatte::has_wildcards(entry); },
        py::arg("entry"),
        R"doc(True if the entry has an unescaped wildcard: *, ? or a closed [...].
)doc");

    m.def(
        "raw_id_entry",
        [](py::object id) {
            py::object np = py::module_::import("numpy");
            if (py::isinstance<py::str>(id) || py::isinstance<py::bool_>(id)
                || !(py::isinstance<py::float_>(id) || py::isinstance(id, np.attr("floating"))))
                throw py::type_error("raw_id_entry: expected a float id, got "
                                     + std::string(py::str(id.get_type().attr("__name__"))));
            const uint32_t bits
                = py::int_(np.attr("float32")(id).attr("view")(np.attr("uint32"))).cast<uint32_t>();
            return idmatte::raw_id_entry(bits);
        },
        py::arg("id"),
        R"doc(The entry for a raw float id: "<%.12g>" of the float (what the picker writes for an id
the manifest does not name).

>>> idmatte.raw_id_entry(idmatte.name_to_id("bunny"))
'<3.36000126251e-27>'
)doc");
}
