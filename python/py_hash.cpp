// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Ids from names (hash.h).
#include "py_common.h"

#include <cmath>
#include <cstring>

using namespace idmatte;
using namespace idmatte::python;

namespace idmatte::python {

// The metadata spellings ("MurmurHash3_32", "DJB2") and the scene spellings ("murmur3", "djb2").
HashKind hash_argument(const std::string& text)
{
    if (text == "murmur3")
        return HashKind::Murmur3;
    if (text == "djb2")
        return HashKind::DJB2;
    return parse_hash_kind(text, "hash");
}

py::object float32(float value) { return py::module_::import("numpy").attr("float32")(value); }

}  // namespace idmatte::python

namespace {

// The id bits of a float id given as a Python float or a numpy floating scalar.
uint32_t float_id_bits(py::handle value)
{
    py::object np = py::module_::import("numpy");
    // Through numpy.float32 so that a float32 scalar keeps its exact bits.
    py::object as32 = np.attr("float32")(value);
    return py::int_(as32.attr("view")(np.attr("uint32"))).cast<uint32_t>();
}

bool is_float_like(py::handle value)
{
    if (py::isinstance<py::float_>(value))
        return true;
    py::object np = py::module_::import("numpy");
    return py::isinstance(value, np.attr("floating"));
}

}  // namespace

void declare_hash(py::module_& m)
{
    m.def(
        "name_to_id",
        [](const std::string& name, const std::string& hash) {
            return float32(idmatte::name_to_id(name, hash_argument(hash)));
        },
        py::arg("name"), py::arg("hash") = "MurmurHash3_32",
        R"doc(The float32 id of a name, as files store it (numpy.float32).

The id is MurmurHash3_x86_32 (seed 0) of the name's UTF-8 bytes with the exponent fix (bit 23
flipped when the exponent would be 0 or 255), read as float32 by bit copy.
``hash`` is "MurmurHash3_32" (the standard; also "murmur3") or "DJB2" (the seed paper's; also
"djb2").

>>> idmatte.id_hex(idmatte.name_to_id("bunny"))
'13851a76'
)doc");

    m.def(
        "hash_name",
        [](const std::string& name, const std::string& hash) {
            return idmatte::hash_name(name, hash_argument(hash));
        },
        py::arg("name"), py::arg("hash") = "MurmurHash3_32",
        R"doc(The id bits of a name as an int (the hash with the exponent fix).

>>> hex(idmatte.hash_name("bunny"))
'0x13851a76'
)doc");

    m.def(
        "id_hex",
        [](py::object value) {
            if (py::isinstance<py::str>(value))
                return idmatte::id_hex(idmatte::hash_name(value.cast<std::string>()));
            if (!py::isinstance<py::bool_>(value) && is_float_like(value))
                return idmatte::id_hex(float_id_bits(value));
            throw py::type_error("id_hex: expected a name (str) or a float id, got "
                                 + std::string(py::str(value.get_type().attr("__name__"))));
        },
        py::arg("name_or_id"),
        R"doc(The manifest spelling ("%08x" of the id bits) of a name or of a float id.

A str is hashed (MurmurHash3_32, as name_to_id); a float (Python float or numpy.float32, e.g. a
value of the keyable image's B channel) is taken as a float32 id and its bits are printed.

>>> idmatte.id_hex("bunny")
'13851a76'
>>> idmatte.id_hex(idmatte.name_to_id("cube"))
'd9682f08'
)doc");

    m.def(
        "id_from_hex",
        [](const std::string& text) {
            uint32_t bits = 0;
            if (!parse_id_hex(text, bits))
                throw Error(ErrorKind::Usage, "id_from_hex", "'" + text + "' is not 8 hex digits");
            return float32(id_to_float(bits));
        },
        py::arg("text"),
        R"doc(The float32 id (numpy.float32) that a manifest's "%08x" value stands for, bit for bit.

Raises idmatte.Error unless ``text`` is exactly 8 hex digits. No exponent fix is applied.
)doc");
}
