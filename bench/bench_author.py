#!/usr/bin/env python3
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Authoring speed (issue 21), as ratios against a baseline measured in the same run:

  merge    read two 1080p depth-6 layers, merge them, write the result (write_layers)
           against reading both and writing one through the same path       goal <= 1.5x
  encrypt  read one layer, encrypt a roto matte, write the result
           against reading it and writing it                                goal <= 1.3x

Inputs come from bench/inputs.py (numpy + OpenImageIO, never idmatte): 1,536 and 211 discs.
Every timing clears idmatte's cache first, so each read decodes the file; the best of
--repeat runs of each is kept, baseline and operation alternating.

    PYTHONPATH=build/python /usr/bin/python3 bench/bench_author.py [--workdir DIR] [--repeat 5]
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import inputs  # noqa: E402

import idmatte  # noqa: E402

LAYER = "CryptoObject"


def layer(path):
    L = idmatte.open(str(path)).layer(LAYER)
    L.ranks()  # decoded now (and cached), as a merge or encrypt does
    return L


def timed(fn):
    idmatte.clear_cache()
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workdir", default="/tmp/idmatte_bench_author")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    work = Path(args.workdir)
    work.mkdir(parents=True, exist_ok=True)
    a_path, b_path = work / "a_1536.exr", work / "b_211.exr"
    for path, n in ((a_path, 1536), (b_path, 211)):
        if not path.exists():
            inputs.write_input(path, "1080p", n)
    out = work / "out.exr"
    w, h = 1920, 1080
    roto = np.clip((np.arange(w)[None, :] - 600) / 300.0, 0, 1).astype(np.float32) * np.ones((h, 1), np.float32)

    def read_both_write_one():
        a, _ = layer(a_path), layer(b_path)
        idmatte.write_layers(out, [a])

    def merge():
        idmatte.write_layers(out, [idmatte.merge(layer(a_path), layer(b_path))])

    def read_write():
        idmatte.write_layers(out, [layer(a_path)])

    def encrypt():
        idmatte.write_layers(out, [layer(a_path).encrypt("roto", roto)])

    best = {}
    for _ in range(args.repeat):
        for name, fn in (("baseline_merge", read_both_write_one), ("merge", merge),
                         ("baseline_encrypt", read_write), ("encrypt", encrypt)):
            best[name] = min(best.get(name, float("inf")), timed(fn))
    for name, s in best.items():
        print(f"{name:18s} {s * 1000:8.1f} ms")
    merge_ratio = best["merge"] / best["baseline_merge"]
    encrypt_ratio = best["encrypt"] / best["baseline_encrypt"]
    print(f"merge   / (read both + write one): {merge_ratio:.2f}x  (goal <= 1.5x)")
    print(f"encrypt / (read one + write one):  {encrypt_ratio:.2f}x  (goal <= 1.3x)")


if __name__ == "__main__":
    main()
