# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Batch jobs over frame sequences: locally on a thread pool, or on a Dask cluster.

    from idmatte import jobs
    report = jobs.extract_sequence("shot.####.exr", "1-240", "CryptoObject",
                                   ["bunny1:*"], "matte.####.exr")
    report.failed          # [FrameResult(frame=17, status='failed', message='...'), ...]

    from dask.distributed import Client
    report = jobs.extract_sequence(..., client=Client("scheduler:8786"))

Each frame is independent: one that fails (missing, truncated, no such layer) is reported and
the others go on. Outputs are written to a temporary name and renamed, so a frame is either
written completely or not at all, and an input is never overwritten. Dask is optional
(``pip install idmatte[dask]``); without a client nothing imports it.
"""

import os
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass

from . import _idmatte

__all__ = ["FrameResult", "SequenceReport", "extract_frame", "extract_sequence", "frame_path",
           "parse_frames"]

@dataclass(frozen=True)
class FrameResult:
    """What happened to one frame.

    status is "written" (``output`` is complete) or "failed" (``message`` says why, as the CLI
    would print it; nothing was written for that frame).
    """

    frame: int
    input: str
    output: str
    status: str
    message: str = ""
    seconds: float = 0.0

    @property
    def ok(self):
        """True when the frame was written."""
        return self.status == "written"


class SequenceReport(list):
    """The FrameResults of a sequence job, in the order the frames were given."""

    @property
    def written(self):
        """The frames that were written."""
        return [r for r in self if r.ok]

    @property
    def failed(self):
        """The frames that failed, each with its message."""
        return [r for r in self if not r.ok]

    @property
    def ok(self):
        """True when every frame was written."""
        return all(r.ok for r in self)

    def summary(self):
        """One line per failure, then 'N written, M failed'."""
        lines = [f"frame {r.frame}: {r.message}" for r in self.failed]
        lines.append(f"{len(self.written)} written, {len(self.failed)} failed")
        return "\n".join(lines)


def frame_path(pattern, frame):
    """The path of ``frame`` in a sequence ``pattern`` (idmatte.PathPattern, as the CLI reads it).

    A run of ``#`` or ``@`` is the frame number zero-padded to the run's length
    (``shot.####.exr`` -> ``shot.0007.exr``); printf forms ``%d`` and ``%04d`` work too. A
    pattern without a frame token names the same file for every frame; one with two tokens
    raises idmatte.UsageError.
    """
    return _idmatte.PathPattern(pattern).at(frame)


def parse_frames(frames):
    """Frames as a list of ints, from a frame list string or an iterable of ints.

    Strings are read by idmatte.parse_frame_list, the grammar of the CLI's ``--frames``:
    comma-separated items, each ``N``, ``A-B`` (inclusive) or ``A-BxS`` (step S), e.g.
    ``"1-240"``, ``"1-10x2,15,20-22"``. An iterable of ints is held to the same rules (each
    frame 0 or more, duplicates dropped, the first staying). Raises idmatte.UsageError for
    frames outside those rules and TypeError for anything else.
    """
    if isinstance(frames, str):
        return _idmatte.parse_frame_list(frames)
    if isinstance(frames, bytes):
        raise TypeError("frames: expected a str range or an iterable of int, got bytes")
    try:
        items = list(frames)
    except TypeError:
        raise TypeError(
            f"frames: expected a str range or an iterable of int, got {type(frames).__name__}"
        ) from None
    for f in items:
        if isinstance(f, bool) or not hasattr(f, "__index__"):
            raise TypeError(f"frames: expected int frame numbers, got {type(f).__name__}")
    if not items:
        return []
    # The frames written as a list of single frames: one grammar decides what is a frame.
    return _idmatte.parse_frame_list(",".join(str(int(f)) for f in items))


def extract_frame(input_path, layer, mattes, output_path, nthreads=0):
    """Extract one matte into one file; never raises for a bad frame, reports it.

    Opens ``input_path``, finds ``layer`` (exact name or suffix), writes the matte of
    ``mattes`` (list text or a list of entries) to ``output_path`` as Layer.save_matte does
    (temporary file + rename). Returns a FrameResult with frame -1 (extract_sequence fills in
    the frame number).
    """
    start = time.perf_counter()
    try:
        f = _idmatte.open(input_path)
        f.layer(layer).save_matte(mattes, output_path, nthreads=nthreads)
        status, message = "written", ""
    except (_idmatte.Error, OSError) as e:
        status, message = "failed", str(e)
    except Exception as e:  # a frame must never take the batch down
        status, message = "failed", f"{input_path}: {type(e).__name__}: {e}"
    return FrameResult(-1, str(input_path), str(output_path), status, message,
                       time.perf_counter() - start)


def _run_frame(frame, input_path, layer, mattes, output_path, nthreads):
    r = extract_frame(input_path, layer, mattes, output_path, nthreads)
    return FrameResult(frame, r.input, r.output, r.status, r.message, r.seconds)


def extract_sequence(pattern, frames, layer, mattes, out_pattern, client=None, *,
                     max_workers=None, progress=None):
    """Extract the matte of ``mattes`` from every frame of a sequence.

    pattern / out_pattern: sequence paths with a frame token (``shot.####.exr``, ``%04d``; see
        frame_path). They must differ: an input is never overwritten.
    frames: an iterable of ints or a range string such as ``"1-240"`` (see parse_frames).
    layer: the layer name (exact or an unambiguous suffix, as File.layer takes).
    mattes: list text (str) or a list of entries, as Layer.matte takes.
    client: a ``dask.distributed.Client``: each frame becomes a task on its cluster (workers
        must be able to import idmatte and reach the paths). None: frames run here on a thread
        pool of ``max_workers`` threads (default: the number of CPUs), each frame single
        threaded; the GIL is released during the C++ work, so the threads run in parallel.
    progress: optional callable, called with each FrameResult as it completes (local runs).

    Returns a SequenceReport (a list of FrameResult in the order of ``frames``). A frame that
    fails is reported with its message and leaves no file; the others are written. Bad usage
    (malformed frames or list text, wrong types, a pattern without a frame token for several
    frames, out_pattern equal to pattern) raises before any frame runs.
    """
    if not isinstance(layer, str):
        raise TypeError(f"extract_sequence: layer must be a str, got {type(layer).__name__}")
    if isinstance(mattes, str):
        _idmatte.parse_list(mattes)  # bad list text fails here, not once per frame
    elif isinstance(mattes, (list, tuple)):
        _idmatte.format_list(list(mattes))  # checks that every item is a str
        mattes = list(mattes)
    else:
        raise TypeError(
            f"extract_sequence: mattes must be list text or a list of entries, got "
            f"{type(mattes).__name__}"
        )
    for name, p in (("pattern", pattern), ("out_pattern", out_pattern)):
        if not isinstance(p, (str, os.PathLike)):
            raise TypeError(f"extract_sequence: {name} must be a path pattern, got {type(p).__name__}")
    pattern, out_pattern = os.fspath(pattern), os.fspath(out_pattern)
    frame_list = parse_frames(frames)
    inputs, outputs = _idmatte.PathPattern(pattern), _idmatte.PathPattern(out_pattern)
    if len(frame_list) > 1 and not outputs.has_frame:
        raise _idmatte.UsageError(
            f"{out_pattern}: every frame would write this one file: add a frame token "
            "(####, %04d or @@@@)")
    if os.path.abspath(pattern) == os.path.abspath(out_pattern):
        raise _idmatte.UsageError(f"{out_pattern}: the output pattern is the input pattern")
    jobs = [(f, inputs.at(f), outputs.at(f)) for f in frame_list]
    if not jobs:
        return SequenceReport()

    if client is not None:
        return _run_on_dask(client, jobs, layer, mattes)

    workers = max_workers or os.cpu_count() or 1
    workers = max(1, min(workers, len(jobs)))
    nthreads = 1 if workers > 1 else 0  # parallel over frames, not inside each one
    results = {}
    with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="idmatte-frame") as pool:
        futures = [pool.submit(_run_frame, f, i, layer, mattes, o, nthreads) for f, i, o in jobs]
        for fut in as_completed(futures):
            r = fut.result()  # _run_frame reports failures instead of raising
            results[fut] = r
            if progress is not None:
                progress(r)
    return SequenceReport(results[fut] for fut in futures)


def _run_on_dask(client, jobs, layer, mattes):
    frames = [f for f, _, _ in jobs]
    futures = client.map(
        _run_frame,
        frames,
        [i for _, i, _ in jobs],
        [layer] * len(jobs),
        [mattes] * len(jobs),
        [o for _, _, o in jobs],
        [0] * len(jobs),
        pure=False,
    )
    report = SequenceReport()
    for (frame, inp, out), fut in zip(jobs, futures):
        try:
            report.append(fut.result())
        except Exception as e:  # the task itself died (worker lost, cannot import idmatte...)
            report.append(FrameResult(frame, inp, out, "failed",
                                      f"{inp}: dask task failed: {type(e).__name__}: {e}"))
    return report
