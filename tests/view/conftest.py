# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Fixtures of the browser viewer's tests: rendered scenes, a running `idmatte view` server
(the real command line, in a subprocess) and a headless Chromium driven by Selenium.

The browser is Debian's chromium with chromium-driver (`make test` installs them); nothing here
downloads a browser. Without them the browser tests fail, they are never skipped.

Ground truth comes from tests/support/idmatte_reference.py, which decodes the EXRs itself.
"""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

REPO = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("IDMATTE_BUILD", REPO / "build"))
PYTHONPATH = os.environ.get("PYTHONPATH") or str(BUILD / "python")
ARTIFACTS = BUILD / "test-artifacts"
CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"

if str(BUILD / "python") not in sys.path and not os.environ.get("PYTHONPATH"):
    sys.path.insert(0, str(BUILD / "python"))
import idmatte  # noqa: E402

import idmatte_reference as ref  # noqa: E402  (tests/conftest.py puts tests/support on the path)

#: A 3-frame sequence: `mover` crosses the frame, `still` stays (frame f: mover at x = 20 + 40 f).
SEQUENCE_FRAMES = (1, 2, 3)


def sequence_scene(frame):
    return {
        "version": 1, "width": 160, "height": 90, "samples": 4, "seed": 3,
        "objects": [
            {"name": "back", "z": 100, "color": [0.2, 0.2, 0.2],
             "shape": {"type": "rect", "min": [0, 0], "max": [160, 90]}},
            {"name": "still", "z": 20, "color": [0.2, 0.6, 0.2],
             "shape": {"type": "rect", "min": [100, 50], "max": [150, 85]}},
            {"name": "mover", "z": 10, "color": [0.9, 0.3, 0.2],
             "shape": {"type": "disc", "center": [20 + 40 * frame, 30], "radius": 14}},
        ],
    }


@pytest.fixture(scope="session")
def demo_exr(tmp_path_factory):
    """examples/demo.json rendered once: the README's demo scene."""
    path = tmp_path_factory.mktemp("demo") / "render.exr"
    idmatte.render(str(REPO / "examples" / "demo.json"), str(path))
    return path


@pytest.fixture(scope="session")
def sequence_pattern(tmp_path_factory):
    folder = tmp_path_factory.mktemp("seq")
    for f in SEQUENCE_FRAMES:
        idmatte.render(sequence_scene(f), str(folder / f"shot.{f:04d}.exr"))
    return str(folder / "shot.####.exr")


#: A production-scale manifest (issue 22): 1,536 visible props among 250,000 city names
#: (/city/block_BBBB/prop_PPP/geo), written by bench/inputs.py with numpy and OpenImageIO.
CITY_NAMES = 250_000
CITY_DISCS = 1536


@pytest.fixture(scope="session")
def city_exr(tmp_path_factory):
    sys.path.insert(0, str(REPO / "bench"))
    import inputs
    path = tmp_path_factory.mktemp("city") / "city.exr"
    inputs.write_input(path, (480, 270), CITY_DISCS, city=CITY_NAMES)
    return path


class Truth:
    """A layer decoded by the reference: names, the ranked ids at a pixel, mattes of names."""

    def __init__(self, path, layer="CryptoObject"):
        (self.layer,) = [t for t in ref.truth_layers(path) if t.name == layer]
        self.manifest = self.layer.manifest()          # name -> id bits
        self.names = {v: k for k, v in self.manifest.items()}

    def top_name(self, x, y):
        """The name the eyedropper adds at (x, y) on an empty list: the highest-ranked id that
        is not 0 and has coverage > 0."""
        for k in range(self.layer.depth):
            i, c = int(self.layer.ids[y, x, k]), float(self.layer.coverage[y, x, k])
            if i != 0 and c > 0:
                return self.names[i]
        raise AssertionError(f"nothing to pick at ({x}, {y})")

    def matte(self, names):
        return self.layer.matte_of_ids({self.manifest[n] for n in names})


def to_8bit(matte):
    """The page's 8-bit matte of a float matte, computed here independently."""
    return np.floor(np.clip(matte, 0.0, 1.0) * 255.0 + 0.5).astype(np.int32)


def decode_png(data):
    """PNG bytes -> uint8 array (h, w, channels), read by OpenImageIO (not the server's Pillow)."""
    with tempfile.NamedTemporaryFile(suffix=".png") as f:
        f.write(data)
        f.flush()
        inp = oiio.ImageInput.open(f.name)
        assert inp, oiio.geterror()
        spec = inp.spec()
        px = inp.read_image(0, 0, 0, spec.nchannels, "uint8")
        inp.close()
    return np.asarray(px).reshape(spec.height, spec.width, spec.nchannels)


class Server:
    """`python3 -m idmatte.view ARGS` (or another command) running until stop()."""

    def __init__(self, args, save_dir, command=None):
        env = dict(os.environ, PYTHONPATH=PYTHONPATH, PYTHONUNBUFFERED="1")
        command = command or [sys.executable, "-m", "idmatte.view"]
        self.save_dir = Path(save_dir)
        self.proc = subprocess.Popen(
            command + [str(a) for a in args] + ["--save-dir", str(save_dir)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        deadline = time.monotonic() + 60
        line = ""
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            m = re.search(r"(http://127\.0\.0\.1:(\d+)/\?token=([A-Za-z0-9_-]+))", line)
            if m:
                self.url, self.port, self.token = m.group(1), int(m.group(2)), m.group(3)
                self.base = f"http://127.0.0.1:{self.port}"
                return
            if self.proc.poll() is not None:
                break
        self.proc.kill()
        raise AssertionError(f"the viewer did not start: {line!r} {self.proc.stderr.read()!r}")

    def request(self, path, body=None, token=True, headers=None, raw=None):
        """(status, headers, body bytes) of GET path (POST when body/raw is given)."""
        sep = "&" if "?" in path else "?"
        url = self.base + path + (f"{sep}token={self.token}" if token else "")
        data = raw if raw is not None else (None if body is None else json.dumps(body).encode())
        req = urllib.request.Request(url, data=data, headers=dict(headers or {}))
        if data is not None and "Content-Type" not in (headers or {}):
            req.add_header("Content-Type", "application/json")
        try:
            with urllib.request.urlopen(req, timeout=30) as r:
                return r.status, r.headers, r.read()
        except urllib.error.HTTPError as e:
            return e.code, e.headers, e.read()

    def json(self, path, body=None):
        status, _, data = self.request(path, body)
        assert status == 200, (path, status, data)
        return json.loads(data)

    def matte(self, width=0):
        """The matte the page shows, fetched through its own endpoint, as uint8 (h, w)."""
        status, headers, data = self.request(f"/api/image?view=matte&w={width}&format=png")
        assert status == 200 and headers["Content-Type"] == "image/png", (status, data[:200])
        return decode_png(data)[..., 0]

    def stop(self):
        """Ctrl-C, as a user stops it; returns (exit code, the rest of stdout)."""
        if not hasattr(self, "stopped"):
            if self.proc.poll() is None:
                self.proc.send_signal(signal.SIGINT)
            try:
                out, _ = self.proc.communicate(timeout=20)
                self.stopped = (self.proc.returncode, out)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.stopped = (None, self.proc.communicate()[0])
        return self.stopped


@pytest.fixture
def start_server(tmp_path):
    servers = []

    def start(*args, save_dir=None, command=None):
        save = save_dir or tmp_path / "saves"
        save.mkdir(exist_ok=True)
        s = Server(args, save, command)
        servers.append(s)
        return s

    yield start
    # Every server outlived its test's requests and stops cleanly on Ctrl-C.
    results = [s.stop() for s in servers]
    for code, out in results:
        assert code == 0 and "stopped" in out, (code, out)


@pytest.fixture(scope="session")
def chromium():
    """A headless Chromium (Debian's, through chromium-driver), one per test session."""
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not shutil.which(p)]
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        missing.append("python3-selenium")
    if missing:
        pytest.fail(f"browser tests need {', '.join(missing)} (Debian: chromium chromium-driver "
                    "python3-selenium; `make test` installs them)", pytrace=False)
    profile = tempfile.mkdtemp(prefix="idmatte-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
              "--no-first-run", "--disable-background-networking", "--disable-component-update",
              "--disable-sync", "--disable-extensions", "--force-color-profile=srgb",
              "--force-device-scale-factor=1", "--window-size=1400,860",
              f"--user-data-dir={profile}"):
        options.add_argument(a)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    driver.set_page_load_timeout(60)
    yield driver
    driver.quit()
    shutil.rmtree(profile, ignore_errors=True)
