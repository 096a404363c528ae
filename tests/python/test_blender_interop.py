# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The sampler's EXRs read by a real Cryptomatte implementation: Blender's CryptomatteV2 node.

Each case renders a scene with `$IDMATTE_BUILD/bin/idmatte --render`, asks Blender (background,
factory settings, tests/python/blender/cryptomatte_matte.py) for the matte of a list of names,
and compares it with the matte numpy computes from the raw channels (tests/support/
idmatte_reference.py: ids hashed in plain Python, channels read with OpenImageIO as float32 and
viewed as uint32).

Tolerance: 1e-6 absolute. Both sides sum at most `depth` float32 coverages in [0, 1] for each
pixel, possibly in another order, so they may differ by a few float32 roundings
(depth * 2**-24 = 3.6e-7 for depth 6); anything larger is a real disagreement.
"""

import json
import math
import os
import shutil
import subprocess

import numpy as np
import pytest

import idmatte_reference as truth

HERE = os.path.dirname(os.path.abspath(__file__))
BLENDER_SCRIPT = os.path.join(HERE, "blender", "cryptomatte_matte.py")
BUILD = os.environ.get("IDMATTE_BUILD", "/work/main/build")
IDMATTE = os.path.join(BUILD, "bin", "idmatte")
BLENDER = shutil.which("blender") or ("/usr/bin/blender" if os.path.exists("/usr/bin/blender") else None)

WIDTH, HEIGHT = 120, 80


def scene(split=False, manifest="embedded"):
    """Two namespaced bunnies (one motion-blurred) and a flower with a transparent petal."""

    def disc(name, material, cx, cy, r, z, **extra):
        o = {"name": name, "material": material, "z": z,
             "shape": {"type": "disc", "center": [cx, cy], "radius": r}}
        o.update(extra)
        return o

    return {
        "version": 1, "width": WIDTH, "height": HEIGHT, "samples": 16, "seed": 3,
        "filter": {"type": "gaussian", "width": 2.0}, "depth": 6,
        "split": split, "manifest": manifest,
        "objects": [
            {"name": "set:ground", "material": "grass", "z": 50, "color": [0.2, 0.5, 0.2],
             "shape": {"type": "rect", "min": [-5, 55], "max": [125, 85]}},
            disc("bunny1:body", "fur", 30.5, 50, 14, 10),
            disc("bunny1:head", "fur", 43, 33, 8, 9),
            {"name": "bunny1:ear_l", "material": "fur", "z": 11,
             "shape": {"type": "polygon", "points": [[40, 28], [36, 8], [39.5, 7], [45, 27]]}},
            disc("bunny2:body", "fur", 75, 55, 11, 20, motion=[8, 0]),
            disc("bunny2:head", "fur", 86, 41, 7, 19, motion=[8, 0]),
            disc("flower:petal1", "petal", 104, 20, 6, 30),
            disc("flower:petal5", "petal_glass", 98, 28, 6, 29, opacity=0.45),
            disc("flower:center", "pollen", 104, 27, 4, 28),
        ],
    }


def require_tools():
    if BLENDER is None:
        pytest.skip("!!! BLENDER NOT INSTALLED: the Blender interop test did NOT run "
                    "(apt-get install blender, or `make test-deps`) !!!")
    if not os.access(IDMATTE, os.X_OK):
        pytest.skip(f"!!! {IDMATTE} IS MISSING: build the CLI first (make build); "
                    "the Blender interop test did NOT run !!!")


def render(tmp_path, scene_dict, name="render.exr"):
    scene_path = tmp_path / "scene.json"
    scene_path.write_text(json.dumps(scene_dict))
    out = tmp_path / name
    proc = subprocess.run([IDMATTE, "--render", str(scene_path), "-o", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f"idmatte --render failed:\n{proc.stdout}\n{proc.stderr}"
    return out


def blender_matte(exr, layer, matte_id, out_dir):
    out_dir.mkdir(parents=True, exist_ok=True)
    cmd = [BLENDER, "--background", "--factory-startup", "--python", BLENDER_SCRIPT, "--",
           str(exr), layer, matte_id, str(out_dir), str(WIDTH), str(HEIGHT)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0 and "IDMATTE_BLENDER_OK" in proc.stdout, \
        f"Blender failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    import OpenImageIO as oiio
    buf = oiio.ImageBuf(str(out_dir / "matte_0001.exr"))
    assert not buf.has_error, buf.geterror()
    pixels = np.asarray(buf.get_pixels(oiio.FLOAT), dtype=np.float32)
    assert pixels.shape[:2] == (HEIGHT, WIDTH)
    return pixels[:, :, 0]


def numpy_matte(exr, layer, names):
    layers = [L for L in truth.truth_layers(str(exr)) if L.name == layer]
    assert len(layers) == 1, f"{exr}: layer {layer} not found"
    L = layers[0]
    assert L.depth == 6
    assert all(f == "float" for f in L.id_formats)
    kind = L.attrs.get("hash", "MurmurHash3_32")
    return L.matte_of_ids({truth.hash_name(n, kind) for n in names})


# (layer, Blender's matte_id list, names for numpy, area the matte should roughly sum to)
CASES = [
    ("CryptoObject", "body", ["body"], math.pi * (14 ** 2 + 11 ** 2)),
    ("CryptoAsset", "bunny1", ["bunny1"], None),
    ("CryptoObject", "petal1, petal5", ["petal1", "petal5"], None),
    ("CryptoMaterial", "fur", ["fur"], None),
]


@pytest.mark.parametrize("layer,matte_id,names,area", CASES,
                         ids=[f"{c[0]}-{c[1].replace(', ', '+')}" for c in CASES])
def test_blender_matte_matches_numpy(tmp_path, layer, matte_id, names, area):
    require_tools()
    exr = render(tmp_path, scene())
    expected = numpy_matte(exr, layer, names)
    assert expected.sum() > 50.0, "the names select nothing: the test would prove nothing"
    if area is not None:
        # The bodies do not overlap anything nearer than the ground: the matte is their area
        # (2% covers the filter's and the samples' noise on a 150-pixel outline).
        assert abs(float(expected.sum()) - area) < 0.02 * area
    got = blender_matte(exr, layer, matte_id, tmp_path / "blender")
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6)


def test_blender_reads_split_files(tmp_path):
    # Embedded manifests: Blender 3.4's node lists only layers with an inline manifest (it
    # ignores `manif_file`), so the sidecar variant is checked against numpy alone below.
    require_tools()
    render(tmp_path, scene(split=True), name="shot.exr")
    exr = tmp_path / "shot.CryptoAsset.exr"
    assert exr.exists()
    assert not (tmp_path / "shot.exr").exists()
    expected = numpy_matte(exr, "CryptoAsset", ["flower"])
    assert expected.sum() > 50.0
    got = blender_matte(exr, "CryptoAsset", "flower", tmp_path / "blender")
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6)


def test_split_sidecar_files_agree_with_the_single_file(tmp_path):
    # Same scene and seed: the split, sidecar encoding holds exactly the single file's ranks and
    # its sidecar the same manifest (no Blender needed, only the CLI).
    if not os.access(IDMATTE, os.X_OK):
        pytest.skip(f"!!! {IDMATTE} IS MISSING: build the CLI first (make build) !!!")
    single = render(tmp_path, scene(), name="single.exr")
    render(tmp_path, scene(split=True, manifest="sidecar"), name="shot.exr")
    for layer in ("CryptoObject", "CryptoMaterial", "CryptoAsset"):
        part = tmp_path / f"shot.{layer}.exr"
        assert (tmp_path / f"shot.{layer}.json").exists()
        (a,) = [L for L in truth.truth_layers(str(single)) if L.name == layer]
        (b,) = [L for L in truth.truth_layers(str(part)) if L.name == layer]
        assert b.attrs["manif_file"] == f"shot.{layer}.json"
        assert "manifest" not in b.attrs
        assert a.manifest() == b.manifest() and len(a.manifest()) > 0
        np.testing.assert_array_equal(a.ids, b.ids)
        np.testing.assert_array_equal(a.coverage.view(np.uint32), b.coverage.view(np.uint32))
