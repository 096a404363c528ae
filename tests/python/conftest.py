# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Shared pytest setup of the Python suites.

Environment:
  IDMATTE_FIXTURES  the fixtures folder (default tests/data: tests/support/idmatte_paths.py)
  IDMATTE_BUILD     the CMake build folder (default <repo>/build); its python/ folder is put on
                    sys.path when idmatte is not importable already (PYTHONPATH wins)

Fixtures for the API tests: `psyop_dir` (fails when the fixtures are absent), `build_dir`,
`crypto_exr` (writes synthetic ranked ID-coverage EXRs with OpenImageIO's Python module, never
through idmatte) and `demo_render` (a scene rendered once per session by idmatte.render).
"""

import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest

import idmatte_paths

REPO = Path(__file__).resolve().parents[2]


def _build_dir():
    env = os.environ.get("IDMATTE_BUILD")
    return Path(env) if env else REPO / "build"


BUILD = _build_dir()

try:
    import idmatte  # noqa: F401
except ImportError:
    if (BUILD / "python" / "idmatte").is_dir():
        sys.path.insert(0, str(BUILD / "python"))


@pytest.fixture(scope="session")
def fixtures_dir():
    return idmatte_paths.FIXTURES


@pytest.fixture(scope="session")
def psyop_dir():
    return idmatte_paths.psyop()


@pytest.fixture(scope="session")
def build_dir():
    return BUILD


from idmatte_reference import write_crypto_exr  # noqa: E402  (the independent encoder)


@pytest.fixture
def crypto_exr(tmp_path):
    """Factory: crypto_exr(name, ids, coverage, **options) -> path (see write_crypto_exr)."""

    def make(name, ids, coverage, **options):
        return write_crypto_exr(tmp_path / name, ids, coverage, **options)

    return make


# ----------------------------------------------------------------------------------------------
# A rendered scene (the sampler), with namespaced names and names that need list escaping.

DEMO_SCENE = {
    "version": 1, "width": 160, "height": 120, "samples": 16, "seed": 3,
    "depth": 6, "strip_namespaces": False,
    "objects": [
        {"name": "set:ground", "material": "grass", "z": 10,
         "shape": {"type": "rect", "min": [0, 80], "max": [160, 120]}},
        {"name": "bunny1:body", "material": "fur", "z": 5,
         "shape": {"type": "disc", "center": [40.5, 70], "radius": 22}},
        {"name": "bunny2:body", "material": "fur", "z": 4, "opacity": 0.5,
         "shape": {"type": "disc", "center": [60, 60], "radius": 18}},
        {"name": "comma, inside", "material": "paint", "z": 3,
         "shape": {"type": "rect", "min": [100, 20], "max": [140, 50]}},
        {"name": "star*name", "material": "paint", "z": 2,
         "shape": {"type": "polygon", "points": [[110, 60], [150, 70], [120, 100]]}},
    ],
}


@pytest.fixture(scope="session")
def demo_render(tmp_path_factory):
    """Path of DEMO_SCENE rendered by idmatte.render (once per session)."""
    import idmatte

    out = tmp_path_factory.mktemp("render") / "demo.exr"
    idmatte.render(DEMO_SCENE, str(out))
    return out


SEQUENCE_FRAMES = (1, 2, 3, 4, 5)  # 3 is missing, 4 is truncated


@pytest.fixture(scope="session")
def render_sequence(tmp_path_factory):
    """A short rendered sequence shot.NNNN.exr in its own folder, returns its `####` pattern.

    Frames 1, 2 and 5 are good renders of a bunny moving right; frame 3 does not exist and
    frame 4 is cut in half (its header reads, its pixels do not)."""
    import idmatte

    folder = tmp_path_factory.mktemp("sequence")
    for frame in (1, 2, 4, 5):
        scene = json.loads(json.dumps(DEMO_SCENE))
        scene["width"], scene["height"] = 96, 64
        scene["objects"][1]["shape"]["center"] = [20.0 + 8 * frame, 40]
        idmatte.render(scene, str(folder / f"shot.{frame:04d}.exr"))
    bad = folder / "shot.0004.exr"
    data = bad.read_bytes()
    bad.write_bytes(data[: len(data) // 2])
    return str(folder / "shot.####.exr")
