#!/usr/bin/env python3
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Benchmark of the Python package against the C++ CLI, on a rendered 1080p layer of 1,536 ids.

1. matte overhead: the same job (open the file, read the layer, matte of a list, write the
   matte EXR) through Python (Layer.save_matte, in process) and through `idmatte IN --layer L
   --matte LIST -o OUT` (the CLI, wall time of the process). Ratio = Python / CLI, goal < 1.1.
   Also: matte() alone on a loaded layer (the kernel plus the hand-over to numpy), and the
   CLI's process start-up measured with --version, for scale.
2. decrypt(): time (cold: open + read + decrypt; warm: pixels already decoded) and the memory
   it takes (peak RSS increase of a child process that only does that), against what dense
   full-frame mattes would cost.

Usage:
  PYTHONPATH=build/python /usr/bin/python3 bench/bench_python.py [--cli build/bin/idmatte]
      [--workdir /tmp/idmatte_bench] [--repeat 7] [--json out.json]
The scene is rendered once into --workdir with idmatte.render and reused.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import idmatte

WIDTH, HEIGHT = 1920, 1080
COLUMNS, ROWS = 48, 32  # 1,536 objects
LIST = "obj_00*, obj_0100, obj_0777, obj_15??"


def bench_scene(columns=COLUMNS, rows=ROWS, samples=16):
    """columns x rows (default 1,536) overlapping discs, with their materials and assets, over
    a 1080p frame."""
    objects = []
    cw, ch = WIDTH / columns, HEIGHT / rows
    for i in range(columns * rows):
        r, c = divmod(i, columns)
        objects.append({
            "name": f"asset{i % 24}:obj_{i:04d}",
            "material": f"mat{i % 96}",
            "z": float((i * 7919) % 101),
            "opacity": 0.6 if i % 5 == 0 else 1.0,
            "shape": {"type": "disc", "center": [(c + 0.5) * cw, (r + 0.5) * ch],
                      "radius": 0.62 * max(cw, ch)},
        })
    return {"version": 1, "width": WIDTH, "height": HEIGHT, "samples": samples, "seed": 1,
            "depth": 6, "strip_namespaces": True, "objects": objects}


def find_cli(explicit):
    if explicit:
        return Path(explicit)
    repo = Path(__file__).resolve().parents[1]
    build = os.environ.get("IDMATTE_BUILD")
    for cand in ([Path(build) / "bin" / "idmatte"] if build else []) + [
            repo / "build" / "bin" / "idmatte", repo / "build-cli" / "bin" / "idmatte"]:
        if cand.exists():
            return cand
    return None


def median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times)


def python_job(path, out):
    idmatte.open(path).layer("CryptoObject").save_matte(LIST, out)


def cli_job(cli, path, out):
    run = subprocess.run([str(cli), path, "--layer", "CryptoObject", "--matte", LIST, "-o", out],
                         capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(f"CLI failed: {run.stderr}")


DECRYPT_CHILD = textwrap.dedent(r'''
    import json, resource, sys, time
    import idmatte

    def status(field):
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1]) * 1024
        return 0

    def reset_peak():
        # Linux >= 4.0: writing 5 resets VmHWM (peak RSS) to the current RSS.
        try:
            with open("/proc/self/clear_refs", "w") as f:
                f.write("5")
            return True
        except OSError:
            return False

    path = sys.argv[1]
    t0 = time.perf_counter()
    L = idmatte.open(path).layer("CryptoObject")
    L.ranks()
    load = time.perf_counter() - t0
    load_peak = status("VmHWM")
    reset = reset_peak()
    before = status("VmRSS")
    t0 = time.perf_counter()
    mattes = L.decrypt()
    warm = time.perf_counter() - t0
    peak_after = status("VmHWM") if reset else resource.getrusage(
        resource.RUSAGE_SELF).ru_maxrss * 1024
    after = status("VmRSS")
    t0 = time.perf_counter()
    name = next(iter(mattes))
    full = mattes[name]
    expand = time.perf_counter() - t0
    print(json.dumps({"names": len(mattes), "nbytes": mattes.nbytes, "load": load,
                      "warm": warm, "rss_before": before, "rss_after": after,
                      "peak_after": peak_after, "peak_reset": reset, "load_peak": load_peak,
                      "expand_one": expand, "shape": list(full.shape)}))
''')


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cli", help="the idmatte CLI (default: $IDMATTE_BUILD/bin, build/bin)")
    ap.add_argument("--workdir", default="/tmp/idmatte_bench")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--json", help="also write the figures here")
    args = ap.parse_args()

    work = Path(args.workdir)
    work.mkdir(parents=True, exist_ok=True)
    path = str(work / "bench_1080p.exr")
    if not Path(path).exists():
        t0 = time.perf_counter()
        idmatte.render(bench_scene(), path)
        print(f"rendered {path} in {time.perf_counter() - t0:.1f} s")
    L = idmatte.open(path).layer("CryptoObject")
    print(f"layer: {L.name} {L.shape[1]}x{L.shape[0]}, {L.depth} ranks, "
          f"{len(L.manifest)} names; list {LIST!r} selects {len(L.select(LIST))} ids")
    figures = {"file": path, "names": len(L.manifest), "selected": len(L.select(LIST))}

    # 1. Python vs CLI, the same job end to end.
    py_out, cli_out = str(work / "py_matte.exr"), str(work / "cli_matte.exr")
    python_job(path, py_out)  # warm the file cache for both
    py_med, py_min = median_time(lambda: python_job(path, py_out), args.repeat)
    figures["python_job_s"] = py_med
    print(f"python  open+matte+write : median {py_med * 1e3:7.1f} ms (min {py_min * 1e3:.1f})")
    L.matte(LIST)
    k_med, _ = median_time(lambda: L.matte(LIST), args.repeat)
    figures["python_matte_loaded_s"] = k_med
    print(f"python  matte() loaded   : median {k_med * 1e3:7.1f} ms")
    cli = find_cli(args.cli)
    if cli is None:
        print("no CLI found (pass --cli): skipping the comparison")
    else:
        cli_job(cli, path, cli_out)
        c_med, c_min = median_time(lambda: cli_job(cli, path, cli_out), args.repeat)
        s_med, _ = median_time(lambda: subprocess.run([str(cli), "--version"],
                                                      capture_output=True), args.repeat)
        figures.update(cli_job_s=c_med, cli_startup_s=s_med, overhead_ratio=py_med / c_med)
        print(f"CLI     open+matte+write : median {c_med * 1e3:7.1f} ms (min {c_min * 1e3:.1f});"
              f" process start-up {s_med * 1e3:.1f} ms")
        print(f"overhead ratio Python / CLI: {py_med / c_med:.3f}  (goal < 1.1)")
        import OpenImageIO as oiio
        a = idmatte.from_imagebuf(oiio.ImageBuf(py_out))
        b = idmatte.from_imagebuf(oiio.ImageBuf(cli_out))
        same = a.shape == b.shape and bool((a == b).all())
        figures["outputs_identical"] = same
        print(f"Python and CLI mattes identical: {same}")

    # 2. decrypt in a child process of its own, for a clean peak-memory figure.
    t0 = time.perf_counter()
    child = subprocess.run([sys.executable, "-c", DECRYPT_CHILD, path], capture_output=True,
                           text=True, env=dict(os.environ))
    cold = time.perf_counter() - t0
    if child.returncode != 0:
        raise RuntimeError(child.stderr)
    d = json.loads(child.stdout.strip().splitlines()[-1])
    dense = d["names"] * WIDTH * HEIGHT * 4
    peak = max(d["peak_after"] - d["rss_before"], d["rss_after"] - d["rss_before"])
    figures.update(decrypt_names=d["names"], decrypt_warm_s=d["warm"], decrypt_load_s=d["load"],
                   decrypt_nbytes=d["nbytes"], decrypt_peak_increase_bytes=peak,
                   dense_bytes=dense, expand_one_s=d["expand_one"],
                   decrypt_child_total_s=cold, decrypt_rss_increase_bytes=d["rss_after"] - d["rss_before"],
                   process_peak_before_decrypt_bytes=d["load_peak"])
    print(f"decrypt(): {d['names']} names, {d['warm'] * 1e3:.0f} ms on decoded pixels "
          f"(+ {d['load'] * 1e3:.0f} ms open and decode); cropped storage "
          f"{d['nbytes'] / 1e6:.1f} MB, peak RSS increase {peak / 1e6:.1f} MB, RSS increase "
          f"{(d['rss_after'] - d['rss_before']) / 1e6:.1f} MB over a process that peaked at "
          f"{d['load_peak'] / 1e6:.0f} MB decoding "
          f"(dense mattes would be {dense / 1e9:.1f} GB); expanding one: "
          f"{d['expand_one'] * 1e3:.1f} ms")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
