#!/usr/bin/env python3
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Two Python threads extracting at once against one thread doing both calls.

Layer.matte() releases the GIL (tests/python/test_api_threads.py checks that Python runs during
a call), so two threads should take about half the time of one doing both: ratio 0.5; holding
the GIL gives 1.0 or more. The same ratio is measured, in the same run, for hashlib.sha256, which
is known to release the GIL: on a shared machine that ratio says how much of a second core
there was to get.

Usage: PYTHONPATH=build/python /usr/bin/python3 bench/bench_threads.py [--attempts 5]
"""

import argparse
import hashlib
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

import idmatte

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "support"))
import idmatte_reference as ref  # noqa: E402


def ratio(work, *args):
    """Wall time of two threads doing `work` at once over doing it twice in a row."""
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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--attempts", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        path = ref.write_noise_layer(Path(d) / "big.exr")  # test_api_threads.py's layer
        layer = idmatte.open(str(path)).layer()
        layer.ranks()
        selection = layer.select(["obj1??"])
        data = os.urandom(64 << 20)
        print("attempt  matte 2 threads / 1  sha256 2 threads / 1 (the machine's parallelism)")
        for i in range(args.attempts):
            ours = ratio(lambda: [layer.matte(selection, nthreads=1) for _ in range(2)])
            reference = ratio(lambda: [hashlib.sha256(data).digest() for _ in range(3)])
            print(f"{i + 1:7}  {ours:20.2f}  {reference:20.2f}")


if __name__ == "__main__":
    main()
