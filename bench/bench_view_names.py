#!/usr/bin/env python3
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The viewer's names panel on a production-scale manifest (issue 22): page load and search.

bench/inputs.py writes one 1080p frame of 1,536 visible props twice: with a manifest of its own
1,536 names and of 250,000 city names (/city/block_BBBB/prop_PPP/geo). For each file a real
`python3 -m idmatte.view` server is started and Debian's headless Chromium opens the page:

  page load   from asking for the page to the first picture shown and the names tree drawn
              (the top level, and the one top group opened: the server's two tree requests);
  search      from one key of the search box to its names drawn, as the page times it
              (text "prop_017", 250 matches of which 200 are sent; and a pattern);

best of --repeat each, with the ratio big / small measured in the same run, and issue 22's
goals (page load <= 2 s, search <= 200 ms on the 250,000-name file).

Usage:
  PYTHONPATH=build/python /usr/bin/python3 bench/bench_view_names.py [--repeat 5]
      [--workdir /tmp/idmatte_bench_view_names] [--json out.json]
"""

import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import inputs  # noqa: E402

SIZE = (1920, 1080)
DISCS = 1536
QUERIES = ("prop_017", "/city/block_000[12]/prop_00?/geo")


def browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    profile = tempfile.mkdtemp(prefix="idmatte-bench-")
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
              "--disable-background-networking", "--disable-extensions",
              "--window-size=1400,860", f"--user-data-dir={profile}"):
        options.add_argument(a)
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options), profile


def start_viewer(path, save_dir):
    proc = subprocess.Popen([sys.executable, "-m", "idmatte.view", str(path), "--save-dir",
                             str(save_dir)], stdout=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONUNBUFFERED="1"))
    for line in proc.stdout:
        m = re.search(r"http://127\.0\.0\.1:\d+/\?token=[A-Za-z0-9_-]+", line)
        if m:
            return proc, m.group(0)
    raise SystemExit("the viewer did not start")


def wait(driver, script, *args, timeout=60):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if driver.execute_script(script, *args):
            return
        time.sleep(0.005)
    raise SystemExit(f"timed out: {script}")


def measure(driver, url):
    """(page load s, {query: search ms}) of one page."""
    t = time.perf_counter()
    driver.get(url)
    wait(driver, "return document.getElementById('names').dataset.ready &&"
                 " document.getElementById('image').dataset.version !== undefined")
    load = time.perf_counter() - t
    searches = {}
    for q in QUERIES:
        driver.execute_script("const b = document.getElementById('name-search');"
                              "b.value = arguments[0]; b.dispatchEvent(new Event('input'));", q)
        wait(driver, "return document.getElementById('names').dataset.query === arguments[0]"
                     " && document.body.dataset.busy === '0'", q)
        searches[q] = int(driver.execute_script(
            "return document.getElementById('names').dataset.searchMs"))
    return load, searches


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--workdir", default="/tmp/idmatte_bench_view_names")
    ap.add_argument("--json", help="also write the numbers here")
    args = ap.parse_args()
    work = Path(args.workdir)
    work.mkdir(parents=True, exist_ok=True)
    files = {}
    for label, names in (("small", DISCS), ("big", 250_000)):
        files[label] = work / f"view_{names}.exr"
        if not files[label].exists():
            print(f"writing {files[label]} ...", flush=True)
            inputs.write_input(files[label], SIZE, DISCS, city=names)

    driver, profile = browser()
    best = {}
    try:
        for label, path in files.items():
            proc, url = start_viewer(path, work)
            try:
                runs = [measure(driver, url) for _ in range(args.repeat)]
            finally:
                proc.send_signal(signal.SIGINT)
                proc.wait(timeout=30)
            best[label] = {"page_load_ms": round(min(r[0] for r in runs) * 1000),
                           **{f"search_ms {q}": min(r[1][q] for r in runs) for q in QUERIES}}
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)

    goals = {"page_load_ms": 2000, **{f"search_ms {q}": 200 for q in QUERIES}}
    print(f"{'task':44} {'1,536':>8} {'250,000':>8} {'big/small':>9}  goal (250,000 names)")
    for key, goal in goals.items():
        s, b = best["small"][key], best["big"][key]
        verdict = "met" if b <= goal else "NOT met"
        print(f"{key:44} {s:>6} ms {b:>6} ms {b / max(s, 1):>8.2f}x  <= {goal} ms: {verdict}")
    if args.json:
        Path(args.json).write_text(json.dumps(best, indent=1))


if __name__ == "__main__":
    main()
