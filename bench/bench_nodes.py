#!/usr/bin/env python3
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Benchmark of the nodes' re-evaluation after an edit, on a rendered 1080p layer.

1. Keyer: evaluate() after a list change (or a pick) re-runs only the matte kernel on the
   cached ranks and assembles RGBA. Goal < 8 ms. Baseline of the same run: Layer.matte() on the
   same loaded layer (the core kernel plus the hand-over to numpy), and a copy of one 1080p RGBA
   float image (memory bandwidth).
2. MatteGrade: evaluate() after a slider change (a new CDL slope) re-runs only the grade
   (a new processor, the OCIO CPU processor on the pixels inside the matte, the mix).
   Goal < 40 ms. Baseline: the same grade with no pixel inside the matte (the fixed cost: copy
   of the input, processor build) and OCIO on every pixel (no matte).

Usage:
  PYTHONPATH=build/python /usr/bin/python3 bench/bench_nodes.py [--workdir /tmp/idmatte_bench]
      [--repeat 15] [--json out.json]
Times are medians of --repeat runs, in milliseconds.
"""

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import idmatte
from idmatte import nodes

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_python import HEIGHT, WIDTH, bench_scene  # noqa: E402  (the same frame)

# bench_python's frame of discs, fewer and larger (336 objects), 4 samples a pixel.
COLUMNS, ROWS = 24, 14


def median_ms(fn, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--workdir", default="/tmp/idmatte_bench_nodes")
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--json")
    args = ap.parse_args()
    work = Path(args.workdir)
    work.mkdir(parents=True, exist_ok=True)
    path = work / "nodes_1080p.exr"
    if not path.exists():
        idmatte.render(bench_scene(COLUMNS, ROWS, samples=4), str(path))

    src = nodes.CryptoSource(file=str(path), layer="CryptoObject", name="src")
    key = nodes.Keyer(src, matte_list="obj_0010", name="key")
    key.evaluate()  # decode once; what follows re-evaluates
    names = [f"obj_{i:04d}" for i in range(0, COLUMNS * ROWS, 7)]
    state = {"i": 0}

    def list_change():
        state["i"] += 1
        key.params["matte_list"] = names[state["i"] % len(names)]
        key.evaluate()

    def pick_change():
        state["i"] += 1
        key.params["matte_list"] = ""
        key.pick(37 + 80 * (state["i"] % 20), 540)
        key.evaluate()

    layer = idmatte.open(str(path)).layer("CryptoObject")
    layer.matte("obj_0010")
    rgba = np.zeros((HEIGHT, WIDTH, 4), np.float32)
    results = {
        "keyer_list_change_ms": median_ms(list_change, args.repeat),
        "keyer_pick_ms": median_ms(pick_change, args.repeat),
        "baseline_layer_matte_ms": median_ms(
            lambda: layer.matte(names[state["i"] % len(names)]), args.repeat),
        "baseline_rgba_copy_ms": median_ms(lambda: rgba.copy(), args.repeat),
    }

    # Object names lose their namespace in CryptoObject (strip_namespaces): a tenth of them.
    key.params["matte_list"] = "obj_*0"
    grade = nodes.MatteGrade(src, key, name="grade",
                             transform={"type": "cdl", "slope": [1.1, 1.0, 0.9]})
    grade.evaluate()
    slope = {"v": 1.1}

    def slider(node):
        def run():
            slope["v"] += 0.001
            node.params["transform"] = {"type": "cdl", "slope": [slope["v"], 1.0, 0.9],
                                        "power": [1.05, 1.0, 0.95], "sat": 1.1}
            node.evaluate()
        return run

    empty_key = nodes.Keyer(src, matte_list="no_such_name", name="empty")
    empty_grade = nodes.MatteGrade(src, empty_key, name="fixed")
    everywhere = nodes.MatteGrade(src, name="everywhere")
    results.update({
        "grade_slider_ms": median_ms(slider(grade), args.repeat),
        "baseline_grade_nothing_in_matte_ms": median_ms(slider(empty_grade), args.repeat),
        "baseline_grade_every_pixel_ms": median_ms(slider(everywhere), args.repeat),
        "matte_fraction": float((key.evaluate()[:, :, 3] != 0).mean()),
    })
    print(f"1080p layer, {COLUMNS * ROWS} objects, depth 6; medians of {args.repeat} runs")
    print(f"  Keyer after a list change      {results['keyer_list_change_ms']:7.2f} ms  (goal < 8)")
    print(f"  Keyer after a pick             {results['keyer_pick_ms']:7.2f} ms")
    print(f"    baseline Layer.matte()       {results['baseline_layer_matte_ms']:7.2f} ms")
    print(f"    baseline RGBA copy           {results['baseline_rgba_copy_ms']:7.2f} ms")
    print(f"  MatteGrade after a slider      {results['grade_slider_ms']:7.2f} ms  (goal < 40; "
          f"{results['matte_fraction']:.0%} of pixels in the matte)")
    print(f"    baseline nothing in matte    {results['baseline_grade_nothing_in_matte_ms']:7.2f} ms")
    print(f"    baseline every pixel         {results['baseline_grade_every_pixel_ms']:7.2f} ms")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
