#!/usr/bin/python3
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Batch extraction throughput of the `idmatte` command.

Renders a sequence with the built-in sampler (`idmatte --render`, 3 layers: CryptoObject,
CryptoMaterial, CryptoAsset), then measures frames per second for
  - one matte per frame, and
  - three mattes of one layer in one chain (one read, three outputs),
at 1 and 2 threads, and prints the ratios against the goals of issue 4:
  2 threads / 1 thread  >= 1.8x      three-output chain / single output  < 1.3x (time)
Every number is measured in this run (no stored baseline).

    /usr/bin/python3 bench/bench_cli.py                 # 100 frames of 1920x1080
    /usr/bin/python3 bench/bench_cli.py --frames 10     # quicker
"""

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def scene(frame, width, height, samples):
    # Twelve discs in four namespaces (assets) and three materials, drifting per frame, over a
    # ground plane: every layer has several names and every frame differs.
    objects = []
    for i in range(12):
        objects.append({
            "name": f"char{i % 4}:obj{i}", "material": f"mat{i % 3}", "z": float(i % 5),
            "color": [0.2 + 0.05 * i, 0.5, 0.8 - 0.05 * i],
            "shape": {"type": "disc", "radius": height / 9,
                      "center": [(width / 13) * (i + 1) + 4 * frame, height * (0.25 + 0.04 * (i % 7))]},
        })
    objects.append({"name": "set:ground", "material": "dirt", "z": 10.0,
                    "shape": {"type": "rect", "min": [0, height * 0.65], "max": [width, height]}})
    return {"version": 1, "width": width, "height": height, "samples": samples, "seed": frame,
            "objects": objects}


def run(cmd, timeout):
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(map(str, cmd))}\n{p.stderr}")
    return dt, p.stderr


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--width", type=int, default=1920)
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--samples", type=int, default=4, help="samples per pixel of the render")
    ap.add_argument("--repeat", type=int, default=1, help="runs per measurement (best is kept)")
    ap.add_argument("--build", default=os.environ.get("IDMATTE_BUILD", str(REPO / "build")))
    ap.add_argument("--workdir", help="keep the sequence here (default: a temporary folder)")
    ap.add_argument("--timeout", type=float, default=3600)
    args = ap.parse_args()

    binary = Path(args.build) / "bin" / "idmatte"
    if not binary.exists():
        sys.exit(f"{binary} not found: build first or pass --build")
    work = Path(args.workdir) if args.workdir else Path(tempfile.mkdtemp(prefix="idmatte-bench-"))
    work.mkdir(parents=True, exist_ok=True)
    n = args.frames
    frames = f"1-{n}"
    try:
        for f in range(1, n + 1):
            (work / f"scene.{f:04d}.json").write_text(json.dumps(scene(f, args.width, args.height,
                                                                         args.samples)))
        seq = work / "shot.####.exr"
        missing = [f for f in range(1, n + 1) if not (work / f"shot.{f:04d}.exr").exists()]
        if missing:
            print(f"rendering {n} frames of {args.width}x{args.height}, {args.samples} spp ...",
                  flush=True)
            dt, _ = run([binary, "-q", "--render", work / "scene.####.json", "--frames", frames,
                         "-o", seq], args.timeout)
            print(f"  render: {dt:.1f} s ({n / dt:.2f} frames/s)")
        out = work / "out"

        loop_fps = {}

        def measure(threads, chain):
            """Frames/s of the whole process (the goal's figure), best of the runs; also keeps
            the frame loop's own rate, from the batch's summary line (no start-up or exit)."""
            best, best_loop = None, None
            for _ in range(args.repeat):
                shutil.rmtree(out, ignore_errors=True)
                out.mkdir()
                dt, err = run([binary, seq, "--frames", frames, "--threads", str(threads),
                               "--layer", "CryptoObject"] + chain, args.timeout)
                best = dt if best is None else min(best, dt)
                m = re.search(r"([0-9.]+) s, [0-9.]+ frames/s", err)
                if m:
                    loop = float(m.group(1))
                    best_loop = loop if best_loop is None else min(best_loop, loop)
            loop_fps[(threads, tuple(chain))] = n / best_loop if best_loop else None
            return n / best

        one = ["--matte", "obj1, obj5", "-o", out / "a.####.exr"]
        three = one + ["--matte", "obj2*", "-o", out / "b.####.exr",
                       "--matte", "ground, obj0", "-o", out / "c.####.exr"]
        fps = {}
        for threads in (1, 2):
            for label, chain in (("1 matte", one), ("3 mattes", three)):
                fps[(threads, label)] = measure(threads, chain)
                print(f"  {label:8s} threads={threads}: {fps[(threads, label)]:7.2f} frames/s",
                      flush=True)
        print()
        for label, chain in (("1 matte", one), ("3 mattes", three)):
            r = fps[(2, label)] / fps[(1, label)]
            print(f"speed-up 1 -> 2 threads, {label}: {r:.2f}x  (goal >= 1.8x) "
                  f"{'ok' if r >= 1.8 else 'MISSED'}")
            l1, l2 = loop_fps[(1, tuple(chain))], loop_fps[(2, tuple(chain))]
            if l1 and l2:
                print(f"  the frame loop alone (the process without its start-up and exit): "
                      f"{l2 / l1:.2f}x ({l1:.1f} -> {l2:.1f} frames/s)")
        for threads in (1, 2):
            r = fps[(threads, "1 matte")] / fps[(threads, "3 mattes")]
            print(f"cost of 3 outputs vs 1, threads={threads}: {r:.2f}x  (goal < 1.3x) "
                  f"{'ok' if r < 1.3 else 'MISSED'}")
    finally:
        if not args.workdir:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
