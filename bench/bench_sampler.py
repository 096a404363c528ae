#!/usr/bin/env python3
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Throughput of the reference sampler: samples per second at 1 and 2 threads.

Generates a 1920x1080, 16 spp scene of ~200 objects (discs, rects, polygons; some transparent,
some moving, some defocused; 3 layers as always), renders it with
`idmatte --threads N --render scene.json -o out.exr` for N = 1 and 2, and prints samples/second
and the 2-thread / 1-thread scaling ratio measured in the same run. The time is the wall time of
the whole command (parse, render, EXR write), best of --repeat runs.

    python3 bench/bench_sampler.py [--idmatte build/bin/idmatte] [--repeat 2] [--threads 1,2]
"""

import argparse
import json
import math
import os
import random
import resource
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_CLI = os.path.join(os.environ.get("IDMATTE_BUILD", os.path.join(HERE, "..", "build")),
                           "bin", "idmatte")
WIDTH, HEIGHT, SPP, OBJECTS = 1920, 1080, 16, 200


def make_scene(seed=1):
    rng = random.Random(seed)  # the scene is the same every run, so runs compare
    objects = [{"name": "set:ground", "material": "ground", "z": 1000, "color": [0.3, 0.3, 0.3],
                "shape": {"type": "rect", "min": [0, 700], "max": [WIDTH, HEIGHT]}}]
    for i in range(OBJECTS - 1):
        asset = f"asset{i % 12}"
        o = {"name": f"{asset}:obj{i}", "material": f"mat{i % 17}", "z": rng.uniform(0, 100),
             "color": [rng.random(), rng.random(), rng.random()]}
        cx, cy, size = rng.uniform(0, WIDTH), rng.uniform(0, HEIGHT), rng.uniform(10, 120)
        kind = i % 3
        if kind == 0:
            o["shape"] = {"type": "disc", "center": [cx, cy], "radius": size}
        elif kind == 1:
            o["shape"] = {"type": "rect", "min": [cx - size, cy - size / 2],
                          "max": [cx + size, cy + size / 2]}
        else:
            n = rng.randint(3, 7)
            o["shape"] = {"type": "polygon", "points": [
                [cx + size * math.cos(2 * math.pi * k / n), cy + size * math.sin(2 * math.pi * k / n)]
                for k in range(n)]}
        if i % 5 == 0:
            o["opacity"] = 0.5
        if i % 7 == 0:
            o["motion"] = [rng.uniform(-30, 30), rng.uniform(-10, 10)]
        if i % 11 == 0:
            o["defocus"] = rng.uniform(1, 4)
        objects.append(o)
    return {"version": 1, "width": WIDTH, "height": HEIGHT, "samples": SPP, "seed": 1,
            "filter": {"type": "gaussian", "width": 2.0}, "depth": 6, "objects": objects}


def run(cli, scene_path, out, threads, repeat):
    """Best wall time of `repeat` runs, and the CPU seconds (user + sys) of that run."""
    best, best_cpu = math.inf, math.nan
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        proc = subprocess.run([cli, "--threads", str(threads), "--render", scene_path, "-o", out],
                              capture_output=True, text=True, timeout=1800)
        elapsed = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if proc.returncode != 0:
            sys.exit(f"{cli} failed with --threads {threads} (exit {proc.returncode}):\n"
                     f"{proc.stderr.strip()}")
        if elapsed < best:
            best = elapsed
            best_cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return best, best_cpu


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--idmatte", default=DEFAULT_CLI, help="the CLI (default: %(default)s)")
    ap.add_argument("--repeat", type=int, default=2, help="runs per thread count, best kept")
    ap.add_argument("--threads", default="1,2", help="comma-separated thread counts; the first is the baseline")
    args = ap.parse_args()
    if not os.access(args.idmatte, os.X_OK):
        sys.exit(f"{args.idmatte} not found: build it first (make build) or pass --idmatte")
    counts = [int(t) for t in args.threads.split(",")]
    samples = WIDTH * HEIGHT * SPP
    with tempfile.TemporaryDirectory(prefix="idmatte-bench-") as tmp:
        scene_path = os.path.join(tmp, "scene.json")
        with open(scene_path, "w") as f:
            json.dump(make_scene(), f)
        out = os.path.join(tmp, "out.exr")
        print(f"scene: {WIDTH}x{HEIGHT}, {SPP} spp, {OBJECTS} objects, 3 layers, depth 6 "
              f"({samples / 1e6:.1f} M samples); best of {args.repeat}")
        load = os.getloadavg()[0]
        if load > 0.5 * (os.cpu_count() or 1):
            print(f"WARNING: load average {load:.1f} on {os.cpu_count()} cores: other work is "
                  "running, wall-time scaling will be understated (see the CPU column)")
        times, cpus = {}, {}
        for n in counts:
            times[n], cpus[n] = run(args.idmatte, scene_path, out, n, args.repeat)
            print(f"  threads {n}: {times[n]:7.3f} s wall  {cpus[n]:7.3f} s cpu  "
                  f"{samples / times[n] / 1e6:7.2f} M samples/s")
        base = counts[0]
        for n in counts[1:]:
            print(f"scaling {n} vs {base} threads: {times[base] / times[n]:.2f}x "
                  f"(ideal {n / base:.0f}x); cpu {n}/{base}: {cpus[n] / cpus[base]:.2f} "
                  "(1.00 = no parallel overhead)")


if __name__ == "__main__":
    main()
