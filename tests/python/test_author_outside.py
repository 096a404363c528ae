# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The outside reader of what authoring writes: cryptomatte-api (PyPI `cryptomatte-api`, its own
EXR reader and decoder) reads the merged, encrypted and packed files idmatte writes, and every
mask it gives equals idmatte's matte of that name to 1e-6.

cryptomatte-api is installed once per build folder into a venv over the system site-packages
($IDMATTE_BUILD/venv-cryptomatte-api, as bench/run_bench.py does; a wheel: seconds). When PyPI
cannot be reached the install fails and so does this test: the comparison is part of the suite,
not optional. The venv's Python runs only cryptomatte-api, never idmatte."""

import fcntl
import json
import subprocess
import sys
import time

import numpy as np
import pytest

import holdout_scene
import idmatte

VENV_NAME = "venv-cryptomatte-api"

# Run by the venv's Python: every mask of every layer of each file, saved to one .npz.
READER = r"""
import json, sys
import numpy as np
import cryptomatte_api as capi
out, paths = sys.argv[1], sys.argv[2:]
arrays, index = {}, []
for f, path in enumerate(paths):
    for l, cm in enumerate(capi.Cryptomatte.load(path)):
        md = cm.metadata()
        names = list(md.manifest().names())
        for n, name in enumerate(names):
            key = f"m{f}_{l}_{n}"
            arrays[key] = np.asarray(cm.mask(name), dtype=np.float32)
            index.append([path, md.name(), name, key])
np.savez(out, **arrays)
print(json.dumps(index))
"""


@pytest.fixture(scope="session")
def capi_python(build_dir):
    """The venv's python with cryptomatte-api importable (made on first use, then reused)."""
    venv = build_dir / VENV_NAME
    py = venv / "bin" / "python"
    build_dir.mkdir(parents=True, exist_ok=True)
    with open(build_dir / f"{VENV_NAME}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # one install at a time, however the suites run
        check = [str(py), "-c", "import cryptomatte_api"]
        if py.exists() and subprocess.run(check, capture_output=True).returncode == 0:
            return py
        t = time.perf_counter()
        made = subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)],
                              capture_output=True, text=True, timeout=300)
        if made.returncode:
            pytest.fail(f"cannot make the venv {venv}: {made.stderr.strip()}")
        pip = subprocess.run([str(py), "-m", "pip", "install", "-q", "--disable-pip-version-check",
                              "cryptomatte-api"], capture_output=True, text=True, timeout=600)
        if pip.returncode:
            pytest.fail("cannot install cryptomatte-api from PyPI into "
                        f"{venv} (is PyPI reachable?): {pip.stderr.strip()[-2000:]}")
        print(f"cryptomatte-api installed into {venv} in {time.perf_counter() - t:.1f} s")
    return py


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """The merged, encrypted and packed files, written by idmatte from holdout renders."""
    d = tmp_path_factory.mktemp("outside")
    renders = {}
    for key, scene in (("no_fg", holdout_scene.with_holdouts("fg")),
                       ("no_bg", holdout_scene.with_holdouts("bg")),
                       ("full", holdout_scene.SCENE)):
        renders[key] = d / f"{key}.exr"
        idmatte.render(scene, str(renders[key]))
    a, b = idmatte.open(str(renders["no_fg"])), idmatte.open(str(renders["no_bg"]))
    names = ("CryptoObject", "CryptoMaterial", "CryptoAsset")
    merged = [idmatte.merge(a.layer(n), b.layer(n), mode="plus") for n in names]
    idmatte.write_layers(d / "merged.exr", merged, beauty=idmatte.merge_beauty(a, b, mode="plus"))
    with pytest.warns(UserWarning, match="depth 4 drops coverage"):  # truncated on purpose
        over = idmatte.merge(a.layer("CryptoObject"), b.layer("CryptoObject"), drop_b="bg2",
                             depth=4)
    idmatte.write_layers(d / "over.exr", [over])
    full = idmatte.open(str(renders["full"])).layer("CryptoObject")
    h, w = full.matte("fg1").shape
    roto = np.clip((np.arange(w)[None, :] - 10) / 30.0, 0, 1).astype(np.float32) * np.ones((h, 1), np.float32)
    enc = full.encrypt("roto_car", roto, mode="under")
    idmatte.write_layers(d / "encrypted.exr", [enc])
    idmatte.pack([renders["full"], (renders["no_fg"], {"CryptoObject": "ObjectNoFg",
                                                       "CryptoMaterial": "MaterialNoFg",
                                                       "CryptoAsset": "AssetNoFg"})],
                 d / "packed.exr")
    return d, [d / f for f in ("merged.exr", "over.exr", "encrypted.exr", "packed.exr")]


def test_cryptomatte_api_reads_what_authoring_writes(capi_python, written, tmp_path):
    d, paths = written
    npz = tmp_path / "masks.npz"
    p = subprocess.run([str(capi_python), "-c", READER, str(npz)] + [str(x) for x in paths],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    index = json.loads(p.stdout)
    masks = np.load(npz)
    seen = {}
    for path, layer_name, name, key in index:
        seen.setdefault((path, layer_name), set()).add(name)
        mine = idmatte.open(path).layer(layer_name).matte(idmatte.escape_name(name))
        theirs = masks[key]
        assert theirs.shape == mine.shape, (path, layer_name, name)
        assert np.abs(theirs - mine).max() <= 1e-6, (path, layer_name, name)
    # Every layer of every file was read, with every manifest name (the new ones included).
    for path in paths:
        f = idmatte.open(str(path))
        for layer_name in f.layers:
            assert seen.get((str(path), layer_name)) == set(f.layer(layer_name).manifest), (path, layer_name)
    assert "roto_car" in seen[(str(d / "encrypted.exr"), "CryptoObject")]
    assert {"ObjectNoFg", "CryptoObject"} <= {l for p_, l in seen if p_ == str(d / "packed.exr")}
