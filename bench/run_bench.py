#!/usr/bin/env python3
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The performance table of issue 11, measured side by side in one run (`make bench`).

Generates its own inputs (bench/inputs.py: 1080p and UHD, 211 and 1,536 ids, ZIP and PIZ,
scanline and tiled), makes a venv with cryptomatte-api from PyPI (the reader a pipeline would
pick instead), and measures, as the best of --repeat fresh processes, the time (load plus work,
in-process; wall time for the CLI) and the peak RSS (the child's own, from /usr/bin/time) of:

  floor 3.1 / floor fast   bench/floor.cpp: decode only the layer's channels, 2 threads, with
                           Debian's OpenEXR and with the OpenEXR idmatte's rank decoder uses
  cryptomatte-api          one mask, ten masks, every mask as a full array
  idmatte (Python)         one matte, ten ids, every matte cropped (decrypt + crop), every matte
                           dense (decrypt + mattes[name]), re-extract from decoded ranks
  idmatte (CLI)            one matte, three mattes from one chain
then the sampler's compression table (size and read time of zip, zips, piz, rle on its data) and
the thread scaling of the CLI batch and the sampler (bench_cli.py, bench_sampler.py).
Prints the ratio table against the goals and writes everything as JSON (--json).

    /usr/bin/python3 bench/run_bench.py [--build build] [--workdir /tmp/idmatte_bench]
        [--repeat 3] [--cases 1080p-1536-zip,...] [--skip-scaling] [--json bench.json]
"""

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))
import inputs  # noqa: E402

LAYER = "CryptoObject"
ALL_CASES = ["1080p-211-zip", "1080p-1536-zip", "1080p-1536-piz", "1080p-1536-zip-tiled",
             "uhd-1536-zip"]
# Every matte (dense) costs one full array per name: measured where the figures are.
DENSE_CASES = {"1080p-211-zip", "1080p-1536-zip"}


def parse_case(case):
    parts = case.split("-")
    return dict(size=parts[0], n=int(parts[1]), compression=parts[2], tiled="tiled" in parts[3:])


def run_child(cmd, repeat, env=None, inner=True):
    """Best of `repeat` fresh processes: dict(seconds, peak_bytes, cpu_seconds, wall_seconds).

    The process runs under /usr/bin/time, so its peak RSS is its own (a child forked straight
    from this Python process would count this process's pages it had before exec)."""
    best = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        p = subprocess.run(["/usr/bin/time", "-f", "@@ %M %U %S"] + [str(c) for c in cmd],
                           capture_output=True, text=True, env=env)
        wall = time.perf_counter() - t0
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(map(str, cmd))} failed ({p.returncode}): "
                               f"{p.stderr.strip()[-2000:]}")
        stats = [l for l in p.stderr.splitlines() if l.startswith("@@ ")][-1].split()
        inner_result = json.loads(p.stdout.strip().splitlines()[-1]) if inner else {}
        seconds = inner_result["seconds"] if inner else wall
        r = dict(seconds=seconds, peak_bytes=int(stats[1]) * 1024,
                 cpu_seconds=float(stats[2]) + float(stats[3]), wall_seconds=wall)
        if "cpu_per_matte" in inner_result:
            r["cpu_per_matte"] = inner_result["cpu_per_matte"]
        if best is None or r["seconds"] < best["seconds"]:
            best = r
    return best


def ensure_venv(work):
    """A venv over the system site-packages with cryptomatte-api installed from PyPI."""
    venv = work / "venv"
    py = venv / "bin" / "python"
    if not py.exists():
        subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)],
                       check=True)
    if subprocess.run([str(py), "-c", "import cryptomatte_api"], capture_output=True).returncode:
        print("installing cryptomatte-api into", venv, flush=True)
        subprocess.run([str(py), "-m", "pip", "install", "-q", "cryptomatte-api"], check=True)
    ver = subprocess.run([str(py), "-m", "pip", "show", "cryptomatte-api"], capture_output=True,
                         text=True).stdout
    m = re.search(r"^Version: (.*)$", ver, re.M)
    return py, m.group(1) if m else "?"


def machine():
    cpu = "?"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = 0
    try:
        for line in open("/proc/meminfo"):
            if line.startswith("MemTotal"):
                mem = int(line.split()[1]) * 1024
    except OSError:
        pass
    return dict(cpu=cpu, cores=os.cpu_count(), memory_gb=round(mem / 2**30, 1),
                kernel=platform.release(), python=platform.python_version(),
                load_average=round(os.getloadavg()[0], 2))


def fmt(r):
    return f"{r['seconds'] * 1e3:9.1f} ms {r['peak_bytes'] / 1e6:7.0f} MB"


def goal_line(label, value, goal, ok):
    return f"  {label:52s} {value:>22s}   goal {goal:9s} {'ok' if ok else 'MISSED'}"


def bench_case(case, args, capi_py, env, work):
    c = parse_case(case)
    path = inputs.write_input(work / f"{case}.exr", c["size"], c["n"], c["compression"],
                              c["tiled"])
    names = ["obj_%04d" % i for i in range(c["n"])]
    # One name in the middle of the frame, then nine others spread over it.
    step = max(1, c["n"] // 10)
    chosen = [names[c["n"] // 2]] + [names[i] for i in range(0, c["n"], step)][:9]
    nj = json.dumps(chosen)
    child = HERE / "child.py"
    bindir = Path(args.build) / "bin"
    rep = args.repeat
    r = {}
    print(f"\n== {case}: {path.stat().st_size / 1e6:.1f} MB", flush=True)

    def row(key, cmd, py_env=env, inner=True, repeat=rep):
        r[key] = run_child(cmd, repeat, py_env, inner)
        print(f"  {key:22s} {fmt(r[key])}   (cpu {r[key]['cpu_seconds']:.2f} s)", flush=True)

    row("floor_debian", [bindir / "floor_debian", path, LAYER, 2])
    row("floor_fast", [bindir / "floor_fast", path, LAYER, 2])
    row("capi_one", [capi_py, child, "capi_one", path, LAYER, nj])
    row("idmatte_one", [sys.executable, child, "idmatte_one", path, LAYER, nj])
    row("capi_ten", [capi_py, child, "capi_ten", path, LAYER, nj])
    row("idmatte_ten", [sys.executable, child, "idmatte_ten", path, LAYER, nj])
    row("idmatte_crop_all", [sys.executable, child, "idmatte_crop_all", path, LAYER, nj])
    if case in DENSE_CASES and not args.skip_dense:
        row("capi_dense_all", [capi_py, child, "capi_dense_all", path, LAYER, nj], repeat=1)
        row("idmatte_dense_all", [sys.executable, child, "idmatte_dense_all", path, LAYER, nj],
            repeat=1)
    row("idmatte_reextract", [sys.executable, child, "idmatte_reextract", path, LAYER, nj])
    out = work / "out"
    out.mkdir(exist_ok=True)
    cli = [bindir / "idmatte", "-q", "--threads", "2", path, "--layer", LAYER]
    row("cli_one", cli + ["--matte", chosen[0], "-o", out / "a.exr"], inner=False)
    row("cli_three", cli + ["--matte", chosen[0], "-o", out / "a.exr", "--matte", chosen[1],
                            "-o", out / "b.exr", "--matte", ",".join(chosen[2:]), "-o",
                            out / "c.exr"], inner=False)
    return r


def goals(case, r):
    """[(label, value text, goal text, ok)] of one case. Time ratios are judged on the
    in-process (or wall) time; the CPU-time ratio follows in brackets, since on a busy machine it
    is the steadier figure."""
    c = parse_case(case)
    g = []

    def ratio(a, b, limit, label, at_least=False):
        t = r[a]["seconds"] / r[b]["seconds"]
        cpu = r[a]["cpu_seconds"] / max(r[b]["cpu_seconds"], 1e-9)
        ok = t >= limit if at_least else t <= limit
        g.append((label, f"{t:.2f}x ({cpu:.2f}x cpu)",
                  f"{'>=' if at_least else '<='} {limit:.2f}x", ok))

    ratio("idmatte_one", "capi_one", 1.0, "one matte: idmatte / cryptomatte-api")
    ratio("idmatte_one", "floor_fast", 1.3, "one matte: idmatte / fast OpenEXR floor")
    pi, pc = r["idmatte_one"]["peak_bytes"], r["capi_one"]["peak_bytes"]
    g.append(("one matte: peak memory idmatte / cryptomatte-api", f"{pi / pc:.2f}x", "<= 1.00x",
              pi <= pc))
    ratio("idmatte_ten", "idmatte_one", 1.1, "ten ids / one")
    ratio("cli_three", "cli_one", 1.2, "CLI: three mattes in one chain / one")
    ratio("idmatte_crop_all", "idmatte_one", 1.2, "every matte cropped / one matte")
    if "capi_dense_all" in r:
        ratio("idmatte_dense_all", "capi_dense_all", 1.0,
              "every matte dense: idmatte / cryptomatte-api")
        if c["n"] >= 1536:
            ratio("capi_dense_all", "idmatte_crop_all", 15.0,
                  "cryptomatte-api dense / idmatte every matte cropped", at_least=True)
    limit = 0.004 if c["size"] == "1080p" else 0.016
    rx = r["idmatte_reextract"]
    g.append(("re-extract one matte from decoded ranks",
              f"{rx['seconds'] * 1e3:.1f} ms ({rx.get('cpu_per_matte', 0) * 1e3:.1f} cpu)",
              f"<= {limit * 1e3:.0f} ms", r["idmatte_reextract"]["seconds"] <= limit))
    return g


def compression_table(args, env, work):
    """The sampler's own data written with each lossless compression: size and read time."""
    bindir = Path(args.build) / "bin"
    scene = {"version": 1, "width": 1920, "height": 1080, "samples": 4, "seed": 3, "depth": 6,
             "objects": [{"name": f"obj_{i:04d}", "z": float(i % 17),
                          "opacity": 0.6 if i % 7 == 0 else 1.0,
                          "shape": {"type": "disc", "center": [40 + (i % 32) * 58.0,
                                                               30 + (i // 32) * 62.0],
                                    "radius": 40.0}} for i in range(544)]}
    src = work / "sampler_zip.exr"
    if not src.exists():
        sj = work / "sampler_scene.json"
        sj.write_text(json.dumps(scene))
        subprocess.run([bindir / "idmatte", "-q", "--render", sj, "-o", src], check=True)
    rows = {}
    nj = json.dumps(["obj_0100"])
    print("\n== what the sampler writes: size and read time of its data (1080p, 3 layers)")
    for comp in ("zip", "zips", "piz", "rle"):
        f = work / f"sampler_{comp}.exr"
        if not f.exists():
            subprocess.run(["oiiotool", src, "--compression", comp, "-o", f], check=True)
        one = run_child([sys.executable, HERE / "child.py", "idmatte_one", f, LAYER, nj],
                        args.repeat, env)
        floor = run_child([bindir / "floor_fast", f, LAYER, 2], args.repeat)
        rows[comp] = dict(bytes=f.stat().st_size, idmatte_one_s=one["seconds"],
                          idmatte_one_cpu_s=one["cpu_seconds"], floor_fast_s=floor["seconds"],
                          floor_fast_cpu_s=floor["cpu_seconds"])
        print(f"  {comp:5s} {f.stat().st_size / 1e6:7.1f} MB   idmatte one matte "
              f"{one['seconds'] * 1e3:7.1f} ms ({one['cpu_seconds']:.2f} s cpu)   fast floor "
              f"{floor['seconds'] * 1e3:7.1f} ms ({floor['cpu_seconds']:.2f} s cpu)", flush=True)
    fastest = min(rows, key=lambda k: rows[k]["idmatte_one_cpu_s"])
    print(f"  fastest to read (cpu): {fastest}")
    return rows


def scaling(args):
    """Thread scaling of the CLI batch and of the sampler (their own scripts)."""
    out = {}
    env = dict(os.environ, IDMATTE_BUILD=str(Path(args.build).resolve()))
    cli = subprocess.run([sys.executable, HERE / "bench_cli.py", "--frames", "24", "--width",
                          "640", "--height", "360", "--repeat", str(args.repeat), "--build",
                          args.build], capture_output=True, text=True, env=env)
    print("\n== CLI batch, 24 frames of 640x360\n" + cli.stdout + cli.stderr[-2000:])
    m = re.search(r"speed-up 1 -> 2 threads, 1 matte: ([0-9.]+)x", cli.stdout)
    out["cli_batch_2v1"] = float(m.group(1)) if m else None
    smp = subprocess.run([sys.executable, HERE / "bench_sampler.py", "--idmatte",
                          str(Path(args.build) / "bin" / "idmatte"), "--repeat",
                          str(args.repeat)], capture_output=True, text=True, env=env)
    print("== sampler\n" + smp.stdout + smp.stderr[-2000:])
    m = re.search(r"scaling 2 vs 1 threads: ([0-9.]+)x", smp.stdout)
    out["sampler_2v1"] = float(m.group(1)) if m else None
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.environ.get("IDMATTE_BUILD", str(REPO / "build")))
    ap.add_argument("--workdir", default="/tmp/idmatte_bench")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cases", default=",".join(ALL_CASES))
    ap.add_argument("--skip-dense", action="store_true", help="skip every-matte-dense rows")
    ap.add_argument("--skip-scaling", action="store_true", help="skip the thread scaling runs")
    ap.add_argument("--skip-compression", action="store_true")
    ap.add_argument("--json", default=None, help="write the figures here (default: "
                    "WORKDIR/bench.json)")
    args = ap.parse_args()
    work = Path(args.workdir)
    work.mkdir(parents=True, exist_ok=True)
    for exe in ("idmatte", "floor_debian", "floor_fast"):
        if not (Path(args.build) / "bin" / exe).exists():
            sys.exit(f"{args.build}/bin/{exe} not found: build first (make build)")
    env = dict(os.environ, PYTHONPATH=str(Path(args.build).resolve() / "python"))
    capi_py, capi_version = ensure_venv(work)
    info = machine()
    print(f"machine: {info['cpu']}, {info['cores']} cores, {info['memory_gb']} GB; load "
          f"{info['load_average']}; cryptomatte-api {capi_version}; best of {args.repeat}")
    if info["load_average"] > 0.5 * (info["cores"] or 1):
        print("WARNING: the machine is busy: wall times are inflated; compare ratios only")
    results = {"machine": info, "cryptomatte_api": capi_version, "cases": {}, "goals": {}}
    cases = [c for c in args.cases.split(",") if c]
    for case in cases:
        results["cases"][case] = bench_case(case, args, capi_py, env, work)
    if not args.skip_compression:
        results["compression"] = compression_table(args, env, work)
    if not args.skip_scaling:
        results["scaling"] = scaling(args)

    print("\n== goals (ratios of this run)")
    for case in cases:
        print(f" {case}")
        rows = goals(case, results["cases"][case])
        results["goals"][case] = [dict(goal=l, value=v, target=t, ok=ok) for l, v, t, ok in rows]
        for row in rows:
            print(goal_line(*row))
    if "scaling" in results:
        sc = results["scaling"]
        for key, label, target in (("cli_batch_2v1", "CLI batch 24 frames, 2 threads / 1", 1.85),
                                   ("sampler_2v1", "sampler, 2 threads / 1", 1.8)):
            v = sc.get(key)
            print(goal_line(label, f"{v:.2f}x" if v else "?", f">= {target:.2f}x",
                            bool(v and v >= target)))
    dest = Path(args.json) if args.json else work / "bench.json"
    dest.write_text(json.dumps(results, indent=2, default=str))
    print(f"\nwrote {dest}")


if __name__ == "__main__":
    main()
