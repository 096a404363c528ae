// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#include "py_common.h"

#include <OpenImageIO/strutil.h>

#include <cstdio>

namespace idmatte::python {

std::vector<std::string> string_sequence(py::handle obj, const char* what)
{
    // Any iterable of str (list, tuple, set, generator, numpy array of str), but not a str,
    // bytes or a mapping, which would iterate as something else than entries.
    const bool iterable = py::isinstance<py::list>(obj) || py::isinstance<py::tuple>(obj)
                          || (!py::isinstance<py::str>(obj) && !py::isinstance<py::bytes>(obj)
                              && !py::isinstance<py::dict>(obj) && py::hasattr(obj, "__iter__"));
    if (!iterable)
        throw py::type_error(std::string(what) + ": expected a list of str, got "
                             + std::string(py::str(obj.get_type().attr("__name__"))));
    std::vector<std::string> out;
    size_t index = 0;
    for (py::handle item : py::iter(obj)) {
        if (!py::isinstance<py::str>(item))
            throw py::type_error(std::string(what) + ": item " + std::to_string(index)
                                 + " is " + std::string(py::str(item.get_type().attr("__name__")))
                                 + ", expected str");
        out.push_back(item.cast<std::string>());
        ++index;
    }
    return out;
}

ListArg list_argument(py::handle obj, const char* what, bool allow_none)
{
    ListArg arg;
    if (obj.is_none()) {
        if (!allow_none)
            throw py::type_error(std::string(what)
                                 + ": expected list text (str), a list of entries or a Selection, "
                                   "got None");
        return arg;
    }
    arg.given = true;
    if (py::isinstance<PySelection>(obj)) {
        const PySelection& sel = obj.cast<const PySelection&>();
        arg.resolved = sel.selection;
        arg.entries = sel.entries;
    } else if (py::isinstance<py::str>(obj)) {
        arg.entries = parse_list(obj.cast<std::string>());
    } else if (!py::isinstance<py::bytes>(obj) && !py::isinstance<py::dict>(obj)
               && py::hasattr(obj, "__iter__")) {
        arg.entries = string_sequence(obj, what);
    } else {
        throw py::type_error(std::string(what)
                             + ": expected list text (str), a list of entries or a Selection, got "
                             + std::string(py::str(obj.get_type().attr("__name__"))));
    }
    return arg;
}

void report_diagnostics(const Layer& layer, const CheckedList& checked, bool strict)
{
    for (const std::string& d : checked.diagnostics) {
        if (strict)
            throw Error(ErrorKind::Usage, layer.context(), d + " (strict=True)");
        const py::object type = py::module_::import("idmatte._idmatte").attr("UnmatchedWarning");
        const std::string message = layer.context() + ": " + d;
        // stacklevel 2: the warning names the caller's line, not the binding.
        if (PyErr_WarnEx(type.ptr(), message.c_str(), 2) != 0)
            throw py::error_already_set();  // -W error made it an exception
    }
}

std::string path_argument(py::handle obj, const char* what)
{
    py::object os = py::module_::import("os");
    if (!py::isinstance<py::str>(obj) && !py::isinstance<py::bytes>(obj)
        && !py::hasattr(obj, "__fspath__"))
        throw py::type_error(std::string(what) + ": expected a path (str or os.PathLike), got "
                             + std::string(py::str(obj.get_type().attr("__name__"))));
    return os.attr("fsdecode")(os.attr("fspath")(obj)).cast<std::string>();
}

py::array_t<float> image_to_numpy(OIIO::ImageBuf&& image, bool squeeze)
{
    auto owned = std::make_unique<OIIO::ImageBuf>(std::move(image));
    const OIIO::ImageSpec& spec = owned->spec();
    if (spec.format != OIIO::TypeDesc::FLOAT || !owned->localpixels())
        throw Error(ErrorKind::Output, {}, "internal: the result image is not a local float buffer");
    const py::ssize_t h = spec.height, w = spec.width, c = spec.nchannels;
    float* data = static_cast<float*>(owned->localpixels());
    py::capsule owner(owned.get(), [](void* p) { delete static_cast<OIIO::ImageBuf*>(p); });
    owned.release();  // the capsule owns it now
    const py::ssize_t f = sizeof(float);
    if (c == 1 && squeeze)
        return py::array_t<float>({ h, w }, { w * f, f }, data, owner);
    return py::array_t<float>({ h, w, c }, { w * c * f, c * f, f }, data, owner);
}

OIIO::ROI window_argument(py::handle obj, const char* what)
{
    if (obj.is_none())
        return {};
    std::vector<int> v;
    const bool sequence = !py::isinstance<py::str>(obj) && !py::isinstance<py::bytes>(obj)
                          && py::isinstance<py::sequence>(obj);
    if (sequence)
        for (py::handle item : obj) {
            // Python and numpy integers (anything with __index__), but not bool: True as a
            // coordinate is a mistake.
            if (!py::hasattr(item, "__index__") || py::isinstance<py::bool_>(item)) {
                v.clear();
                break;
            }
            PyObject* index = PyNumber_Index(item.ptr());
            if (!index)
                throw py::error_already_set();
            v.push_back(py::reinterpret_steal<py::int_>(index).cast<int>());
        }
    if (v.size() != 4)
        throw py::type_error(std::string(what)
                             + ": expected (xbegin, ybegin, xend, yend), four integers, got "
                             + std::string(py::repr(obj)));
    return OIIO::ROI(v[0], v[2], v[1], v[3]);
}

py::tuple window_tuple(const OIIO::ROI& roi)
{
    return py::make_tuple(roi.xbegin, roi.ybegin, roi.xend, roi.yend);
}

std::string hex(uint32_t id) { return id_hex(id); }

void make_read_only(py::array& array)
{
    // The flag cleared in place, as numpy's setflags(write=False) does, without a Python call:
    // decrypt's crop() makes one such view per name (a micro-second each this way, not three).
    py::detail::array_proxy(array.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
}

}  // namespace idmatte::python

namespace idmatte::python {

void require_exr(const std::string& path)
{
    if (!OIIO::Strutil::iends_with(path, ".exr"))
        throw Error(ErrorKind::Output, path, "output must be an .exr file");
}

OutputOptions exr_options(const std::string& compression, int nthreads)
{
    OutputOptions options;
    options.compression = compression;
    options.type = OIIO::TypeDesc::FLOAT;
    options.nthreads = nthreads;
    return options;
}

}  // namespace idmatte::python
