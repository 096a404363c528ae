// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Frame sequences (sequence.h): the grammar the CLI's --frames and --chunk use, bound as it is so
// that idmatte.jobs accepts exactly what the CLI accepts.
#include "py_common.h"

#include <idmatte/sequence.h>

#include <climits>
#include <optional>

using namespace idmatte;
using namespace idmatte::python;

namespace {

// Frames as Python gives them: None (the files on disk), frame list text, or an iterable of
// ints; the core holds both forms to one set of rules.
std::optional<std::vector<int>> frames_argument(py::handle frames)
{
    if (frames.is_none())
        return std::nullopt;
    if (py::isinstance<py::str>(frames))
        return parse_frame_list(frames.cast<std::string>());
    const std::string expected = "frames: expected a str range or an iterable of int, got ";
    if (py::isinstance<py::bytes>(frames) || !py::hasattr(frames, "__iter__"))
        throw py::type_error(expected + std::string(py::str(frames.get_type().attr("__name__"))));
    std::vector<int> numbers;
    for (py::handle f : frames) {
        if (py::isinstance<py::bool_>(f) || !py::hasattr(f, "__index__"))
            throw py::type_error("frames: expected int frame numbers, got "
                                 + std::string(py::str(f.get_type().attr("__name__"))));
        const long long v = py::reinterpret_steal<py::object>(PyNumber_Index(f.ptr())).cast<long long>();
        if (v < INT_MIN || v > INT_MAX)
            throw Error(ErrorKind::Usage, "frames", "frame " + std::to_string(v) + " is out of range");
        numbers.push_back(int(v));
    }
    return frame_list(std::move(numbers));
}

PathPattern pattern_argument(py::handle pattern, const char* what)
{
    if (py::isinstance<PathPattern>(pattern))
        return pattern.cast<PathPattern>();
    return PathPattern(path_argument(pattern, what));
}

}  // namespace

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
        "sequence_frames",
        [](py::handle pattern, py::handle frames) {
            const PathPattern p = pattern_argument(pattern, "sequence_frames");
            const std::optional<std::vector<int>> given = frames_argument(frames);
            py::gil_scoped_release release;
            return sequence_frames(p, given ? &*given : nullptr);
        },
        py::arg("pattern"), py::arg("frames") = py::none(),
        R"doc(The frames of a sequence to work on, as the CLI resolves them.

``frames``: frame list text (``"1-240"``, read as parse_frame_list reads it), an iterable of
ints (held to the same rules: 0 or more, repeats dropped), or None for the frames of the files
on disk, sorted; none on disk raises idmatte.UsageError naming the pattern, with the hint
"(# is one digit here: #### is four)" for ``#`` tokens. A pattern without a frame token is the
one frame 0 (frames given for it raise idmatte.UsageError). Raises TypeError for other types.
The GIL is released while the folder is listed.

>>> idmatte.sequence_frames("shot.####.exr", "1-3")
[1, 2, 3]
)doc");

    m.def(
        "missing_frames",
        [](py::handle pattern, const std::vector<int>& frames) {
            const PathPattern p = pattern_argument(pattern, "missing_frames");
            py::gil_scoped_release release;
            return missing_frames(p, frames);
        },
        py::arg("pattern"), py::arg("frames"),
        "Those of ``frames`` whose file is not on disk, in order (one listing of the folder). "
        "The GIL is released.");

    m.def(
        "missing_frames_text",
        [](py::handle pattern, const std::vector<int>& missing, size_t frames) {
            return missing_frames_text(pattern_argument(pattern, "missing_frames_text"), missing,
                                       frames);
        },
        py::arg("pattern"), py::arg("missing"), py::arg("frames"),
        R"doc(The one line that reports ``missing`` frames of a run of ``frames`` frames, as the CLI
prints it: "missing frame 3", "missing frames 1, 5-7 (4 frames)", "no such file" for a pattern
without a token, "" when none; the ``#`` hint when every frame is missing.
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
