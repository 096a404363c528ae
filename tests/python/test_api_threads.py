# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The heavy calls release the GIL: Python threads run while C++ works, and two threads
extracting at once finish sooner than one after the other.

Timing on a shared 2-core machine is noisy, so each check compares against a generous bound
and is retried a few times; a real regression (the GIL held) fails every attempt."""

import hashlib
import os
import threading
import time

import numpy as np
import pytest

import idmatte
import idmatte_reference as truth

ATTEMPTS = 5


@pytest.fixture(scope="module")
def big_layer(tmp_path_factory):
    """A 1024x768 layer of 6 ranks over 2,000 names, loaded once (pixels kept by the Layer)."""
    from idmatte_reference import write_crypto_exr

    rng = np.random.default_rng(11)
    names = [f"obj{i}" for i in range(2000)]
    bits = np.array([truth.hash_name(n) for n in names], dtype=np.uint32)
    h, w, depth = 768, 1024, 6
    ids = bits[rng.integers(0, len(bits), size=(h, w, depth))]
    cov = np.full((h, w, depth), 1.0 / depth, dtype=np.float32)
    path = tmp_path_factory.mktemp("big") / "big.exr"
    write_crypto_exr(path, ids, cov, manifest={n: f"{b:08x}" for n, b in zip(names, bits)},
                     extra_attributes={"compression": "none"})
    layer = idmatte.open(str(path)).layer()
    layer.ranks()  # decode now, so the timings below measure only the kernels
    selection = layer.select(["obj1??"])  # 100 ids: the binary-search kernel
    assert len(selection) == 100
    return layer, selection


def run_mattes(layer, selection, calls):
    for _ in range(calls):
        layer.matte(selection, nthreads=1)  # the calling thread only: no pool to hide behind


def run_hashes(data, calls):
    for _ in range(calls):
        hashlib.sha256(data).digest()  # releases the GIL: the reference for "parallel"


def speedup_ratio(work, *args):
    """Wall time of two threads doing `work` at once over the time of doing it twice in a row."""
    t0 = time.perf_counter()
    work(*args)
    work(*args)
    sequential = time.perf_counter() - t0
    threads = [threading.Thread(target=work, args=args) for _ in range(2)]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return (time.perf_counter() - t0) / sequential


def test_two_threads_extract_faster_than_sequentially(big_layer):
    """Two threads calling matte() at once beat one thread doing both calls.

    Ideal is 0.5; holding the GIL gives >= 1. A machine shared with other jobs may have no
    second core to give (a cgroup share or a full run queue): each attempt first measures
    what two threads get from a reference that is known to release the GIL (hashlib), and
    attempts where even that gets no speed-up are inconclusive, not failures."""
    if (os.cpu_count() or 1) < 2:
        pytest.skip("needs 2 cores")
    layer, selection = big_layer
    data = os.urandom(64 << 20)
    results = []
    for _ in range(ATTEMPTS):
        reference = speedup_ratio(run_hashes, data, 3)
        ours = speedup_ratio(run_mattes, layer, selection, 2)
        results.append((round(ours, 2), round(reference, 2)))
        if ours < 0.8:
            return
    # Load comes and goes between measurements, so judge the best of each: holding the GIL
    # keeps ours >= ~1.0 in every attempt, whatever the reference got.
    best_ours = min(o for o, _ in results)
    best_reference = min(r for _, r in results)
    if best_ours < min(0.95, best_reference + 0.25):
        return
    if best_reference >= 0.8:
        pytest.skip(f"no parallelism available to measure (ours, reference): {results}")
    pytest.fail(f"two threads were never faster than sequential: (ours, reference) {results}")


def test_python_runs_during_a_long_call(big_layer):
    """While one thread is inside matte(), another keeps running Python code."""
    layer, selection = big_layer
    gaps = []
    for _ in range(ATTEMPTS):
        t0 = time.perf_counter()
        layer.matte(selection, nthreads=1)
        call = time.perf_counter() - t0

        done = threading.Event()

        def worker():
            run_mattes(layer, selection, 3)
            done.set()

        stamps = []
        th = threading.Thread(target=worker)
        th.start()
        while not done.is_set():
            stamps.append(time.perf_counter())
            time.sleep(0)  # a Python-level loop, needs the GIL every iteration
        th.join()
        longest = max(np.diff(stamps)) if len(stamps) > 1 else float("inf")
        gaps.append((longest, call))
        # Holding the GIL would stall this loop for a whole call at least.
        if longest < 0.5 * call:
            return
    pytest.fail(f"the main thread stalled during matte(): (longest gap, call) {gaps}")


def test_concurrent_results_are_correct(big_layer):
    layer, selection = big_layer
    want = layer.matte(selection)
    results = [None] * 4

    def work(i):
        results[i] = layer.matte(selection, nthreads=1 + i % 2)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in results:
        np.testing.assert_array_equal(r, want)
