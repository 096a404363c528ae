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
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass

from . import _idmatte

__all__ = ["FrameResult", "SequenceReport", "extract_frame", "extract_sequence"]

@dataclass(frozen=True)
class FrameResult:
    """What happened to one frame.

    status is "written" (``output`` is complete), "skipped" (``output`` existed and was left
    alone: skip_existing) or "failed" (``message`` says why, as the CLI would print it; nothing
    was written there).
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
    def skipped(self):
        """The outputs that existed and were left alone (skip_existing)."""
        return [r for r in self if r.status == "skipped"]

    @property
    def failed(self):
        """The frames that failed, each with its message."""
        return [r for r in self if r.status == "failed"]

    @property
    def ok(self):
        """True when nothing failed (every output written, or skipped as asked)."""
        return not self.failed

    def summary(self):
        """One line per failure, then 'N written, M failed' (and 'K skipped' when any were)."""
        lines = [f"frame {r.frame}: {r.message}" for r in self.failed]
        skipped = f", {len(self.skipped)} skipped" if self.skipped else ""
        lines.append(f"{len(self.written)} written, {len(self.failed)} failed{skipped}")
        return "\n".join(lines)


def extract_frame(input_path, layer, mattes, output_path, nthreads=0, *, skip_existing=False):
    """Extract one matte into one file; never raises for a bad frame, reports it.

    Opens ``input_path``, finds ``layer`` (exact name or suffix), writes the matte of
    ``mattes`` (list text or a list of entries) to ``output_path`` as Layer.save_matte does
    (temporary file + rename). With ``skip_existing`` an ``output_path`` that exists is left
    alone (status "skipped") and the input is not read. Returns a FrameResult with frame -1
    (extract_sequence fills in the frame number).
    """
    return _extract(-1, input_path, layer, [(output_path, mattes)], nthreads, skip_existing)[0]


def _extract(frame, input_path, layer, outputs, nthreads, skip_existing):
    """The FrameResults of one frame's outputs [(path, mattes)], from one read of the layer."""
    start = time.perf_counter()
    todo = [(o, m) for o, m in outputs if not (skip_existing and os.path.exists(o))]
    results = {o: FrameResult(frame, str(input_path), str(o), "skipped") for o, _ in outputs}
    try:
        if todo:
            L = _idmatte.open(input_path).layer(layer)
            if len(todo) > 1:
                L.ranks(nthreads=nthreads)  # decoded once, every matte from the cache
            for o, m in todo:
                L.save_matte(m, o, nthreads=nthreads)
                results[o] = FrameResult(frame, str(input_path), str(o), "written", "",
                                         time.perf_counter() - start)
        status, message = "written", ""
    except (_idmatte.Error, OSError) as e:
        status, message = "failed", str(e)
    except Exception as e:  # a frame must never take the batch down
        status, message = "failed", f"{input_path}: {type(e).__name__}: {e}"
    if status == "failed":  # what the failure left unwritten is failed with its message
        for o, _ in todo:
            if results[o].status != "written":
                results[o] = FrameResult(frame, str(input_path), str(o), "failed", message,
                                         time.perf_counter() - start)
    return [results[o] for o, _ in outputs]


def _check_mattes(mattes, what):
    """A matte list as every frame takes it: list text or a list of entries (a Selection gives
    its entries: it was resolved against one file, the frames are others)."""
    if isinstance(mattes, _idmatte.Selection):
        return list(mattes.entries)
    if isinstance(mattes, str):
        _idmatte.parse_list(mattes)  # bad list text fails here, not once per frame
        return mattes
    if isinstance(mattes, (list, tuple)):
        _idmatte.format_list(list(mattes))  # checks that every item is a str
        return list(mattes)
    raise TypeError(f"extract_sequence: {what} must be list text, a list of entries or a "
                    f"Selection, got {type(mattes).__name__}")


def _check_pattern(p, what):
    if not isinstance(p, (str, os.PathLike)):
        raise TypeError(f"extract_sequence: {what} must be a path pattern, got {type(p).__name__}")
    # Absolute before anything leaves this process: a Dask worker runs in another folder.
    return os.path.abspath(os.fspath(p))


def _outputs(mattes, out_pattern):
    """[(output PathPattern, mattes)]: one pair, or one per item of a mapping."""
    if isinstance(mattes, Mapping):
        if out_pattern is not None:
            raise TypeError("extract_sequence: give out_pattern or a mapping {out_pattern: "
                            "mattes}, not both")
        if not mattes:
            raise _idmatte.UsageError("extract_sequence: the mapping of outputs is empty")
        pairs = [(_check_pattern(o, "an output pattern"), _check_mattes(m, f"mattes of {o}"))
                 for o, m in mattes.items()]
    else:
        if out_pattern is None:
            raise TypeError("extract_sequence: out_pattern is missing (or give mattes as a "
                            "mapping {out_pattern: mattes})")
        pairs = [(_check_pattern(out_pattern, "out_pattern"), _check_mattes(mattes, "mattes"))]
    paths = [o for o, _ in pairs]
    if len(set(paths)) != len(paths):
        raise _idmatte.UsageError("extract_sequence: two outputs have the same pattern")
    return [(_idmatte.PathPattern(o), m) for o, m in pairs]


def _frame_list(frames, inputs):
    # The core resolves frames as the CLI's batch does (None: the frames on disk).
    return _idmatte.sequence_frames(inputs, frames)


def extract_sequence(pattern, frames, layer, mattes, out_pattern=None, client=None, *,
                     max_workers=None, progress=None, skip_existing=False):
    """Extract mattes from every frame of a sequence, as the CLI's batch does.

    pattern / out_pattern: sequence paths with a frame token (``shot.####.exr``, ``%04d``; see
        idmatte.PathPattern), made absolute here (workers may run elsewhere). No output may be the
        input: an input is never overwritten.
    frames: an iterable of ints or a range string such as ``"1-240"``, resolved by
        idmatte.sequence_frames as the CLI resolves ``--frames``; None: the frames of the files
        on disk that match ``pattern``.
    layer: the layer name (exact or an unambiguous suffix, as File.layer takes).
    mattes: list text (str), a list of entries or a Selection (its entries), as Layer.matte
        takes; or a mapping {out_pattern: mattes} for several mattes from one read of each
        frame (then out_pattern is not given).
    client: a ``dask.distributed.Client``: each frame becomes a task on its cluster (workers
        must be able to import idmatte and reach the paths). None: frames run here on a thread
        pool of ``max_workers`` threads (default: the number of CPUs), each frame single
        threaded; the GIL is released during the C++ work, so the threads run in parallel.
    progress: optional callable, called with each FrameResult as it completes (local runs).
    skip_existing: leave outputs that exist alone (status "skipped", as the CLI's
        ``--no-clobber``); a frame whose outputs all exist is not read.

    Returns a SequenceReport: one FrameResult per frame and output, in the order of ``frames``
    (then of the outputs). A frame that fails is reported with its message and leaves no file;
    the others are written. Bad usage (malformed frames or list text, wrong types, a pattern
    without a frame token for several frames, an output pattern equal to the input's, no
    files on disk for frames=None) raises before any frame runs.
    """
    if not isinstance(layer, str):
        raise TypeError(f"extract_sequence: layer must be a str, got {type(layer).__name__}")
    outputs = _outputs(mattes, out_pattern)
    inputs = _idmatte.PathPattern(_check_pattern(pattern, "pattern"))
    frame_list = _frame_list(frames, inputs)
    for out, _ in outputs:
        if len(frame_list) > 1 and not out.has_frame:
            raise _idmatte.UsageError(
                f"{out.text}: every frame would write this one file: add a frame token "
                "(####, %04d or @@@@)")
        if out.text == inputs.text:
            raise _idmatte.UsageError(f"{out.text}: the output pattern is the input pattern")
    jobs = [(f, inputs.at(f), [(o.at(f), m) for o, m in outputs]) for f in frame_list]
    if not jobs:
        return SequenceReport()
    if client is not None:
        return _run_on_dask(client, jobs, layer, skip_existing)

    workers = max_workers or os.cpu_count() or 1
    workers = max(1, min(workers, len(jobs)))
    nthreads = 1 if workers > 1 else 0  # parallel over frames, not inside each one
    results = {}
    with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="idmatte-frame") as pool:
        futures = [pool.submit(_extract, f, i, layer, outs, nthreads, skip_existing)
                   for f, i, outs in jobs]
        for fut in as_completed(futures):
            results[fut] = fut.result()  # _extract reports failures instead of raising
            if progress is not None:
                for r in results[fut]:
                    progress(r)
    return SequenceReport(r for fut in futures for r in results[fut])


def _run_on_dask(client, jobs, layer, skip_existing):
    futures = client.map(
        _extract,
        [f for f, _, _ in jobs],
        [i for _, i, _ in jobs],
        [layer] * len(jobs),
        [outs for _, _, outs in jobs],
        [0] * len(jobs),
        [skip_existing] * len(jobs),
        pure=False,
    )
    report = SequenceReport()
    for (frame, inp, outs), fut in zip(jobs, futures):
        try:
            report.extend(fut.result())
        except Exception as e:  # the task itself died (worker lost, cannot import idmatte...)
            report.extend(FrameResult(frame, inp, o, "failed",
                                      f"{inp}: dask task failed: {type(e).__name__}: {e}")
                          for o, _ in outs)
    return report
