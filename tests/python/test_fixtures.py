# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Every layer of every fixture EXR, decoded by idmatte, against the independent decoder of
tests/support/idmatte_reference.py (OpenImageIO's Python module + numpy + FORMAT.md's hashing
written in Python).

Run: PYTHONPATH=$IDMATTE_BUILD/python /usr/bin/python3 -m pytest tests/python/test_fixtures.py
"""

import glob
import json
import os

import numpy as np
import pytest

import idmatte_paths
import idmatte_reference as truth

PSYOP = str(idmatte_paths.psyop())
EXRS = sorted(glob.glob(os.path.join(PSYOP, "*.exr")))

# FORMAT.md: name -> hex of the id bits.
VECTORS = {
    "hello": "248bfa47", "cube": "d9682f08", "sphere": "591e9a8d", "plane": "2e2136b8",
    "torus": "f19c73fd", "bunny": "13851a76", "set": "5ecc6fe8", "heroflower": "6b2b718d",
    "равнина": "9623511e", "mädchen": "6a4e5613", "": "00800000",
}


def _layers():
    assert EXRS, f"no fixture EXRs in {PSYOP}"
    out = []
    for path in EXRS:
        for layer in truth.truth_layers(path):
            out.append(layer)
    return out


TRUTH_LAYERS = _layers()
LAYER_IDS = [f"{os.path.basename(t.path)}:{t.name}" for t in TRUTH_LAYERS]


@pytest.fixture(scope="module")
def idmatte():
    import idmatte as module  # built into $IDMATTE_BUILD/python (conftest adds it)

    return module


def _open_layer(idmatte, t):
    return idmatte.open(t.path).layer(t.name)


# ----------------------------------------------------------------------------------------------
# The independent hash itself, checked against FORMAT.md first.


def test_truth_hash_vectors():
    for name, hex_ in VECTORS.items():
        assert "%08x" % truth.hash_name(name) == hex_, name
    assert truth.murmur3_32("flowerA.flowerA_petal11.:778".encode()) == 0x000586A5
    assert truth.hash_name("flowerA.flowerA_petal11.:778") == 0x008586A5
    assert truth.djb2(b"hello") == 0x0F923099
    assert truth.fix_exponent(0) == 0x00800000
    assert truth.fix_exponent(0x7F800000) == 0x7F000000


def test_fixture_set_is_complete():
    names = {os.path.basename(p) for p in EXRS}
    assert names == {
        "cornellBox_CryptoWildcard.0001.exr", "cornellBox_CryptoWildcard.0002.exr",
        "multichannel.exr", "sidecar_manifest.exr", "special_chars.exr",
    }
    assert len(TRUTH_LAYERS) == 7


def test_hash_api_matches_truth(idmatte):
    for name, hex_ in VECTORS.items():
        assert idmatte.id_hex(name) == hex_, name
        f = np.float32(idmatte.name_to_id(name))
        assert "%08x" % int(f.view(np.uint32)) == hex_, name
    assert idmatte.id_hex("flowerA.flowerA_petal11.:778") == "008586a5"


def test_bunny_manifest_corpus(idmatte):
    with open(os.path.join(PSYOP, "bunny_CryptoObject_manifest.json"), encoding="utf-8") as f:
        manifest = json.load(f)
    assert len(manifest) == 32166
    needs_fix = 0
    for name, hex_ in manifest.items():
        h = truth.murmur3_32(name.encode("utf-8"))
        assert "%08x" % truth.fix_exponent(h) == hex_, name
        assert idmatte.id_hex(name) == hex_, name
        needs_fix += truth.fix_exponent(h) != h
    assert needs_fix == 249


# ----------------------------------------------------------------------------------------------
# Every layer of every fixture.


@pytest.mark.parametrize("t", TRUTH_LAYERS, ids=LAYER_IDS)
def test_layer_header(idmatte, t):
    f = idmatte.open(t.path)
    assert t.name in f.layers
    L = f.layer(t.name)
    x, y, w, h = t.data_window
    fx, fy, fw, fh = t.display_window
    assert L.depth == t.depth == 6
    assert tuple(L.data_window) == (x, y, x + w, y + h)
    assert tuple(L.display_window) == (fx, fy, fx + fw, fy + fh)
    assert t.id_formats == ["float"] * t.depth
    manifest = L.manifest
    expected = {name: "%08x" % bits for name, bits in t.manifest().items()}
    assert manifest == expected
    # Every id in the pixels is 0 or named by the manifest (these files are complete).
    named = set(t.manifest().values()) | {0}
    assert set(np.unique(t.ids).tolist()) <= named


@pytest.mark.parametrize("t", TRUTH_LAYERS, ids=LAYER_IDS)
def test_every_manifest_name(idmatte, t):
    L = _open_layer(idmatte, t)
    manifest = t.manifest()
    assert manifest, t.path
    covered = 0
    for name in manifest:
        want = t.matte_of_ids({truth.hash_name(name)})
        got = L.matte([idmatte.escape_name(name)])
        assert got.dtype == np.float32
        assert got.shape == want.shape == (t.data_window[3], t.data_window[2])
        assert np.array_equal(got, want), f"{t.path}: {t.name}: {name!r}"
        covered += bool(want.any())
    assert covered > 0


@pytest.mark.parametrize("t", TRUTH_LAYERS, ids=LAYER_IDS)
def test_whole_manifest_plus_null(idmatte, t):
    L = _open_layer(idmatte, t)
    manifest = t.manifest()
    entries = [idmatte.escape_name(n) for n in manifest] + ["<0>"]
    got = L.matte(entries)
    # Per pixel: the summed coverage of the ranks whose id is in the manifest or 0, in rank order.
    allowed = np.array(sorted(set(manifest.values()) | {0}), dtype=np.uint32)
    want = np.zeros(t.ids.shape[:2], dtype=np.float32)
    for k in range(t.depth):
        want = want + np.where(np.isin(t.ids[:, :, k], allowed), t.coverage[:, :, k], np.float32(0))
    want = want.astype(np.float32)
    assert np.array_equal(got, want)
    # The same list as text gives the same matte.
    assert np.array_equal(L.matte(idmatte.format_list(entries)), want)
    # Every rank's id is allowed here, so this is also the sum of all coverage.
    assert np.allclose(want, t.coverage.sum(axis=2, dtype=np.float64), atol=1e-6)


@pytest.mark.parametrize("t", TRUTH_LAYERS, ids=LAYER_IDS)
def test_pick_matches_truth(idmatte, t):
    L = _open_layer(idmatte, t)
    ids, cov = t.ids, t.coverage
    x0, y0 = t.data_window[0], t.data_window[1]
    rng = np.random.default_rng(5)
    h, w = ids.shape[:2]
    names = {v: k for k, v in sorted(t.manifest().items(), reverse=True)}
    for _ in range(60):
        py, px = int(rng.integers(h)), int(rng.integers(w))
        want = None
        for k in range(t.depth):
            if ids[py, px, k] != 0 and cov[py, px, k] > 0:
                want = k
                break
        got = L.pick(x0 + px, y0 + py)
        if want is None:
            assert not got["found"]
            continue
        assert got["found"]
        assert got["rank"] == want
        assert got["id"] == "%08x" % int(ids[py, px, want])
        assert got["coverage"] == cov[py, px, want]
        assert got["name"] == names.get(int(ids[py, px, want]))
        # Remove with that name in the list finds the same id.
        rem = L.pick(x0 + px, y0 + py, "remove", [got["entry"]])
        assert rem["found"] and rem["id"] == got["id"]
        assert rem["entries"] == []


# ----------------------------------------------------------------------------------------------
# File-specific properties.


def _truth(file, layer):
    for t in TRUTH_LAYERS:
        if os.path.basename(t.path) == file and t.name == layer:
            return t
    raise AssertionError(f"{file}: no layer {layer}")


@pytest.mark.parametrize("frame", ["0001", "0002"])
def test_cornell_box(idmatte, frame):
    t = _truth(f"cornellBox_CryptoWildcard.{frame}.exr", "uCryptoWildcard")
    L = _open_layer(idmatte, t)
    assert tuple(L.data_window) == (167, 0, 793, 540)
    assert tuple(L.display_window) == (0, 0, 960, 540)
    assert L.matte("<0>").shape == (540, 626)
    # V-Ray's ranks are not sorted by coverage.
    assert (t.coverage[:, :, 1:] > t.coverage[:, :, :-1]).any()
    h = truth.hash_name
    # Wildcard-like names: the escaped name is literal, the bare text a pattern.
    assert np.array_equal(L.matte([idmatte.escape_name("has_*_asterisk")]),
                          t.matte_of_ids({h("has_*_asterisk")}))
    assert np.array_equal(L.matte(["has_*_asterisk"]),
                          t.matte_of_ids({h("has_*_asterisk"), h("has_n_asterisk")}))
    assert np.array_equal(L.matte("rect_[_top"), t.matte_of_ids({h("rect_[_top")}))
    assert np.array_equal(L.matte(r'"Rect_\\[\\]_right", rect_\]\[_bot'),
                          t.matte_of_ids({h("Rect_[]_right"), h("rect_][_bot")}))
    assert np.array_equal(L.matte(["Rect_*"]),
                          t.matte_of_ids({h("Rect_[]_right"), h("Rect_]_left")}))
    assert t.matte_of_ids({h("rect_[_top")}).any()


def test_multichannel_tiled_three_layers(idmatte):
    import OpenImageIO as oiio

    path = os.path.join(PSYOP, "multichannel.exr")
    inp = oiio.ImageInput.open(path)
    assert inp.spec().tile_width == 64
    inp.close()
    f = idmatte.open(path)
    assert sorted(f.layers) == ["crypto_asset", "crypto_material", "crypto_object"]
    for name in f.layers:
        t = _truth("multichannel.exr", name)
        L = f.layer(name)
        assert L.matte("*").shape == (128, 128)
        assert np.array_equal(L.matte("*"), t.matte_of_ids(set(t.manifest().values())))
    with pytest.raises(idmatte.Error, match="crypto_asset"):
        f.layer("crypto")


def test_sidecar(idmatte):
    t = _truth("sidecar_manifest.exr", "crypto_asset")
    L = _open_layer(idmatte, t)
    assert L.manifest_source == "sidecar"
    with open(os.path.join(PSYOP, "sidecar_manifest.crypto_asset.json"), encoding="utf-8") as f:
        assert L.manifest == json.load(f)
    assert L.channels[:4] == ["crypto_asset00.red", "crypto_asset00.green",
                              "crypto_asset00.blue", "crypto_asset00.alpha"]
    assert np.array_equal(L.matte("default*"), t.matte_of_ids(
        {v for k, v in t.manifest().items() if k.startswith("default")}))


def test_special_chars(idmatte):
    t = _truth("special_chars.exr", "special_chars")
    L = _open_layer(idmatte, t)
    names = set(L.manifest)
    assert names == {'name containing a "quote"  ', "name, with, comma",
                     "name_containing/slash", "равнина"}
    h = truth.hash_name
    # As a user pastes them: Nuke-style list text.
    assert np.array_equal(L.matte(r'"name containing a \"quote\"  "'),
                          t.matte_of_ids({h('name containing a "quote"  ')}))
    assert np.array_equal(L.matte('"name, with, comma", равнина'),
                          t.matte_of_ids({h("name, with, comma"), h("равнина")}))
    assert np.array_equal(L.matte("name_containing/slash"),
                          t.matte_of_ids({h("name_containing/slash")}))
    # `?` counts characters: seven of them in равнина (14 bytes).
    assert np.array_equal(L.matte(["???????"]), t.matte_of_ids({h("равнина")}))
    for name in names:
        assert t.matte_of_ids({h(name)}).any(), name
    # Round trip through format_list / parse_list.
    entries = [idmatte.escape_name(n) for n in sorted(names)]
    assert idmatte.parse_list(idmatte.format_list(entries)) == entries
