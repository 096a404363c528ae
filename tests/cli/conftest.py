# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""End-to-end tests of the `idmatte` command (OIIO testsuite style: run the real binary,
compare its files with truth computed independently in cli_truth.py and
tests/support/idmatte_reference.py).

Environment:
  IDMATTE_BUILD     the CMake build folder holding bin/idmatte (default /work/main/build)
  IDMATTE_FIXTURES  the fixtures folder (default tests/data: tests/support/idmatte_paths.py)
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

import idmatte_paths

sys.path.insert(0, str(Path(__file__).resolve().parent))

TIMEOUT = 120  # seconds; every subprocess is bounded


def _binary():
    build = Path(os.environ.get("IDMATTE_BUILD", "/work/main/build"))
    return build / "bin" / "idmatte"


@pytest.fixture(scope="session")
def idmatte_bin():
    b = _binary()
    if not b.exists():
        pytest.fail(f"{b} does not exist: build first (IDMATTE_BUILD={b.parent.parent})")
    return b


@pytest.fixture(scope="session")
def psyop():
    return idmatte_paths.psyop()


class Runner:
    def __init__(self, binary):
        self.binary = binary

    def __call__(self, *args, cwd=None, timeout=TIMEOUT, env=None, check=None, preexec_fn=None):
        """Run idmatte; returns CompletedProcess with text stdout/stderr."""
        e = dict(os.environ)
        e.pop("OCIO", None)
        if env:
            e.update(env)
        p = subprocess.run([str(self.binary)] + [str(a) for a in args], cwd=cwd,
                           capture_output=True, text=True, timeout=timeout, env=e,
                           preexec_fn=preexec_fn)
        if check is not None:
            assert p.returncode == check, (p.returncode, p.stdout, p.stderr)
        return p


@pytest.fixture(scope="session")
def run(idmatte_bin):
    return Runner(idmatte_bin)


@pytest.fixture(scope="session")
def scene_file(tmp_path_factory):
    """A small scene with the names lists like to trip over (commas, namespaces)."""
    d = tmp_path_factory.mktemp("scene")
    scene = {
        "version": 1, "width": 96, "height": 64, "samples": 16, "seed": 3,
        "objects": [
            {"name": "bunny1:body", "material": "fur", "z": 1.0, "color": [0.8, 0.7, 0.6],
             "shape": {"type": "disc", "center": [30.5, 30], "radius": 14}},
            {"name": "ground", "z": 5.0, "color": [0.2, 0.3, 0.2],
             "shape": {"type": "rect", "min": [0, 40], "max": [96, 64]}},
            {"name": "comma, inside", "z": 0.5, "opacity": 0.5,
             "shape": {"type": "rect", "min": [50, 8], "max": [80, 36]}},
        ],
    }
    p = d / "scene.json"
    p.write_text(json.dumps(scene))
    return p


@pytest.fixture(scope="session")
def render_file(run, scene_file):
    out = scene_file.parent / "render.exr"
    if not out.exists():
        run("--render", scene_file, "-o", out, check=0)
    return out
