#!/usr/bin/python3
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Peak memory and time of one matte from a 1080p file, in fresh processes (issue 9 / 11).

Renders one 1920x1080 frame with the built-in sampler (depth 6 plus RGBA, ZIP scanlines, about
200 ids), then runs `idmatte FILE --matte NAME -o OUT.exr` in fresh processes with each binary
given (best of --runs), reading the child's peak RSS (VmHWM, from wait4's ru_maxrss) and wall
time, and prints them with the ratios against the first binary (the baseline) of the same run.

    /usr/bin/python3 bench/bench_memory.py --baseline /path/to/old/idmatte      # old vs this build
    /usr/bin/python3 bench/bench_memory.py --runs 5 --json out.json
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def scene(width, height, n):
    objects = []
    cols = 16
    for i in range(n):
        cx = (i % cols + 0.5) * width / cols
        cy = (i // cols + 0.5) * height / ((n + cols - 1) // cols)
        objects.append({"name": "asset%d:obj%d" % (i % 17, i), "material": "mat%d" % (i % 23),
                        "z": float(i % 7), "opacity": 0.8,
                        "shape": {"type": "disc", "center": [cx, cy], "radius": width / cols * 0.7}})
    return {"version": 1, "width": width, "height": height, "samples": 4, "depth": 6,
            "seed": 1, "objects": objects}


def measure(cmd):
    """(seconds, peak RSS in MiB) of one fresh process."""
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(p.pid, 0)
    dt = time.perf_counter() - t0
    err = p.stderr.read().decode()
    p.stderr.close()
    if os.waitstatus_to_exitcode(status) != 0:
        sys.exit("failed: %s\n%s" % (" ".join(map(str, cmd)), err))
    return dt, usage.ru_maxrss / 1024.0


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--baseline", help="an older idmatte binary to compare against")
    ap.add_argument("--binary", default=str(REPO / "build" / "bin" / "idmatte"))
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--ids", type=int, default=200)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json")
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "scene.json").write_text(json.dumps(scene(1920, 1080, args.ids)))
        subprocess.run([args.binary, "--render", str(tmp / "scene.json"), "-o",
                        str(tmp / "frame.exr")], check=True)
        binaries = ([("baseline", args.baseline)] if args.baseline else []) + [("this build", args.binary)]
        rows = []
        for label, exe in binaries:
            cmd = [exe, str(tmp / "frame.exr"), "--threads", str(args.threads), "--layer",
                   "CryptoObject", "--matte",
                   "obj42", "-o", str(tmp / ("m_%d.exr" % len(rows)))]
            results = [measure(cmd) for _ in range(args.runs)]
            rows.append({"binary": label, "path": exe,
                         "seconds": min(r[0] for r in results),
                         "peak_rss_mib": min(r[1] for r in results)})
    base = rows[0]
    print("one 1080p matte (depth 6 + RGBA, ZIP), best of %d fresh processes, %d threads"
          % (args.runs, args.threads))
    print("%-12s %10s %14s %10s %10s" % ("binary", "time s", "peak RSS MiB", "time x", "RSS x"))
    for r in rows:
        r["time_ratio"] = r["seconds"] / base["seconds"]
        r["rss_ratio"] = r["peak_rss_mib"] / base["peak_rss_mib"]
        print("%-12s %10.3f %14.1f %10.2f %10.2f" % (r["binary"], r["seconds"], r["peak_rss_mib"],
                                                    r["time_ratio"], r["rss_ratio"]))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
