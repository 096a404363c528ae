#!/usr/bin/env python3
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Benchmark of the node engine (issue 20): regions computed upstream, and graph sequences.

1. Region vs whole frame: a UHD graph CryptoSource -> Keyer -> MatteGrade -> ColorConvert,
   evaluated over a 256x256 region and over the whole frame, each from cold caches (the node
   result cache and the core's ranks cache cleared before every run, so the file is read and
   the ranks decoded each time: only what the region needs for the region). Goal: the region
   costs <= 1/10 of the whole frame. Also printed: the same with the ranks cache warm. Run on
   the sampler's scanline file (one row per block: the region's rows are decompressed whole,
   every channel) and on the same file tiled 64x64 (only the region's tiles).
2. Graph sequence: `idmatte --graph comp.json --frames 1-24 -o out.####.exr` at --threads 1
   and 2; the frame loop's time from the batch's summary line (no process start-up). Goal:
   2 threads >= 1.8x over 1.
Every number is measured in this run (no stored baseline); ratios are printed.

    PYTHONPATH=build/python /usr/bin/python3 bench/bench_engine.py [--repeat 5] [--frames 24]
"""

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

import idmatte
from idmatte import nodes

REPO = Path(__file__).resolve().parents[1]


def scene(width, height, frame=1, samples=1):
    # Discs in a grid over a ground plane, drifting per frame: every frame differs.
    objects = [{"name": "set:ground", "z": 9.0, "color": [0.2, 0.4, 0.1],
                "shape": {"type": "rect", "min": [0, height * 0.7], "max": [width, height]}}]
    columns, rows = 16, 9
    for i in range(columns * rows):
        cx = (i % columns + 0.5) * width / columns + 3 * frame
        cy = (i // columns + 0.5) * height / rows
        objects.append({"name": f"char{i % 4}:obj{i}", "z": float(i % 5),
                        "color": [0.3 + 0.004 * i, 0.5, 0.8 - 0.004 * i],
                        "shape": {"type": "disc", "center": [cx, cy],
                                  "radius": 0.4 * height / rows}})
    return {"version": 1, "width": width, "height": height, "samples": samples, "seed": frame,
            "objects": objects}


def median_ms(fn, repeat, before=None):
    times = []
    for _ in range(repeat):
        if before:
            before()
        t = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times)


def uhd_files(work):
    """The UHD render as the sampler writes it (scanlines, zips: one row per block), and the
    same pixels and header tiled 64x64 (zip), as renderers that write tiles do."""
    path, tiled = work / "uhd.exr", work / "uhd_tiled.exr"
    if not path.exists():
        idmatte.render(scene(3840, 2160), str(path))
    if not tiled.exists():
        import OpenImageIO as oiio

        buf = oiio.ImageBuf(str(path))
        buf.set_write_tiles(64, 64)
        buf.specmod().attribute("compression", "zip")
        if not buf.write(str(tiled)):
            sys.exit(f"cannot write {tiled}: {buf.geterror()}")
    return {"scanline": path, "tiled": tiled}


def region_bench(path, repeat):
    src = nodes.CryptoSource(file=str(path), layer="CryptoObject", name="src")
    key = nodes.Keyer(src, name="key", matte_list="char1:*")
    grade = nodes.MatteGrade(src, key, name="grade",
                             transform={"type": "cdl", "slope": [1.2, 1.0, 0.8]})
    view = nodes.ColorConvert(grade, name="view", src="scene_linear", display="sRGB")
    whole, region = nodes.Context(), nodes.Context(roi=(1792, 952, 2048, 1208))

    def cold():
        nodes.clear_cache()
        idmatte.clear_cache()

    out = {}
    out["whole_cold_ms"] = median_ms(lambda: view.evaluate(whole), repeat, cold)
    out["region_cold_ms"] = median_ms(lambda: view.evaluate(region), repeat, cold)
    view.evaluate(whole)  # the ranks decoded once, then only node results cleared
    out["whole_warm_ranks_ms"] = median_ms(lambda: view.evaluate(whole), repeat, nodes.clear_cache)
    out["region_warm_ranks_ms"] = median_ms(lambda: view.evaluate(region), repeat,
                                            nodes.clear_cache)
    return out


def sequence_bench(work, frames, repeat, binary):
    seq = work / "seq"
    if not (seq / f"shot.{frames:04d}.exr").exists():
        seq.mkdir(exist_ok=True)
        for f in range(1, frames + 1):
            (seq / f"scene.{f:04d}.json").write_text(json.dumps(scene(960, 540, f)))
        subprocess.run([binary, "-q", "--render", seq / "scene.####.json", "--frames",
                        f"1-{frames}", "-o", seq / "shot.####.exr"], check=True)
    comp = seq / "comp.json"
    comp.write_text(json.dumps({"version": 1, "nodes": [
        {"name": "src", "type": "CryptoSource",
         "params": {"file": "shot.####.exr", "layer": "CryptoObject"}},
        {"name": "key", "type": "Keyer", "inputs": {"source": "src"},
         "params": {"matte_list": "char1:*"}},
        {"name": "grade", "type": "MatteGrade", "inputs": {"image": "src", "matte": "key"},
         "params": {"transform": {"type": "cdl", "slope": [1.2, 1.0, 0.8]}}}],
        "output": "grade"}))
    out = work / "out"
    loop = {}
    for threads in (1, 2):
        best = None
        for _ in range(repeat):
            shutil.rmtree(out, ignore_errors=True)
            out.mkdir()
            p = subprocess.run([binary, "-v", "--graph", comp, "--frames", f"1-{frames}",
                                "--threads", str(threads), "-o", out / "m.####.exr"],
                               capture_output=True, text=True, check=True)
            m = re.search(r"([0-9.]+) s, [0-9.]+ frames/s", p.stderr)
            if not m:
                sys.exit(f"no summary line in: {p.stderr}")
            best = float(m.group(1)) if best is None else min(best, float(m.group(1)))
        loop[threads] = best
    return {"loop_1_thread_s": loop[1], "loop_2_threads_s": loop[2]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--workdir", default="/tmp/idmatte_bench_engine")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--frames", type=int, default=24)
    ap.add_argument("--binary", default=str(Path(os.environ.get("IDMATTE_BUILD",
                                                                 REPO / "build")) / "bin/idmatte"))
    ap.add_argument("--json")
    args = ap.parse_args()
    work = Path(args.workdir)
    work.mkdir(parents=True, exist_ok=True)

    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    results = {}
    for layout, path in uhd_files(work).items():
        r = region_bench(path, args.repeat)
        results[layout] = r
        print(f"UHD CryptoSource -> Keyer -> MatteGrade -> ColorConvert, {layout} file, "
              f"medians of {args.repeat}")
        print(f"  cold caches:  whole {r['whole_cold_ms']:8.1f} ms   256x256 "
              f"{r['region_cold_ms']:7.1f} ms   ratio {r['region_cold_ms'] / r['whole_cold_ms']:.3f}"
              "  (goal <= 0.100)")
        print(f"  ranks cached: whole {r['whole_warm_ranks_ms']:8.1f} ms   256x256 "
              f"{r['region_warm_ranks_ms']:7.1f} ms   ratio "
              f"{r['region_warm_ranks_ms'] / r['whole_warm_ranks_ms']:.3f}")
    # A scanline block holds whole rows of every channel: a region of 256 of the 2160 rows
    # decompresses 256/2160 = 0.119 of the file whatever its width: a floor for the reading,
    # not for the ratio (the whole frame also pays its grade and display conversion per pixel).
    print("  (scanline file: the region's rows are 256/2160 = 0.119 of the decompression)")
    s = sequence_bench(work, args.frames, max(1, args.repeat // 2), args.binary)
    print(f"--graph over {args.frames} frames of 960x540 (frame loop, best of runs): "
          f"1 thread {s['loop_1_thread_s']:.2f} s, 2 threads {s['loop_2_threads_s']:.2f} s, "
          f"speed-up {s['loop_1_thread_s'] / s['loop_2_threads_s']:.2f}x  (goal >= 1.8x)")
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps({**results, **s}, indent=1))


if __name__ == "__main__":
    main()
