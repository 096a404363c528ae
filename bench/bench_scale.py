#!/usr/bin/python3
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Production-scale manifests (issue 22): the same 1080p frame (1,536 visible discs, ZIP
scanlines, depth 6) written twice by bench/inputs.py, with a manifest of 1,536 names and of
250,000 city names (/city/block_BBBB/prop_PPP/geo, about 11 MB of JSON), measured side by side
in one run, best of --repeat fresh processes each:

  CLI exact-name matte, CLI wildcard matte     whole process      goal: big <= 1.3x small
  Python open + matte (exact, wildcard)        in a fresh process, after `import idmatte`
                                                                  goal: big <= 1.3x small
  CLI --info:names=1 (to /dev/null)            whole process      goal: big <= 0.5 s
  CLI batch of 24 frames, one wildcard matte   whole process      goal: big <= 1.2x small
  CLI did-you-mean of a mistyped name          whole process      (no goal: it must stay cheap)

cryptomatte-api on the big file takes minutes (152 s when issue 22 was filed); it runs once
only with --capi (it must be importable by the Python running this; bench/run_bench.py makes a
venv with it), else the table says it was
skipped and why. Every number is measured in this run; nothing is compared with a stored one.

    /usr/bin/python3 bench/bench_scale.py                 # build/ of this checkout
    /usr/bin/python3 bench/bench_scale.py --repeat 3 --capi
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "bench"))
import inputs  # noqa: E402

EXACT = "/city/block_0003/prop_000/geo"  # disc 3 (inputs.py: block i % 250, prop i // 250)
WILDCARD = "/city/block_0003/*"
TYPO = "/city/block_0003/prop_000/gep"
FRAMES = 24

PY_CHILD = r"""
import sys, time
import idmatte
path, item = sys.argv[1], sys.argv[2]
t0 = time.perf_counter()
layer = idmatte.open(path).layer("CryptoObject")
m = layer.matte([item])
assert m.max() > 0, "the matte is black"
print(time.perf_counter() - t0)
"""

CAPI_CHILD = r"""
import sys, time
import cryptomatte_api as capi
t0 = time.perf_counter()
layer = [cm for cm in capi.Cryptomatte.load(sys.argv[1]) if cm.metadata().name() == "CryptoObject"]
assert layer[0].mask(sys.argv[2]).sum() > 0
print(time.perf_counter() - t0)
"""


def best_wall(cmd, repeat, env=None):
    """The best wall time of `repeat` runs of `cmd` (each must succeed), in seconds."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
        times.append(time.perf_counter() - t0)
        if r.returncode not in (0,):
            raise SystemExit(f"{' '.join(map(str, cmd))}: exit {r.returncode}: "
                             f"{r.stderr.decode(errors='replace').strip()}")
    return min(times)


def best_inner(cmd, repeat, env=None):
    """The best of the times `cmd` prints itself (a child measuring past its imports)."""
    times = []
    for _ in range(repeat):
        r = subprocess.run(cmd, capture_output=True, text=True, env=env)
        if r.returncode:
            raise SystemExit(f"{' '.join(map(str, cmd))}: exit {r.returncode}: {r.stderr.strip()}")
        times.append(float(r.stdout.split()[-1]))
    return min(times)


def write_inputs(work):
    """The small and the big frame, and a sequence of FRAMES copies of each."""
    files = {}
    for kind, names in (("small", 1536), ("big", 250000)):
        path = work / f"{kind}.exr"
        inputs.write_input(str(path), "1080p", n=1536, city=names)
        seq = work / f"seq_{kind}"
        seq.mkdir()
        for f in range(1, FRAMES + 1):
            shutil.copyfile(path, seq / f"f.{f:04d}.exr")
        files[kind] = path
    return files


def measure(cli, files, work, repeat, env):
    """{task: {kind: seconds}}."""
    rows = {}
    for kind, path in files.items():
        out = work / f"out_{kind}"
        out.mkdir(exist_ok=True)
        layer = [str(cli), str(path), "--layer", "CryptoObject"]
        tasks = {
            "CLI: matte by exact name": layer + ["--matte", EXACT, "-o", str(out / "m.exr")],
            "CLI: matte by wildcard": layer + ["--matte", WILDCARD, "-o", str(out / "m.exr")],
            "CLI: --info:names=1": layer + ["--info:names=1"],
            "CLI: did-you-mean of a typo": layer + ["--matte", TYPO, "-o", str(out / "m.exr")],
            f"CLI: batch of {FRAMES} frames, wildcard": [
                str(cli), str(work / f"seq_{kind}" / "f.####.exr"), "--layer", "CryptoObject",
                "--matte", WILDCARD, "-o", str(out / "b.####.exr")],
        }
        for task, cmd in tasks.items():
            rows.setdefault(task, {})[kind] = best_wall(cmd, repeat, env)
        for task, item in (("Python: open + matte, exact", EXACT),
                           ("Python: open + matte, wildcard", WILDCARD)):
            rows.setdefault(task, {})[kind] = best_inner(
                [sys.executable, "-c", PY_CHILD, str(path), item], repeat, env)
    return rows


GOALS = {
    "CLI: matte by exact name": ("ratio", 1.3),
    "CLI: matte by wildcard": ("ratio", 1.3),
    "Python: open + matte, exact": ("ratio", 1.3),
    "Python: open + matte, wildcard": ("ratio", 1.3),
    "CLI: --info:names=1": ("seconds", 0.5),
    f"CLI: batch of {FRAMES} frames, wildcard": ("ratio", 1.2),
}


def table(rows, capi):
    lines = ["| task | 1,536 names | 250,000 names | big / small | goal |", "|---|---|---|---|---|"]
    for task, t in rows.items():
        ratio = t["big"] / t["small"]
        kind, goal = GOALS.get(task, (None, None))
        if kind == "ratio":
            verdict = f"<= {goal}x: {'met' if ratio <= goal else 'NOT met'}"
        elif kind == "seconds":
            verdict = f"<= {goal} s: {'met' if t['big'] <= goal else 'NOT met'}"
        else:
            verdict = "-"
        lines.append(f"| {task} | {t['small'] * 1e3:.0f} ms | {t['big'] * 1e3:.0f} ms "
                     f"| {ratio:.2f}x | {verdict} |")
    lines.append(f"| cryptomatte-api: one mask (big file only) | | {capi} | | |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default=os.environ.get("IDMATTE_BUILD", str(REPO / "build")))
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--capi", action="store_true", help="run cryptomatte-api once on the big file")
    args = ap.parse_args()
    build = Path(args.build)
    cli = build / "bin" / "idmatte"
    env = dict(os.environ, PYTHONPATH=str(build / "python"))
    work = Path(tempfile.mkdtemp(prefix="idmatte_scale_"))
    try:
        files = write_inputs(work)
        load = os.getloadavg()[0]
        rows = measure(cli, files, work, args.repeat, env)
        if args.capi:
            capi = "%.1f s" % best_inner([sys.executable, "-c", CAPI_CHILD, str(files["big"]),
                                          EXACT], 1, env)
        else:
            capi = "skipped: minutes per run (152 s in issue 22); --capi runs it once"
        print(f"best of {args.repeat} fresh processes; load average {load:.1f} at the start, "
              f"{os.getloadavg()[0]:.1f} at the end; {os.cpu_count()} cores")
        print(table(rows, capi))
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
