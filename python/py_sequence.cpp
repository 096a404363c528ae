// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Frame sequences (sequence.h): the grammar the CLI's --frames and --chunk use, bound as it is so
// that idmatte.jobs accepts exactly what the CLI accepts.
#include "py_common.h"

#include <idmatte/sequence.h>

using namespace idmatte;
using namespace idmatte::python;

void declare_sequence(py::module_& m)
{
    py::class_<PathPattern>(m, "PathPattern", R"doc(A path that may hold one frame token.

The token is a run of ``#`` or ``@`` (one digit each, as Nuke writes them: ``####`` is four
digits, zero-padded), ``%0Nd`` (N digits) or ``%d`` (no padding); a frame wider than the token
is written in full. Two tokens raise idmatte.UsageError (a typo that would send every frame to
one name). Immutable; the CLI reads its sequence paths with the same class.

>>> idmatte.PathPattern("shot.####.exr").at(7)
'shot.0007.exr'
)doc")
        .def(py::init([](py::handle path) { return PathPattern(path_argument(path, "PathPattern")); }),
             py::arg("path"))
        .def_property_readonly("text", &PathPattern::text, "The pattern as given.")
        .def_property_readonly("has_frame", &PathPattern::has_frame,
                               "True when the pattern holds a frame token.")
        .def("at", &PathPattern::at, py::arg("frame"),
             "The path of ``frame`` (0 or more); the pattern itself when it has no token.")
        .def(
            "frames_on_disk",
            [](const PathPattern& p) {
                py::gil_scoped_release release;
                return p.frames_on_disk();
            },
            "The frames of the files on disk that match the pattern, sorted (the token must be in "
            "the file name, not in a folder).")
        .def("__fspath__", &PathPattern::text)
        .def("__str__", &PathPattern::text)
        .def("__repr__", [](const PathPattern& p) {
            return "idmatte.PathPattern(" + std::string(py::repr(py::str(p.text()))) + ")";
        });

    m.def(
        "parse_frame_list", [](const std::string& text) { return parse_frame_list(text); },
        py::arg("text"),
        R"doc(Frames from a frame list, as the CLI's ``--frames`` reads it.

Comma-separated items, each ``N``, ``A-B`` (inclusive) or ``A-BxS`` (every S-th frame), e.g.
``"1-240"``, ``"1-240x2"``, ``"1,5,10-12"``. Frames are 0 or more, in the order given, with
duplicates dropped (the first stays). Raises idmatte.UsageError naming the item at fault.

>>> idmatte.parse_frame_list("1,5,10-12,5")
[1, 5, 10, 11, 12]
)doc");

    m.def(
        "parse_chunk", [](const std::string& text) { return parse_chunk(text); }, py::arg("text"),
        R"doc("K/N" -> (K, N) with 1 <= K <= N, as the CLI's ``--chunk`` reads it.

Raises idmatte.UsageError otherwise.

>>> idmatte.parse_chunk("3/10")
(3, 10)
)doc");

    m.def("chunk_slice", &chunk_slice, py::arg("frames"), py::arg("k"), py::arg("n"),
          R"doc(The K-th (1-based) of N contiguous, near-equal slices of ``frames``.

The N slices together hold every frame exactly once, in order; their sizes differ by at most
one (the CLI's ``--chunk K/N``).

>>> idmatte.chunk_slice([1, 2, 3, 4, 5], 2, 2)
[3, 4, 5]
)doc");
}
