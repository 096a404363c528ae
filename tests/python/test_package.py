# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""`pip install .` into a fresh virtualenv (made with /usr/bin/python3 -m venv
--system-site-packages, so it sees the system numpy and OpenImageIO module) builds the package
with scikit-build-core, and the installed package works without PYTHONPATH.

The wheel is built the way IDMATTE_BUILD was (wheel_build_options): in a folder beside it, with
its generator and compiler launcher, linking its private OpenEXR. With ccache (the Makefile's
builds use it) the core, nodes and bindings then come back from what IDMATTE_BUILD compiled,
and the wheel's own steps (configure, static archives, the module's link, install) still run.

The build fetches scikit-build-core from the package index; with no index reachable the test
is skipped, any other failure fails it. Bounded: every step has a timeout."""

import os
import re
import subprocess
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SYSTEM_PYTHON = "/usr/bin/python3"
INSTALL_TIMEOUT = 1800  # a cold build of the core and bindings on a busy 2-core machine
NETWORK_ERRORS = ("NewConnectionError", "Temporary failure in name resolution",
                  "No matching distribution found for scikit-build-core", "Network is unreachable")

SMOKE = textwrap.dedent(r'''
    import json, os, sys
    import numpy as np
    import idmatte
    from idmatte import jobs
    here = os.path.dirname(idmatte.__file__)
    fixtures = sys.argv[1]
    info = {
        "file": idmatte.__file__,
        "stub": os.path.exists(os.path.join(here, "__init__.pyi")),
        "typed": os.path.exists(os.path.join(here, "py.typed")),
        "bunny": idmatte.id_hex("bunny"),
        "error_is_value_error": issubclass(idmatte.Error, ValueError),
        "jobs": callable(jobs.extract_sequence),
    }
    L = idmatte.open(os.path.join(fixtures, "psyop", "special_chars.exr")).layer()
    m = L.matte("*")
    info["matte"] = [list(m.shape), str(m.dtype), float(m.sum())]
    info["names"] = len(L.decrypt())
    out = os.path.join(sys.argv[2], "r.exr")
    idmatte.render({"width": 8, "height": 8, "objects": [
        {"name": "a", "shape": {"type": "rect", "min": [2, 2], "max": [6, 6]}}]}, out)
    info["render"] = float(idmatte.open(out).layer("CryptoObject").matte(["a"]).sum())
    print(json.dumps(info))
''')


def run(cmd, timeout, extra_env=(), **kw):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env.update(PIP_DISABLE_PIP_VERSION_CHECK="1", PIP_NO_INPUT="1", **dict(extra_env))
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env, **kw)


def cmake_cache(build_dir):
    """NAME -> value of build_dir's CMakeCache.txt ({} when it has none)."""
    path = Path(build_dir) / "CMakeCache.txt"
    if not path.is_file():
        return {}
    entries = (re.match(r"([^#/][^:=]*)(?::[A-Z]+)?=(.*)", line) for line in path.open())
    return {m.group(1): m.group(2) for m in entries if m}


def wheel_build_options(build_dir):
    """(pip arguments, environment) that build the wheel as build_dir was built.

    ccache keys an object on its compile command, with paths under its base directory made
    relative to the build folder: a sibling folder of build_dir with the same generator gives
    the same commands (cmake/idmatte_install.cmake drops the one define that told shared and
    static objects apart). The private OpenEXR is build_dir's, as the fuzz and sanitizer builds
    link it (IDMATTE_FAST_EXR_PREFIX), instead of a second download and compile."""
    cache = cmake_cache(build_dir)
    wheel_dir = Path(build_dir).with_name(Path(build_dir).name + "-wheel")
    settings = {"build-dir": str(wheel_dir)}
    # The same compiler by the same name (ccache hashes the name: c++ is not x86_64-linux-gnu-g++,
    # which scikit-build-core would take from Python's sysconfig) and the same launcher.
    for name in ("CMAKE_C_COMPILER", "CMAKE_CXX_COMPILER", "CMAKE_C_COMPILER_LAUNCHER",
                 "CMAKE_CXX_COMPILER_LAUNCHER"):
        if cache.get(name):
            settings[f"cmake.define.{name}"] = cache[name]
    if cache.get("IDMATTE_FAST_EXR_INSTALL_DIR"):
        settings["cmake.define.IDMATTE_FAST_EXR_PREFIX"] = cache["IDMATTE_FAST_EXR_INSTALL_DIR"]
    elif cache.get("IDMATTE_FAST_EXR", "ON").upper() in ("OFF", "0", "FALSE", "NO"):
        settings["cmake.define.IDMATTE_FAST_EXR"] = "OFF"
    env = {"CMAKE_BUILD_PARALLEL_LEVEL": str(os.cpu_count() or 1)}
    if cache.get("CMAKE_GENERATOR"):
        env["CMAKE_GENERATOR"] = cache["CMAKE_GENERATOR"]
    return [f"--config-settings={k}={v}" for k, v in settings.items()], env


@pytest.fixture(scope="module")
def installed_venv(tmp_path_factory, build_dir):
    if not Path(SYSTEM_PYTHON).exists():
        pytest.skip(f"{SYSTEM_PYTHON} not found")
    venv = tmp_path_factory.mktemp("venv") / "env"
    made = run([SYSTEM_PYTHON, "-m", "venv", "--system-site-packages", str(venv)], timeout=300)
    assert made.returncode == 0, made.stderr
    python = venv / "bin" / "python"
    options, env = wheel_build_options(build_dir)
    try:
        pip = run([str(python), "-m", "pip", "install", "--quiet", *options, str(REPO)],
                  timeout=INSTALL_TIMEOUT, extra_env=env, cwd=str(venv.parent))
    except subprocess.TimeoutExpired:
        pytest.fail(f"pip install . took longer than {INSTALL_TIMEOUT} s")
    if pip.returncode != 0 and any(e in pip.stderr for e in NETWORK_ERRORS):
        pytest.skip(f"no package index reachable for the build backend: {pip.stderr[-400:]}")
    assert pip.returncode == 0, f"pip install . failed:\n{pip.stdout[-2000:]}\n{pip.stderr[-4000:]}"
    return venv


def test_pip_install_in_fresh_venv(installed_venv, tmp_path, fixtures_dir, psyop_dir):
    import json

    import idmatte_reference as truth

    python = installed_venv / "bin" / "python"
    smoke = run([str(python), "-c", SMOKE, str(fixtures_dir), str(tmp_path)], timeout=300,
                cwd=str(tmp_path))  # not the repo: `import idmatte` must find the installed one
    assert smoke.returncode == 0, smoke.stderr[-3000:]
    info = json.loads(smoke.stdout.strip().splitlines()[-1])
    assert info["file"].startswith(str(installed_venv)), info["file"]
    assert "site-packages" in info["file"]
    assert info["stub"] and info["typed"] and info["jobs"] and info["error_is_value_error"]
    assert info["bunny"] == "13851a76"
    assert abs(info["render"] - 16.0) < 0.5
    t = next(iter(truth.truth_layers(str(psyop_dir / "special_chars.exr"))))
    want = t.matte_of_ids(set(t.manifest().values()))
    assert info["matte"][:2] == [list(want.shape), "float32"]
    assert abs(info["matte"][2] - float(want.sum())) < 1e-3
    assert info["names"] == len(t.manifest())


def test_pip_show_and_uninstall(installed_venv):
    python = str(installed_venv / "bin" / "python")
    show = run([python, "-m", "pip", "show", "-f", "idmatte"], timeout=120)
    assert show.returncode == 0, show.stderr
    # The wheel's version is CMakeLists.txt's project(VERSION) (pyproject.toml's regex provider).
    want = re.search(r"project\(idmatte VERSION ([0-9.]+)", (REPO / "CMakeLists.txt").read_text())
    assert f"Version: {want.group(1)}\n" in show.stdout
    files = show.stdout
    for needed in ("idmatte/__init__.py", "idmatte/__init__.pyi", "idmatte/jobs.py",
                   "idmatte/_idmatte"):
        assert needed in files, needed
    gone = run([python, "-m", "pip", "uninstall", "-y", "idmatte"], timeout=120)
    assert gone.returncode == 0, gone.stderr
    probe = run([python, "-c", "import idmatte"], timeout=60, cwd="/")
    assert probe.returncode != 0
