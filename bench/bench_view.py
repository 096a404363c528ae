#!/usr/bin/env python3
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Click-to-matte latency of the browser viewer (`idmatte view`) on a 1080p frame.

A click on the page is two requests to its own endpoints: POST /api/pick (the Keyer's pick or
unpick) and GET /api/image?view=matte (the new matte, a PNG at screen resolution). This script
does exactly that, 200 clicks in a row against a real `python3 -m idmatte.view` server, over
loopback HTTP, and reports the median and 95th percentile of the time from sending the click to
having the whole PNG. The clicks walk over the frame's objects, adding and (every third one,
as a Shift-click) removing, so the list grows and shrinks as in use.

For scale, the same run measures a round trip that does no image work (GET /api/state), the
full-resolution matte (w=0), and the core's matte kernel alone for each click's list, in this
process right after the click (the floor any click pays): the ratio click / kernel is the
viewer's own overhead, which holds on a busy machine where absolute times do not.

Usage:
  PYTHONPATH=build/python /usr/bin/python3 bench/bench_view.py [--clicks 200] [--width 1280]
      [--workdir /tmp/idmatte_bench_view] [--json out.json]
The scene (bench_python.py's: 1,536 objects over 1920x1080) is rendered once into --workdir.
"""

import argparse
import json
import os
import re
import signal
import statistics
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import idmatte

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_python import COLUMNS, HEIGHT, ROWS, WIDTH, bench_scene  # noqa: E402  (the same scene)


class Viewer:
    def __init__(self, path, save_dir):
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "idmatte.view", str(path), "--save-dir", str(save_dir)],
            stdout=subprocess.PIPE, text=True, env=dict(os.environ, PYTHONUNBUFFERED="1"))
        for line in self.proc.stdout:
            m = re.search(r"http://127\.0\.0\.1:(\d+)/\?token=([A-Za-z0-9_-]+)", line)
            if m:
                self.base, self.token = f"http://127.0.0.1:{m.group(1)}", m.group(2)
                return
        raise SystemExit("the viewer did not start")

    def get(self, path):
        req = urllib.request.Request(self.base + path, headers={"X-Idmatte-Token": self.token})
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.read()

    def post(self, path, body):
        req = urllib.request.Request(self.base + path, data=json.dumps(body).encode(),
                                     headers={"X-Idmatte-Token": self.token,
                                              "Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=60) as r:
            return json.loads(r.read())

    def stop(self):
        self.proc.send_signal(signal.SIGINT)
        self.proc.wait(timeout=30)


def percentile(values, p):
    s = sorted(values)
    return s[min(len(s) - 1, int(round(p / 100 * (len(s) - 1))))]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clicks", type=int, default=200)
    ap.add_argument("--width", type=int, default=1280, help="the page's screen width in pixels")
    ap.add_argument("--workdir", default="/tmp/idmatte_bench_view")
    ap.add_argument("--json", help="also write the numbers here")
    args = ap.parse_args()

    work = Path(args.workdir)
    work.mkdir(parents=True, exist_ok=True)
    exr = work / "bench_1080p_1536.exr"
    if not exr.exists():
        print(f"rendering {exr} ...", flush=True)
        idmatte.render(bench_scene(), str(exr))
    viewer = Viewer(exr, work)
    try:
        cw, ch = WIDTH / COLUMNS, HEIGHT / ROWS
        points = [(int((i % COLUMNS + 0.5) * cw), int((i * 7 % ROWS + 0.5) * ch))
                  for i in range(args.clicks)]
        matte = f"/api/image?view=matte&format=png&w={args.width}"
        viewer.get(matte)            # the first image decodes the layer: not a click's cost
        viewer.get("/api/state")

        # The floor, measured right after each click in this process (so that both see the
        # same machine load): the core's matte kernel alone for the list the click made.
        layer = idmatte.open(str(exr)).layer("CryptoObject")
        layer.matte("")

        def click(i, x, y, image):
            mode = "remove" if i % 3 == 2 else "add"
            t = time.perf_counter()
            text = viewer.post("/api/pick", {"x": x, "y": y, "mode": mode})["list"]
            data = viewer.get(image)
            dt = time.perf_counter() - t
            t = time.perf_counter()
            layer.matte(text)
            return dt, len(data), time.perf_counter() - t

        clicks, sizes, kernel = [], [], []
        for i, (x, y) in enumerate(points):
            dt, n, k = click(i, x, y, matte)
            clicks.append(dt)
            sizes.append(n)
            kernel.append(k)
        full = [click(i, x, y, "/api/image?view=matte&format=png&w=0")[0]
                for i, (x, y) in enumerate(points[:40])]
        state = []
        for _ in range(100):
            t = time.perf_counter()
            viewer.get("/api/state")
            state.append(time.perf_counter() - t)
        final_list = json.loads(viewer.get("/api/state"))["list"]
    finally:
        viewer.stop()

    ms = lambda v: round(v * 1000, 1)  # noqa: E731
    result = {
        "frame": f"{WIDTH}x{HEIGHT}", "clicks": len(clicks), "screen_width": args.width,
        "click_to_matte_median_ms": ms(statistics.median(clicks)),
        "click_to_matte_p95_ms": ms(percentile(clicks, 95)),
        "click_to_matte_max_ms": ms(max(clicks)),
        "png_bytes_median": int(statistics.median(sizes)),
        "full_res_click_median_ms": ms(statistics.median(full)),
        "full_res_click_p95_ms": ms(percentile(full, 95)),
        "state_round_trip_median_ms": ms(statistics.median(state)),
        "list_entries_at_end": len(final_list.split(",")),
        "matte_kernel_median_ms": ms(statistics.median(kernel)),
    }
    result["click_over_kernel"] = round(
        statistics.median([c / k for c, k in zip(clicks, kernel)]), 2)
    load = os.getloadavg()[0]
    result["load_average"] = round(load, 1)
    print(f"click-to-matte over {len(clicks)} clicks, {WIDTH}x{HEIGHT} frame, "
          f"matte sent {args.width} wide:")
    print(f"  median {result['click_to_matte_median_ms']} ms, "
          f"p95 {result['click_to_matte_p95_ms']} ms, max {result['click_to_matte_max_ms']} ms"
          f"  (PNG {result['png_bytes_median']} bytes)")
    print(f"  full resolution (w=0): median {result['full_res_click_median_ms']} ms, "
          f"p95 {result['full_res_click_p95_ms']} ms")
    print(f"  for scale: a request with no image work, median "
          f"{result['state_round_trip_median_ms']} ms; the core's matte kernel alone for each "
          f"click's list, median {result['matte_kernel_median_ms']} ms: a click costs "
          f"{result['click_over_kernel']}x the kernel (median of per-click ratios; load "
          f"average {result['load_average']})")
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
