# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Batch jobs over frame sequences: locally on a thread pool, or on a Dask cluster.

    from idmatte import jobs
    report = jobs.extract_sequence("shot.####.exr", "1-240", "CryptoObject",
                                   ["bunny1:*"], "matte.####.exr")
    report.failed          # [FrameResult(frame=17, status='failed', message='...'), ...]

    from dask.distributed import Client
    report = jobs.extract_sequence(..., client=Client("scheduler:8786"))

    g = nodes.Graph.load("comp.json")           # or the path itself
    report = jobs.graph_sequence(g, "1-240", "out.####.exr")   # the same, for a node graph

Each frame is independent: one that fails (missing, truncated, no such layer) is reported and
the others go on. Outputs are written to a temporary name and renamed, so a frame is either
written completely or not at all, and an input is never overwritten. Dask is optional
(``pip install idmatte[dask]``); without a client nothing imports it.
"""

import functools
import os
import time
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass

from . import _idmatte

__all__ = ["FrameResult", "SequenceReport", "extract_frame", "extract_sequence", "graph_sequence"]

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
    return _extract(-1, input_path, [(output_path, mattes)], nthreads, layer=layer,
                    skip_existing=skip_existing)[0]


def _extract(frame, input_path, outputs, nthreads, *, layer, skip_existing):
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
    progress: optional callable, called with each FrameResult as its frame completes (on Dask,
        as the results are gathered, in frame order).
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
    _check_outputs(outputs, inputs, frame_list)
    jobs = [(f, inputs.at(f), [(o.at(f), m) for o, m in outputs]) for f in frame_list]
    work = functools.partial(_extract, layer=layer, skip_existing=skip_existing)
    return _run_frames(work, jobs, client, max_workers, progress)


def _check_outputs(outputs, inputs, frame_list):
    """Usage errors of output patterns, before any frame runs: one file for several frames, or
    an output pattern that is the input's."""
    for out, _ in outputs:
        if len(frame_list) > 1 and not out.has_frame:
            raise _idmatte.UsageError(
                f"{out.text}: every frame would write this one file: add a frame token "
                "(####, %04d or @@@@)")
        if out.text == inputs.text:
            raise _idmatte.UsageError(f"{out.text}: the output pattern is the input pattern")


def _run_frames(work, jobs, client, max_workers, progress):
    """The one frame loop of every sequence job: ``work(frame, input, outputs, nthreads)``
    (a FrameResult per output, never raising for a bad frame) for each job (frame, input,
    outputs), on Dask when ``client`` is given (``work`` must pickle: a module-level function
    or a functools.partial of one), else on a local thread pool. Progress is called with each
    FrameResult as its frame completes. Returns the SequenceReport in the order of ``jobs``."""
    if not jobs:
        return SequenceReport()
    if client is not None:
        return _run_on_dask(client, work, jobs, progress)
    workers = max_workers or os.cpu_count() or 1
    workers = max(1, min(workers, len(jobs)))
    nthreads = 1 if workers > 1 else 0  # parallel over frames, not inside each one
    results = {}
    with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="idmatte-frame") as pool:
        futures = [pool.submit(work, f, i, outs, nthreads) for f, i, outs in jobs]
        for fut in as_completed(futures):
            results[fut] = fut.result()  # work reports failures instead of raising
            if progress is not None:
                for r in results[fut]:
                    progress(r)
    return SequenceReport(r for fut in futures for r in results[fut])


def _run_on_dask(client, work, jobs, progress):
    futures = client.map(work, [f for f, _, _ in jobs], [i for _, i, _ in jobs],
                         [outs for _, _, outs in jobs], [0] * len(jobs), pure=False)
    report = SequenceReport()
    for (frame, inp, outs), fut in zip(jobs, futures):
        try:
            results = fut.result()
        except Exception as e:  # the task itself died (worker lost, cannot import idmatte...)
            results = [FrameResult(frame, inp, o, "failed",
                                   f"{inp}: dask task failed: {type(e).__name__}: {e}")
                       for o, _ in outs]
        report.extend(results)
        if progress is not None:
            for r in results:
                progress(r)
    return report


def _graph_handle(graph):
    """The compiled graph a frame evaluates: the one given (a local run shares it between
    threads, each frame in its own context), or rebuilt from (JSON text, absolute folder) in a
    Dask worker's process."""
    if isinstance(graph, tuple):
        text, base_dir = graph
        return _idmatte._nodes.Graph.from_json(text, base_dir)
    return graph


def _graph_frame(frame, source, outputs, nthreads, *, graph, skip_existing):
    """The FrameResults of one frame of a graph: each output [(path, node name)] written from
    the node evaluated in the frame's context (Graph.write: atomic, never over a source)."""
    results = []
    try:
        g = _graph_handle(graph)
    except Exception as e:  # a graph that cannot be rebuilt fails every output of the frame
        return [FrameResult(frame, source, str(o), "failed", f"{source}: {e}") for o, _ in outputs]
    for path, name in outputs:
        start = time.perf_counter()
        if skip_existing and os.path.exists(path):
            results.append(FrameResult(frame, source, str(path), "skipped"))
            continue
        try:
            g.write(path, name, frame, nthreads)
            status, message = "written", ""
        except (_idmatte.Error, OSError) as e:
            status, message = "failed", str(e)
        except Exception as e:  # a frame must never take the batch down
            status, message = "failed", f"{source}: {type(e).__name__}: {e}"
        results.append(FrameResult(frame, source, str(path), status, message,
                                   time.perf_counter() - start))
    return results


def _graph_outputs(graph, out_pattern, node):
    """[(output PathPattern, node name)]: one pair, or one per item of a mapping
    {out_pattern: node name}; every name checked against the graph."""
    if isinstance(out_pattern, Mapping):
        if node is not None:
            raise TypeError("graph_sequence: give node or a mapping {out_pattern: node}, not both")
        if not out_pattern:
            raise _idmatte.UsageError("graph_sequence: the mapping of outputs is empty")
        pairs = list(out_pattern.items())
    else:
        pairs = [(out_pattern, node if node is not None else graph.output)]
    out = []
    for pattern, name in pairs:
        if not isinstance(name, str):
            raise TypeError(f"graph_sequence: a node name must be a str, got {type(name).__name__}")
        graph[name]  # idmatte.UsageError naming the nodes there are
        out.append((_idmatte.PathPattern(_check_pattern(pattern, "an output pattern")), name))
    if len({o.text for o, _ in out}) != len(out):
        raise _idmatte.UsageError("graph_sequence: two outputs have the same pattern")
    return out


def _check_graph_outputs(handle, outputs, frame_list):
    """Each output checked on the first frame from the node's layout, before any pixel is
    computed (Graph::check_write: a format that cannot hold the channels, a source as an
    output); a missing or damaged source is left to that frame to report."""
    if not frame_list:
        return
    frame = frame_list[0]
    for out, name in outputs:
        try:
            handle.check_write(out.at(frame), name, frame)
        except (_idmatte.UsageError, _idmatte.OutputError) as e:
            raise _idmatte.UsageError(str(e)) from None
        except _idmatte.Error:
            pass


def graph_sequence(graph, frames, out_pattern, client=None, *, node=None, max_workers=None,
                   progress=None, skip_existing=False):
    """Evaluate a node graph over a sequence and write each frame, as ``idmatte --graph
    comp.json --frames ... -o out.####.exr`` does, locally or on Dask (extract_sequence's
    frame loop: the same workers, progress, reports and failure handling).

    graph: an idmatte.nodes.Graph or the path of a graph file. Its sequence is the first
        CryptoSource file with a frame token (Graph.frame_pattern); a graph without one is a
        usage error. Locally one graph serves every frame, each evaluated in its own
        nodes.Context (so frames share nothing but the caches); a Dask task rebuilds it from
        its JSON with absolute paths.
    frames: as extract_sequence (None: the frames of the sequence's files on disk).
    out_pattern: the output path with a frame token (made absolute), written from ``node``
        (default: the graph's output); or a mapping {out_pattern: node name}.
    Each output is written atomically (Graph.write: with the ``idmatte/graph`` provenance
    header) and never over a source file. Returns a SequenceReport (one FrameResult per frame
    and output). Bad usage raises before any frame runs, and so does an output the node's
    layout on the first frame shows cannot be written (more channels than its format holds):
    nothing is computed for it.
    """
    from . import nodes

    if isinstance(graph, (str, os.PathLike)):
        graph = nodes.Graph.load(os.path.abspath(os.fspath(graph)))
    if not isinstance(graph, nodes.Graph):
        raise TypeError(f"graph_sequence: graph must be a nodes.Graph or a path, got "
                        f"{type(graph).__name__}")
    graph.check()
    outputs = _graph_outputs(graph, out_pattern, node)
    if not graph.frame_pattern:
        raise _idmatte.UsageError("graph_sequence: the graph reads no sequence (no CryptoSource "
                                  "file has a frame token such as ####)")
    inputs = _idmatte.PathPattern(os.path.abspath(graph.frame_pattern))
    frame_list = _frame_list(frames, inputs)
    _check_outputs(outputs, inputs, frame_list)
    _check_graph_outputs(graph._g, outputs, frame_list)
    handle = graph._g
    if client is not None:  # what crosses to another process: text and absolute paths
        handle = (handle.to_json(), os.path.abspath(handle.base_dir or "."))
    jobs = [(f, inputs.at(f), [(o.at(f), n) for o, n in outputs]) for f in frame_list]
    work = functools.partial(_graph_frame, graph=handle, skip_existing=skip_existing)
    return _run_frames(work, jobs, client, max_workers, progress)
