// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Shared plumbing of the bindings: the wrapper objects Python holds, argument conversion (done
// with the GIL held, before any C++ work) and the zero-copy hand-over of results to numpy.
//
// Rules every binding follows:
// - Convert and validate every Python argument first (wrong types raise TypeError), then
//   release the GIL for the C++ work (`py::gil_scoped_release`), then build Python results.
// - idmatte::Error crosses into Python as idmatte.Error (a ValueError) with the same message.
// - Images come back as float32 C-contiguous numpy arrays that own the C++ buffer through a
//   capsule: no copy is made.

#include <idmatte/idmatte.h>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <OpenImageIO/imagebuf.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace idmatte::python {

namespace py = pybind11;

/// A File as Python holds it.
struct PyFile {
    FileRef file;
};

/// A Layer as Python holds it; keeps its File alive and caches the manifest dict.
struct PyLayer {
    LayerRef layer;
    FileRef file;
};

/// A list resolved against one layer once (Layer.select), reusable by matte, preview and pick.
struct PySelection {
    std::vector<std::string> entries;      // the list as entries
    std::vector<std::string> unmatched;    // entries that name nothing in the manifest
    std::vector<std::string> diagnostics;  // list_check.h: what is doubtful, in words
    Selection selection;
    std::string layer;  // name of the layer it was resolved against
};

/// A list argument after conversion: either entries to resolve, or an already resolved
/// Selection. Build it with the GIL held; resolve() may run without it.
struct ListArg {
    std::vector<std::string> entries;
    std::optional<Selection> resolved;
    bool given = false;  // false for None

    Selection resolve(const Layer& layer) const
    {
        if (resolved)
            return *resolved;
        return given ? layer.select(entries) : Selection();
    }

    /// The list checked against the layer (call without the GIL): a Selection given resolved
    /// was checked when it was made, and None selects nothing; neither has diagnostics.
    CheckedList check(const Layer& layer) const
    {
        if (!resolved && given)
            return check_list(layer, entries);
        CheckedList out;
        out.entries = entries;
        out.selection = resolve(layer);
        return out;
    }

    /// The matte of this list over the layer's data window (call without the GIL): streamed
    /// from the file the first time, from the cached ranks once the layer is asked again.
    OIIO::ImageBuf matte(const Layer& layer, int nthreads) const
    {
        return idmatte::matte(layer, resolve(layer), nthreads);
    }
};

/// Convert a list argument: a str is Nuke-style list text (parsed: commas, quotes, escapes), a
/// list or tuple of str holds one entry per item (no splitting), a Selection is taken as
/// resolved. None is allowed only when `allow_none`. Anything else raises TypeError naming
/// `what`; bad list text raises idmatte.Error.
ListArg list_argument(py::handle obj, const char* what, bool allow_none = false);

/// The diagnostics of a checked list (GIL held): each one a warnings.warn of
/// idmatte.UnmatchedWarning naming the layer, so `-W error` makes it an exception; with `strict`
/// the first one raises idmatte.UsageError instead.
void report_diagnostics(const Layer& layer, const CheckedList& checked, bool strict);

/// A sequence of str (list or tuple, not a str itself) as strings; TypeError otherwise.
std::vector<std::string> string_sequence(py::handle obj, const char* what);

/// A path argument: str or os.PathLike (bytes are decoded as the file system does).
std::string path_argument(py::handle obj, const char* what);

/// Hand an image to numpy without copying: the ImageBuf moves to the heap and a capsule owns
/// it. Shape (h, w) when it has one channel and `squeeze` is set, else (h, w, c).
py::array_t<float> image_to_numpy(OIIO::ImageBuf&& image, bool squeeze);

/// A window argument (xbegin, ybegin, xend, yend), ends exclusive, as an ROI; None is the
/// undefined ROI (everything). Anything but four integers raises TypeError naming `what` and
/// showing what was passed.
OIIO::ROI window_argument(py::handle obj, const char* what);

/// An ROI as the tuple the Python API uses: (xbegin, ybegin, xend, yend), ends exclusive.
py::tuple window_tuple(const OIIO::ROI& roi);

/// "%08x" of id bits.
std::string hex(uint32_t id);

/// Mark a numpy array read-only (views into immutable C++ data).
void make_read_only(py::array& array);

/// Python writes EXR only: its outputs are float data (mattes, ids) that other formats lose.
/// Throws an output Error naming `path` for any other extension.
void require_exr(const std::string& path);

/// The options of Python's outputs of a layer: float EXR, `compression` (the core's writers
/// protect the layer's own file).
OutputOptions exr_options(const std::string& compression, int nthreads);

/// Layer.manifest: an idmatte.Manifest over the layer's parsed manifest (py_manifest.cpp).
pybind11::object manifest_mapping(const PyLayer& layer);

}  // namespace idmatte::python

// One per area, called by the module definition (py_module.cpp).
void declare_cache(pybind11::module_& m);
void declare_hash(pybind11::module_& m);
void declare_list(pybind11::module_& m);
void declare_selection(pybind11::module_& m);
void declare_layer(pybind11::module_& m);
void declare_file(pybind11::module_& m);
void declare_decrypt(pybind11::module_& m);
void declare_io(pybind11::module_& m);
void declare_picture(pybind11::module_& m);
void declare_render(pybind11::module_& m);
void declare_nodes(pybind11::module_& m);
void declare_sequence(pybind11::module_& m);
void declare_author(pybind11::module_& m);
void declare_manifest(pybind11::module_& m);  // after declare_file: adds Layer.tree
