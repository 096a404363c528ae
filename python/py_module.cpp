// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The extension module idmatte._idmatte. The public package is python/idmatte/__init__.py,
// which re-exports these names and adds the pure-Python conveniences.
#include "py_common.h"

PYBIND11_MODULE(_idmatte, m)
{
    namespace py = pybind11;
    m.doc() = "The compiled core of idmatte (import idmatte, not this module).";
    // Named after the public package while the types are made, so that signatures and help()
    // say idmatte.Layer, not idmatte._idmatte.Layer; restored at the end.
    m.attr("__name__") = "idmatte";

    // idmatte::Error -> idmatte.Error, a ValueError, with the C++ message unchanged.
    py::register_exception<idmatte::Error>(m, "Error", PyExc_ValueError);
    m.attr("Error").attr("__doc__")
        = "The one error type of idmatte (a ValueError). Its message is the one the C++ core and\n"
          "the CLI give: it starts with the file, layer or list entry at fault, e.g.\n"
          "\"shot.exr: no layer 'CryptoObjekt' (layers: CryptoAsset, CryptoObject)\".";

    m.attr("__version__") = idmatte::version();

    declare_hash(m);
    declare_list(m);
    declare_file(m);
    declare_decrypt(m);
    declare_io(m);
    declare_render(m);
    declare_cache(m);
    declare_nodes(m);
    m.attr("__name__") = "idmatte._idmatte";
}
