# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The heavy calls release the GIL: Python threads run while C++ works, and threads extracting
at once get the same mattes. (How much faster two threads are is bench/bench_threads.py's to
measure: a speed-up is a timing, and a shared 2-core machine often has no second core to give.)

The check below compares the main thread's longest stall with the length of one call, and is
retried a few times; a real regression (the GIL held) fails every attempt."""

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
    path = truth.write_noise_layer(tmp_path_factory.mktemp("big") / "big.exr")
    layer = idmatte.open(str(path)).layer()
    layer.ranks()  # decode now, so the timings below measure only the kernels
    selection = layer.select(["obj1??"])  # 100 ids: the binary-search kernel
    assert len(selection) == 100
    return layer, selection


def run_mattes(layer, selection, calls):
    for _ in range(calls):
        layer.matte(selection, nthreads=1)  # the calling thread only: no pool to hide behind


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
