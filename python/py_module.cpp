// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The extension module idmatte._idmatte. The public package is python/idmatte/__init__.py,
// which re-exports these names and adds the pure-Python conveniences.
#include "py_common.h"

// idmatte::Error -> idmatte.Error (a ValueError) with the C++ message unchanged, raised as the
// subclass of its kind (idmatte.UsageError, ...), decided by ErrorKind alone. The types live as
// long as the process (an interpreter tearing down must not run their destructors).
static void declare_errors(pybind11::module_& m)
{
    namespace py = pybind11;
    using idmatte::ErrorKind;
    static PyObject* types[5] = {};
    auto make = [&](const char* name, PyObject* base, const char* kind, const char* doc) {
        PyObject* type = PyErr_NewExceptionWithDoc((std::string("idmatte.") + name).c_str(), doc,
                                                   base, nullptr);
        if (!type)
            throw py::error_already_set();
        py::handle t(type);
        t.attr("kind") = kind ? py::object(py::str(kind)) : py::object(py::none());
        t.attr("context") = "";
        m.attr(name) = t;  // the module holds a reference too; `type` is never released
        return type;
    };
    PyObject* base = make("Error", PyExc_ValueError, nullptr,
                          "The error type of idmatte (a ValueError); ``except idmatte.Error`` catches\n"
                          "every idmatte error. Its message is the one the C++ core and the CLI give:\n"
                          "it starts with the file, layer or list entry at fault, e.g.\n"
                          "\"shot.exr: no layer 'CryptoObjekt' (layers: CryptoAsset, CryptoObject)\".\n"
                          "It is raised as the subclass of its kind (UsageError, InputError,\n"
                          "FormatError, OutputError, ResourceError); ``kind`` names it (\"usage\", ...)\n"
                          "and ``context`` is the file, layer, entry or option at fault.");
    types[int(ErrorKind::Usage)] = make("UsageError", base, "usage",
                                        "Bad arguments: malformed list text, frame list, pattern or "
                                        "parameter (CLI exit 2).");
    types[int(ErrorKind::Input)] = make("InputError", base, "input",
                                        "A file that cannot be found, opened or read (CLI exit 2).");
    types[int(ErrorKind::Format)] = make("FormatError", base, "format",
                                         "A file that is readable but corrupt or invalid: half ids, "
                                         "a bad header or manifest (CLI exit 2).");
    types[int(ErrorKind::Output)] = make("OutputError", base, "output",
                                         "A file that cannot be written (CLI exit 1).");
    types[int(ErrorKind::Resource)] = make("ResourceError", base, "resource",
                                           "Too large for this machine's memory (CLI exit 2).");
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p)
                std::rethrow_exception(p);
        } catch (const idmatte::Error& e) {
            // Names from files need not be UTF-8: undecodable bytes show as \xNN.
            const auto text = [](const std::string& s) {
                return py::reinterpret_steal<py::object>(
                    PyUnicode_DecodeUTF8(s.data(), Py_ssize_t(s.size()), "backslashreplace"));
            };
            PyObject* type = types[int(e.kind())];
            py::object message = text(e.what()), context = text(e.context());
            if (!message || !context)
                return;  // decoding set a Python error (out of memory): raise that
            py::object exc = py::reinterpret_steal<py::object>(
                PyObject_CallOneArg(type, message.ptr()));
            if (!exc)
                return;
            exc.attr("context") = context;
            PyErr_SetObject(type, exc.ptr());
        }
    });
}

PYBIND11_MODULE(_idmatte, m)
{
    namespace py = pybind11;
    m.doc() = "The compiled core of idmatte (import idmatte, not this module).";
    // Named after the public package while the types are made, so that signatures and help()
    // say idmatte.Layer, not idmatte._idmatte.Layer; restored at the end.
    m.attr("__name__") = "idmatte";

    declare_errors(m);

    m.attr("__version__") = idmatte::version();

    declare_hash(m);
    declare_list(m);
    declare_selection(m);
    declare_layer(m);
    declare_file(m);
    declare_manifest(m);
    declare_decrypt(m);
    declare_io(m);
    declare_picture(m);
    declare_render(m);
    declare_cache(m);
    declare_nodes(m);
    declare_sequence(m);
    declare_author(m);
    m.attr("__name__") = "idmatte._idmatte";
}
