# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The Python API against ground truth that never goes through idmatte.

Truth: tests/support/idmatte_reference.py (FORMAT.md's hash in plain Python, a decoder of the
raw channels read with OpenImageIO's Python module, mattes as numpy sums), the same truth the
fixture tests use, so a pass here proves the Python API and the core agree with the files.
"""

import math
import re

import numpy as np
import pytest

import idmatte
import idmatte_reference as truth

PSYOP_FILES = [
    "multichannel.exr",
    "special_chars.exr",
    "sidecar_manifest.exr",
    "cornellBox_CryptoWildcard.0001.exr",
    "cornellBox_CryptoWildcard.0002.exr",
]


_TRUTH = {}


def truth_of(path):
    """The truth layers of a file, decoded once per session (TruthLayer caches its pixels)."""
    key = str(path)
    if key not in _TRUTH:
        _TRUTH[key] = truth.truth_layers(key)
    return _TRUTH[key]


def all_layers(psyop_dir):
    for name in PSYOP_FILES:
        path = psyop_dir / name
        for t in truth_of(path):
            yield path, t


def window_of(t):
    """TruthLayer windows (x, y, w, h) as the API's (xbegin, ybegin, xend, yend)."""
    x, y, w, h = t.data_window
    fx, fy, fw, fh = t.display_window
    return (x, y, x + w, y + h), (fx, fy, fx + fw, fy + fh)


# ----------------------------------------------------------------------------------------------
# Ids from names

VECTORS = {
    "hello": "248bfa47", "cube": "d9682f08", "sphere": "591e9a8d", "plane": "2e2136b8",
    "torus": "f19c73fd", "bunny": "13851a76", "set": "5ecc6fe8", "heroflower": "6b2b718d",
    "равнина": "9623511e", "mädchen": "6a4e5613", "flowerA.flowerA_petal11.:778": "008586a5",
    "": "00800000",
}


@pytest.mark.parametrize("name,expected", sorted(VECTORS.items()))
def test_hash_vectors(name, expected):
    assert idmatte.id_hex(name) == expected
    f = idmatte.name_to_id(name)
    assert isinstance(f, np.float32)
    assert f"{int(np.float32(f).view(np.uint32)):08x}" == expected
    assert idmatte.id_hex(f) == expected
    assert idmatte.hash_name(name) == int(expected, 16)
    assert idmatte.hash_name(name) == truth.hash_name(name)
    assert idmatte.id_from_hex(expected).view(np.uint32) == int(expected, 16)


def test_djb2():
    # FORMAT.md: DJB2 of "hello" is 0f923099 (its exponent is fine, no fix).
    assert idmatte.hash_name("hello", "DJB2") == 0x0F923099
    assert idmatte.hash_name("hello", "djb2") == 0x0F923099
    assert idmatte.id_hex(idmatte.name_to_id("hello", hash="DJB2")) == "0f923099"
    for name in ["cube", "flowerA.flowerA_petal11.:778", "", "равнина"]:
        assert idmatte.hash_name(name, "DJB2") == truth.hash_name(name, "DJB2")


def test_hash_errors():
    with pytest.raises(idmatte.Error, match="sha1"):
        idmatte.name_to_id("x", "sha1")
    with pytest.raises(idmatte.Error, match="8 hex digits"):
        idmatte.id_from_hex("12345")
    with pytest.raises(TypeError):
        idmatte.name_to_id(5)
    with pytest.raises(TypeError):
        idmatte.id_hex(5)  # ambiguous: bits or a float? refuse
    with pytest.raises(TypeError):
        idmatte.id_hex(True)
    with pytest.raises(TypeError):
        idmatte.id_hex(None)


# ----------------------------------------------------------------------------------------------
# Lists (FORMAT.md's examples)

def test_parse_list_examples():
    text = r'str, "str with space", "with comma, and \"quotes\"", <123.45>'
    assert idmatte.parse_list(text) == ["str", "str with space", 'with comma, and "quotes"',
                                        "<123.45>"]
    assert idmatte.parse_list(r"*ster\\*sk") == [r"*ster\*sk"]
    assert idmatte.parse_list('a, "b c"') == ["a", "b c"]
    assert idmatte.parse_list("") == []


def test_format_list_examples_and_round_trip():
    assert idmatte.format_list(["a", "b c"]) == 'a, "b c"'
    name = r"\brack*[et]"
    entry = idmatte.escape_name(name)
    assert entry == r"\\brack\*\[et\]"
    assert idmatte.format_list([entry]) == r'"\\\\brack\\*\\[et\\]"'
    assert idmatte.unescape_entry(entry) == name
    assert idmatte.escape_name("a*b") == "a\\*b"
    assert idmatte.has_wildcards("a*") and not idmatte.has_wildcards("a\\*")
    entries = ["plain", "with space", "comma, in", 'quo"te', "back\\slash", " lead", "",
               "равнина", "<0.25>"]
    assert idmatte.parse_list(idmatte.format_list(entries)) == entries
    assert idmatte.format_list(("a", "b")) == "a, b"


def test_raw_id_entry():
    f = idmatte.name_to_id("bunny")
    entry = idmatte.raw_id_entry(f)
    assert entry.startswith("<") and entry.endswith(">")
    assert np.float32(float(entry[1:-1])) == f  # %.12g keeps every float32 exact
    with pytest.raises(TypeError):
        idmatte.raw_id_entry("bunny")


def test_list_errors():
    with pytest.raises(idmatte.Error, match="unclosed quote"):
        idmatte.parse_list('a, "b')
    with pytest.raises(idmatte.Error, match="dangling backslash"):
        idmatte.parse_list("a\\")
    with pytest.raises(TypeError):
        idmatte.parse_list(["a"])
    with pytest.raises(TypeError):
        idmatte.format_list("abc")  # a str is not a list of entries
    with pytest.raises(TypeError, match="item 1"):
        idmatte.format_list(["a", 2])
    with pytest.raises(TypeError):
        idmatte.escape_name(None)


# ----------------------------------------------------------------------------------------------
# File and Layer metadata

def test_file_layers_and_windows(psyop_dir):
    f = idmatte.open(psyop_dir / "multichannel.exr")  # os.PathLike works
    assert f.layers == ["crypto_asset", "crypto_material", "crypto_object"]
    assert f.path.endswith("multichannel.exr")
    assert f.subimages >= 1
    assert "crypto_object" in repr(f)

    c = idmatte.open(str(psyop_dir / "cornellBox_CryptoWildcard.0001.exr"))
    L = c.layer()  # the only layer
    assert L.data_window == (167, 0, 793, 540)
    assert L.display_window == (0, 0, 960, 540)
    assert L.shape == (540, 626)
    assert L.matte("*").shape == (540, 626)
    assert c.find_layer("nope") is None
    assert c.find_layer("uCryptoWildcard").name == "uCryptoWildcard"


def test_layer_metadata_matches_truth(psyop_dir):
    for path, t in all_layers(psyop_dir):
        L = idmatte.open(str(path)).layer(t.name)
        data, display = window_of(t)
        assert L.name == t.name
        assert L.path == str(path)
        assert L.depth == t.depth
        assert L.data_window == data
        assert L.display_window == display
        assert L.hash == "MurmurHash3_32"
        assert L.id_channel_type == "float"
        assert len(L.channels) == 2 * t.depth
        want = {name: f"{bits:08x}" for name, bits in t.manifest().items()}
        assert L.manifest == want, (path, t.name)
        expected_source = "sidecar" if "manif_file" in t.attrs else "inline"
        assert L.manifest_source == expected_source
        assert isinstance(L.warnings, list)


def test_manifest_cannot_be_edited_through_the_layer(psyop_dir):
    # Layer.manifest is a read-only mapping over the layer's parsed manifest (issue 22: no
    # dict of 250,000 names up front); a caller who wants to edit takes dict() of it.
    L = idmatte.open(str(psyop_dir / "special_chars.exr")).layer("special_chars")
    m = L.manifest
    assert not hasattr(m, "clear")
    with pytest.raises(TypeError):
        m["new name"] = "00000000"
    mine = dict(m)
    mine.clear()
    assert len(L.manifest) == len(m) > 0


def test_ranks_views_match_raw_channels(psyop_dir):
    for path, t in all_layers(psyop_dir):
        ids, cov = idmatte.open(str(path)).layer(t.name).ranks()
        assert ids.dtype == np.uint32 and cov.dtype == np.float32
        np.testing.assert_array_equal(ids, t.ids)
        np.testing.assert_array_equal(cov, t.coverage)
        assert not ids.flags.writeable and not cov.flags.writeable


# ----------------------------------------------------------------------------------------------
# Mattes against the independent decoder

def test_every_manifest_name_matte_matches_truth(psyop_dir):
    checked = 0
    for path, t in all_layers(psyop_dir):
        L = idmatte.open(str(path)).layer(t.name)
        for name, bits in t.manifest().items():
            m = L.matte([idmatte.escape_name(name)])
            assert m.dtype == np.float32 and m.flags.c_contiguous
            np.testing.assert_array_equal(m, t.matte_of_ids({bits}), err_msg=f"{path} {name}")
            checked += 1
    assert checked > 400


def test_whole_manifest_plus_null_id(psyop_dir):
    for path, t in all_layers(psyop_dir):
        L = idmatte.open(str(path)).layer(t.name)
        man = t.manifest()
        entries = [idmatte.escape_name(n) for n in man] + ["<0>"]
        got = L.matte(entries)
        want = t.matte_of_ids(set(man.values()) | {0})
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)
        # The same list as text gives the same matte.
        np.testing.assert_array_equal(L.matte(idmatte.format_list(entries)), got)


def test_list_forms_agree(psyop_dir):
    L = idmatte.open(str(psyop_dir / "special_chars.exr")).layer("special_chars")
    names = sorted(L.manifest)
    comma = next(n for n in names if "," in n)
    as_list = L.matte([comma])  # one entry, no comma splitting
    as_text = L.matte(idmatte.format_list([comma]))
    np.testing.assert_array_equal(as_list, as_text)
    assert as_list.max() > 0
    # Unquoted, the text splits at the comma and means something else.
    assert not np.array_equal(L.matte(comma), as_list)
    # A Selection is reusable and equals the list it was made from.
    sel = L.select([comma])
    assert sel.unmatched == [] and len(sel) == 1 and sel.layer == "special_chars"
    assert sel.ids == [L.manifest[comma]] and sel.ids[0] in sel
    np.testing.assert_array_equal(L.matte(sel), as_list)
    # Any iterable of str holds entries: tuple, generator, numpy array of str.
    np.testing.assert_array_equal(L.matte((comma,)), as_list)
    np.testing.assert_array_equal(L.matte(n for n in [comma]), as_list)
    np.testing.assert_array_equal(L.matte(np.array([comma])), as_list)
    assert L.select("zz*").unmatched == ["zz*"]


def test_name_missing_from_manifest_is_hashed(crypto_exr):
    a, b = truth.hash_name("alpha"), truth.hash_name("beta")
    ids = np.array([[[a, b], [b, 0]]], dtype=np.uint32)
    cov = np.array([[[0.75, 0.25], [1.0, 0.0]]], dtype=np.float32)
    L = idmatte.open(str(crypto_exr("nomanifest.exr", ids, cov))).layer("CryptoObject")
    assert L.manifest == {} and L.manifest_source == "none"
    np.testing.assert_array_equal(L.matte(["alpha"]), [[0.75, 0.0]])
    np.testing.assert_array_equal(L.matte("beta"), [[0.25, 1.0]])
    np.testing.assert_array_equal(L.matte([f"<{np.float32(0.0)}>"]), [[0.0, 0.0]])
    np.testing.assert_array_equal(L.matte([]), [[0.0, 0.0]])


def test_odd_depth_offset_windows(crypto_exr):
    rng = np.random.default_rng(5)
    names = [f"obj{i}" for i in range(7)]
    bits = np.array([truth.hash_name(n) for n in names], dtype=np.uint32)
    h, w, depth = 9, 11, 3
    ids = bits[rng.integers(0, len(bits), size=(h, w, depth))]
    cov = rng.random((h, w, depth), dtype=np.float32)
    path = crypto_exr("odd.exr", ids, cov, origin=(5, 7), display=(0, 0, 40, 30),
                      manifest={n: f"{b:08x}" for n, b in zip(names, bits)})
    L = idmatte.open(str(path)).layer("CryptoObject")
    assert (L.depth, L.data_window, L.display_window) == (3, (5, 7, 16, 16), (0, 0, 40, 30))
    for n, b in zip(names, bits):
        want = np.where(ids == b, cov, 0).sum(axis=2, dtype=np.float32)
        np.testing.assert_allclose(L.matte([n]), want, atol=1e-6)
    # Pick at image coordinates: array[y - ybegin, x - xbegin].
    p = L.pick(5 + 3, 7 + 2)
    assert p["found"] and p["rank"] == 0 and p["id"] == f"{ids[2, 3, 0]:08x}"


# ----------------------------------------------------------------------------------------------
# Pick

def truth_pick(t, x, y, mode, current_ids):
    x0, y0, _, _ = window_of(t)[0]
    ids, cov = t.ids[y - y0, x - x0], t.coverage[y - y0, x - x0]
    for k in range(t.depth):
        i, c = int(ids[k]), float(cov[k])
        if mode == "add" and i != 0 and c > 0 and i not in current_ids:
            return i, k
        if mode == "remove" and i in current_ids:
            return i, k
    return None, -1


def test_pick_matches_truth(psyop_dir):
    rng = np.random.default_rng(1)
    for path, t in all_layers(psyop_dir):
        L = idmatte.open(str(path)).layer(t.name)
        man = t.manifest()
        by_id = {}
        for n, b in sorted(man.items()):
            by_id.setdefault(b, n)
        (x0, y0, x1, y1), _ = window_of(t)
        for _ in range(25):
            x, y = int(rng.integers(x0, x1)), int(rng.integers(y0, y1))
            got = L.pick(x, y)
            want, rank = truth_pick(t, x, y, "add", set())
            if want is None:
                assert not got["found"] and got["id"] is None and got["entries"] == []
                continue
            assert got["found"] and got["id"] == f"{want:08x}" and got["rank"] == rank
            assert got["name"] == by_id.get(want)
            assert got["coverage"] == pytest.approx(float(t.coverage[y - y0, x - x0, rank]))
            assert got["entries"] == [got["entry"]] and got["list"] == idmatte.format_list(
                [got["entry"]])
            # Picking again with that list takes the next id; removing drops it again.
            again = L.pick(x, y, "add", got["entries"])
            want2, _ = truth_pick(t, x, y, "add", {want})
            assert again["id"] == (None if want2 is None else f"{want2:08x}")
            removed = L.pick(x, y, mode="remove", current=got["list"])
            assert removed["found"] and removed["id"] == got["id"] and removed["entries"] == []


def test_pick_outside_and_errors(psyop_dir):
    L = idmatte.open(str(psyop_dir / "cornellBox_CryptoWildcard.0001.exr")).layer()
    out = L.pick(10, 10)  # left of the data window (167, 0)-(793, 540)
    assert out["found"] is False and out["rank"] is None  # the pick record: nothing found, no rank
    with pytest.raises(idmatte.Error, match="unknown pick mode 'toggle'"):
        L.pick(200, 10, "toggle")
    with pytest.raises(TypeError):
        L.pick(1.5, 2)
    with pytest.raises(TypeError):
        L.pick("1", 2)
    with pytest.raises(TypeError):
        L.pick(200, 10, "add", 5)


def test_malformed_raw_ids_and_missing_names(psyop_dir):
    L = idmatte.open(str(psyop_dir / "cornellBox_CryptoWildcard.0001.exr")).layer()
    for bad in ("<zzz>", "<>", "<0.25", "<nan>"):
        with pytest.raises(idmatte.Error, match=re.escape(f"'{bad}'")):
            L.matte([bad])
        with pytest.raises(idmatte.Error, match=re.escape(f"'{bad}'")):
            L.select(f"a, {bad}")
    # A name the manifest lacks is still hashed, and reported as unmatched (a likely typo).
    assert L.select(["not_a_name"]).unmatched == ["not_a_name"]
    # Outside the image (not just off the data window) a pick is an error naming the size.
    with pytest.raises(idmatte.Error, match="outside the image: 960x540"):
        L.pick(5000, 10)


def test_pick_remove_keeps_wildcards_and_raw_entries(demo_render):
    L = idmatte.open(str(demo_render)).layer("CryptoObject")
    body = idmatte.hash_name("bunny1:body")
    raw = idmatte.raw_id_entry(idmatte.name_to_id("bunny1:body"))
    p = L.pick(40, 70, "remove", ["bunny1:*", raw, "set:ground"])
    assert p["id"] == f"{body:08x}"
    assert p["entries"] == ["bunny1:*", "set:ground"]


# ----------------------------------------------------------------------------------------------
# Keyable and preview images, from FORMAT.md's formulas in numpy

def id_colours(ids):
    u = ids.astype(np.uint64)
    c1 = ((u << np.uint64(8)) % np.uint64(2**32)).astype(np.float64) / (2.0**32 - 1)
    c2 = ((u << np.uint64(16)) % np.uint64(2**32)).astype(np.float64) / (2.0**32 - 1)
    return c1.astype(np.float32), c2.astype(np.float32)


def test_keyable_matches_formula(psyop_dir):
    for path, t in all_layers(psyop_dir):
        k = idmatte.open(str(path)).layer(t.name).keyable()
        assert k.shape == t.ids.shape[:2] + (3,) and k.dtype == np.float32
        c1, c2 = id_colours(t.ids)
        np.testing.assert_allclose(k[..., 0], (t.coverage * c1).sum(axis=2), atol=2e-5)
        np.testing.assert_allclose(k[..., 1], (t.coverage * c2).sum(axis=2), atol=2e-5)
        # B is the rank-0 id, bit for bit.
        np.testing.assert_array_equal(np.ascontiguousarray(k[..., 2]).view(np.uint32),
                                      t.ids[..., 0])


def preview_truth(t, mode):
    ids = t.ids[..., :4].view(np.float32)
    mant, _ = np.frexp(np.abs(ids.astype(np.float32)))
    out = np.zeros(t.ids.shape[:2] + (3,), dtype=np.float32)
    for c, f in enumerate((1, 16, 64)):
        out[..., c] = (np.fmod(mant * np.float32(f), np.float32(0.25)) * t.coverage[..., :4]).sum(
            axis=2)
    if mode == "edges":
        out *= (2 * t.coverage[..., 1])[..., None]
    return out


def test_preview_matches_formula(psyop_dir):
    for path, t in all_layers(psyop_dir):
        L = idmatte.open(str(path)).layer(t.name)
        for mode in ("colors", "edges"):
            p = L.preview(mode)
            assert p.shape == t.ids.shape[:2] + (3,) and p.dtype == np.float32
            np.testing.assert_allclose(p, preview_truth(t, mode), atol=1e-5)
        # Highlight lifts the selected pixels halfway to white by their matte.
        name = next(iter(t.manifest()))
        base = L.preview("colors")
        hi = L.preview("colors", highlight=[idmatte.escape_name(name)])
        m = L.matte([idmatte.escape_name(name)])[..., None]
        np.testing.assert_allclose(hi, base + 0.5 * m * (1 - base), atol=1e-5)


def test_preview_errors(psyop_dir):
    L = idmatte.open(str(psyop_dir / "special_chars.exr")).layer()
    with pytest.raises(idmatte.Error, match="unknown preview mode 'rainbow'"):
        L.preview("rainbow")
    with pytest.raises(TypeError):
        L.preview(3)
    with pytest.raises(TypeError):
        L.preview("colors", highlight=7)


# ----------------------------------------------------------------------------------------------
# Decrypt

def test_decrypt_equals_mattes(psyop_dir):
    for path, t in all_layers(psyop_dir):
        L = idmatte.open(str(path)).layer(t.name)
        mattes = L.decrypt()
        man = t.manifest()
        assert isinstance(mattes, idmatte.Mattes)
        assert len(mattes) == len(man) and sorted(mattes) == sorted(man)
        assert list(mattes) == sorted(man)  # manifest name order
        assert mattes.data_window == L.data_window and mattes.shape == L.shape
        total = 0
        for name, bits in man.items():
            full = mattes[name]
            assert full.shape == L.shape and full.dtype == np.float32
            want = t.matte_of_ids({bits})
            np.testing.assert_array_equal(full, want, err_msg=name)
            crop, box = mattes.crop(name)
            assert mattes.id(name) == f"{bits:08x}"
            if box is None:
                assert crop.shape == (0, 0) and not want.any()
                continue
            x0, y0 = L.data_window[:2]
            bx0, by0, bx1, by1 = box
            np.testing.assert_array_equal(crop, want[by0 - y0:by1 - y0, bx0 - x0:bx1 - x0])
            # Tight: nothing outside the box, something on each edge of it.
            outside = want.copy()
            outside[by0 - y0:by1 - y0, bx0 - x0:bx1 - x0] = 0
            assert not outside.any()
            nz = np.argwhere(want != 0)
            assert (nz[:, 0].min() + y0, nz[:, 1].min() + x0) == (by0, bx0)
            assert not crop.flags.writeable
            total += crop.size * 4
        assert mattes.nbytes == total
        assert "nope" not in mattes and 3 not in mattes
        with pytest.raises(KeyError):
            mattes["nope"]
        assert dict(mattes.items()).keys() == set(man)


def test_decrypt_stays_cropped(crypto_exr):
    # 200 small squares on a 512x512 layer: the crops cost a fraction of the full mattes.
    h = w = 512
    names = [f"sq{i}" for i in range(200)]
    bits = [truth.hash_name(n) for n in names]
    ids = np.zeros((h, w, 2), dtype=np.uint32)
    cov = np.zeros((h, w, 2), dtype=np.float32)
    for i, b in enumerate(bits):
        y, x = divmod(i, 14)
        ids[y * 30:y * 30 + 8, x * 30:x * 30 + 8, 0] = b
        cov[y * 30:y * 30 + 8, x * 30:x * 30 + 8, 0] = 1.0
    path = crypto_exr("squares.exr", ids, cov, manifest={n: f"{b:08x}" for n, b in zip(names, bits)})
    mattes = idmatte.open(str(path)).layer().decrypt()
    assert len(mattes) == 200
    assert mattes.nbytes == 200 * 8 * 8 * 4
    assert mattes.nbytes < 0.001 * 200 * h * w * 4
    assert mattes.bbox("sq15") == (30, 30, 38, 38)
    assert mattes["sq15"].sum() == 64


# ----------------------------------------------------------------------------------------------
# Errors: idmatte.Error (a ValueError) with the message naming what is wrong

def test_error_is_value_error():
    assert issubclass(idmatte.Error, ValueError)
    assert idmatte.Error.__module__ == "idmatte"
    assert "ValueError" in idmatte.Error.__doc__


def test_wrong_layer_lists_layers(psyop_dir):
    f = idmatte.open(str(psyop_dir / "multichannel.exr"))
    with pytest.raises(idmatte.Error) as e:
        f.layer("CryptoObjekt")
    msg = str(e.value)
    assert "multichannel.exr" in msg and "'CryptoObjekt'" in msg
    assert "crypto_asset, crypto_material, crypto_object" in msg
    with pytest.raises(idmatte.Error, match="several layers"):
        f.layer()
    with pytest.raises(TypeError):
        f.layer(3)


def test_ambiguous_layer(crypto_exr, tmp_path):
    import OpenImageIO as oiio

    ids = np.zeros((2, 2, 2), dtype=np.uint32)
    cov = np.zeros((2, 2, 2), dtype=np.float32)
    # Two layers "A.CryptoObject" and "B.CryptoObject" in one file.
    a = crypto_exr("a.exr", ids, cov, layer="A.CryptoObject", key="aaaaaaa")
    b = crypto_exr("b.exr", ids, cov, layer="B.CryptoObject", key="bbbbbbb")
    ba, bb = oiio.ImageBuf(str(a)), oiio.ImageBuf(str(b))
    both = oiio.ImageBufAlgo.channel_append(ba, bb)
    for buf in (ba, bb):
        for attr in buf.spec().extra_attribs:
            if attr.name.startswith("cryptomatte/"):
                both.specmod().attribute(attr.name, attr.value)
    assert both.write(str(tmp_path / "both.exr")), both.geterror()
    f = idmatte.open(str(tmp_path / "both.exr"))
    assert f.layers == ["A.CryptoObject", "B.CryptoObject"]
    with pytest.raises(idmatte.Error, match="ambiguous: matches A.CryptoObject, B.CryptoObject"):
        f.layer("CryptoObject")
    assert f.layer("B.CryptoObject").name == "B.CryptoObject"


def test_bad_list_error(psyop_dir):
    L = idmatte.open(str(psyop_dir / "special_chars.exr")).layer()
    with pytest.raises(idmatte.Error, match="unclosed quote"):
        L.matte('a, "b')
    with pytest.raises(idmatte.Error, match="unclosed quote"):
        L.select('"x')


def test_half_ids_refused(crypto_exr):
    ids = np.full((4, 4, 2), truth.hash_name("cube"), dtype=np.uint32)
    cov = np.ones((4, 4, 2), dtype=np.float32)
    path = crypto_exr("half.exr", ids, cov, id_type="half", manifest={"cube": "d9682f08"})
    L = idmatte.open(str(path)).layer()
    assert L.id_channel_type == "half"
    assert any("half" in w for w in L.warnings)
    for call in (lambda: L.matte(["cube"]), L.keyable, lambda: L.pick(0, 0), L.decrypt,
                 lambda: L.preview("colors"), L.ranks):
        with pytest.raises(idmatte.Error) as e:
            call()
        msg = str(e.value)
        assert "half.exr" in msg and "half" in msg and "corrupt" in msg


def test_unreadable_files(psyop_dir, tmp_path):
    with pytest.raises(idmatte.Error, match="no such file"):
        idmatte.open(str(tmp_path / "missing.exr"))
    with pytest.raises(idmatte.Error, match="is a directory"):
        idmatte.open(str(tmp_path))
    text = tmp_path / "notes.exr"
    text.write_text("not an image\n")
    with pytest.raises(idmatte.Error, match="notes.exr"):
        idmatte.open(str(text))
    # Truncated: the header survives, the pixels do not.
    data = (psyop_dir / "cornellBox_CryptoWildcard.0001.exr").read_bytes()
    cut = tmp_path / "truncated.exr"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(idmatte.Error) as e:
        f = idmatte.open(str(cut))
        f.layer().matte("*")
    assert "truncated.exr" in str(e.value)


def test_no_crypto_metadata(tmp_path):
    import OpenImageIO as oiio

    buf = oiio.ImageBuf(oiio.ImageSpec(4, 4, 3, oiio.FLOAT))
    assert buf.write(str(tmp_path / "plain.exr"))
    with pytest.raises(idmatte.Error, match="plain.exr: no Cryptomatte layers"):
        idmatte.open(str(tmp_path / "plain.exr"))


def test_sidecar_outside_folder_refused(crypto_exr, tmp_path):
    ids = np.zeros((2, 2, 2), dtype=np.uint32)
    cov = np.zeros((2, 2, 2), dtype=np.float32)
    (tmp_path / "secret.json").write_text('{"a": "00000001"}')
    path = crypto_exr("sub_evil.exr", ids, cov, sidecar="../secret.json")
    L = idmatte.open(str(path)).layer()
    with pytest.raises(idmatte.Error, match=r"contains '\.\.'; refused"):
        L.manifest
    with pytest.raises(idmatte.Error, match="refused"):
        L.matte(["a"])


def test_wrong_argument_types(psyop_dir):
    with pytest.raises(TypeError):
        idmatte.open(5)
    with pytest.raises(TypeError):
        idmatte.open(None)
    L = idmatte.open(str(psyop_dir / "special_chars.exr")).layer()
    for bad in (5, None, b"bytes", {"a": 1}, 3.5):
        with pytest.raises(TypeError):
            L.matte(bad)
    with pytest.raises(TypeError, match="item 1"):
        L.matte(["ok", 3])
    with pytest.raises(TypeError):
        L.matte("a", nthreads="2")
    with pytest.raises(TypeError):
        L.select(1)
    with pytest.raises(TypeError):
        idmatte.render(5, "x.exr")
    with pytest.raises(TypeError):
        idmatte.render({"width": 4, "height": 4, "objects": [], "seed": object()}, "x.exr")
    with pytest.raises(TypeError):
        idmatte.to_imagebuf("not an array")
    with pytest.raises(TypeError):
        idmatte.from_imagebuf(np.zeros((2, 2)))
    with pytest.raises(TypeError):
        idmatte.write_exr("x.exr", np.zeros(5))


def test_cli_prints_the_same_message(build_dir, psyop_dir, tmp_path):
    import subprocess

    cli = build_dir / "bin" / "idmatte"
    if not cli.exists():
        pytest.skip(f"no CLI at {cli}")
    path = str(psyop_dir / "multichannel.exr")
    with pytest.raises(idmatte.Error) as e:
        idmatte.open(path).layer("CryptoObjekt")
    run = subprocess.run([str(cli), path, "--layer", "CryptoObjekt", "--matte", "x", "-o",
                          str(tmp_path / "m.exr")], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2
    assert str(e.value) in run.stderr


# ----------------------------------------------------------------------------------------------
# Outputs: save_matte, write_exr, OpenImageIO interop

def test_save_matte(psyop_dir, tmp_path):
    import OpenImageIO as oiio

    L = idmatte.open(str(psyop_dir / "cornellBox_CryptoWildcard.0001.exr")).layer()
    out = tmp_path / "matte.exr"
    L.save_matte(["*"], out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["matte.exr"]  # no temporary left
    buf = oiio.ImageBuf(str(out))
    spec = buf.spec()
    assert list(spec.channelnames) == ["A"]
    assert (spec.x, spec.y, spec.x + spec.width, spec.y + spec.height) == L.data_window
    assert (spec.full_x, spec.full_y, spec.full_x + spec.full_width,
            spec.full_y + spec.full_height) == L.display_window
    assert spec.get_string_attribute("idmatte/matte_list") == "*"
    assert spec.get_string_attribute("idmatte/layer") == L.name
    assert spec.get_string_attribute("idmatte/source") == L.path
    np.testing.assert_array_equal(idmatte.from_imagebuf(buf), L.matte("*"))


def test_save_matte_is_byte_identical_to_the_cli(build_dir, psyop_dir, tmp_path):
    # One header convention and no time stamp: the API and the CLI write the very same file.
    import subprocess

    cli = build_dir / "bin" / "idmatte"
    if not cli.exists():
        pytest.skip(f"no CLI at {cli}")
    src = str(psyop_dir / "special_chars.exr")
    items = ["*"]
    idmatte.open(src).layer().save_matte(items, tmp_path / "py.exr")
    subprocess.run([str(cli), src, "--matte", idmatte.format_list(items), "-o",
                    str(tmp_path / "cli.exr")], check=True, capture_output=True, timeout=60)
    assert (tmp_path / "py.exr").read_bytes() == (tmp_path / "cli.exr").read_bytes()


def test_validate(psyop_dir, crypto_exr):
    for f in ("cornellBox_CryptoWildcard.0001.exr", "special_chars.exr", "multichannel.exr"):
        fl = idmatte.open(str(psyop_dir / f))
        for name in fl.layers:
            assert fl.layer(name).validate() == [], (f, name)
    a, b = idmatte.hash_name("a"), idmatte.hash_name("b")
    ids = np.full((2, 3, 2), a, dtype=np.uint32)
    ids[:, :, 1] = b
    cov = np.full((2, 3, 2), 0.5, dtype=np.float32)
    ids[1, 2, 1] = a                  # pixel (2, 1) holds a twice
    cov[0, 1, 0] = np.nan             # pixel (1, 0)
    ids[1, 0, 1] = idmatte.hash_name("c")  # not in the manifest
    L = idmatte.open(str(crypto_exr("bad.exr", ids, cov, manifest={
        "a": f"{a:08x}", "b": f"{b:08x}"}))).layer()
    ctx = f"{L.path}: layer 'CryptoObject'"
    c = f"{idmatte.hash_name('c'):08x}"
    assert L.validate(nthreads=1) == [
        f"{ctx}: 1 pixels hold the same id in two ranks (e.g. {a:08x} at (2,1))",
        f"{ctx}: 1 coverage samples are NaN or infinite (e.g. (1,0))",
        f"{ctx}: 1 ids in the pixels have no manifest name (e.g. {c} at (0,1))",
    ]
    assert L.validate() == L.validate(nthreads=1)


def test_save_matte_failures_leave_nothing(psyop_dir, tmp_path):
    src = tmp_path / "in.exr"
    src.write_bytes((psyop_dir / "special_chars.exr").read_bytes())
    before = src.read_bytes()
    L = idmatte.open(str(src)).layer()
    with pytest.raises(idmatte.OutputError, match="is also an input: refusing to overwrite the input"):
        L.save_matte("*", src)
    assert src.read_bytes() == before
    with pytest.raises(idmatte.OutputError, match="folder '.*no_such_dir' does not exist"):
        L.save_matte("*", tmp_path / "no_such_dir" / "m.exr")
    with pytest.raises(idmatte.Error, match=r"must be an \.exr"):
        L.save_matte("*", tmp_path / "m.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.exr"]


def test_output_compression_is_checked_once_for_every_output(psyop_dir, tmp_path):
    """Mattes and decrypts stay exact: a lossy codec, an unknown name or a level the codec does
    not take is refused (one Error naming the file, nothing written), as the CLI refuses them;
    a zlib level only changes the bytes."""
    L = idmatte.open(str(psyop_dir / "cornellBox_CryptoWildcard.0001.exr")).layer()
    mattes = L.decrypt()
    out = tmp_path / "m.exr"
    for bad, words in (("dwaa", "is lossy: ids and coverage must stay exact"),
                       ("B44", "is lossy"), ("pizz", "did you mean 'piz'"),
                       ("zip:0", "the zip level is 1 to 9"), ("piz:2", "'piz' takes no level")):
        with pytest.raises(idmatte.Error, match=re.escape(str(out)) + ".*" + re.escape(words)):
            L.save_matte("*", out, compression=bad)
        with pytest.raises(idmatte.Error, match=re.escape(words)):
            mattes.save(out, compression=bad)
    assert list(tmp_path.iterdir()) == []
    # Arrays may be pictures, so write_exr takes a lossy codec, but not a name OpenEXR lacks.
    with pytest.raises(idmatte.Error, match="unknown EXR compression 'lz4'"):
        idmatte.write_exr(out, np.zeros((4, 4), np.float32), compression="lz4")
    import OpenImageIO as oiio

    want = L.matte(["*"])
    for level in ("zip:1", "ZIP:9", "zips:1"):
        L.save_matte("*", out, compression=level)
        buf = oiio.ImageBuf(str(out))
        assert np.array_equal(buf.get_pixels(oiio.FLOAT)[..., 0], want), level


def test_imagebuf_round_trip(psyop_dir):
    L = idmatte.open(str(psyop_dir / "cornellBox_CryptoWildcard.0001.exr")).layer()
    m = L.matte("*")
    buf = idmatte.to_imagebuf(m, like=L)
    spec = buf.spec()
    assert (spec.x, spec.y, spec.width, spec.height) == (167, 0, 626, 540)
    assert (spec.full_width, spec.full_height) == (960, 540)
    assert list(spec.channelnames) == ["A"]
    back = idmatte.from_imagebuf(buf)
    assert back.dtype == np.float32 and back.flags.c_contiguous
    np.testing.assert_array_equal(back, m)
    # RGB, from a plain nested list (any array-like), ids survive bit for bit.
    k = L.keyable()
    kb = idmatte.to_imagebuf(k.tolist(), data_window=L.data_window)
    assert list(kb.spec().channelnames) == ["R", "G", "B"]
    np.testing.assert_array_equal(idmatte.from_imagebuf(kb).view(np.uint32), k.view(np.uint32))
    assert idmatte.from_imagebuf(idmatte.to_imagebuf(m), squeeze=False).shape == m.shape + (1,)
    with pytest.raises(idmatte.Error, match="data window"):
        idmatte.to_imagebuf(m, data_window=(0, 0, 10, 10))


def test_from_imagebuf_read_error(tmp_path):
    import OpenImageIO as oiio

    with pytest.raises(idmatte.Error, match="missing.exr"):
        idmatte.from_imagebuf(oiio.ImageBuf(str(tmp_path / "missing.exr")))


def test_write_exr(tmp_path, psyop_dir):
    import OpenImageIO as oiio

    L = idmatte.open(str(psyop_dir / "cornellBox_CryptoWildcard.0001.exr")).layer()
    mattes = L.decrypt()
    name = next(n for n in mattes if mattes.bbox(n))
    out = tmp_path / "one.exr"
    idmatte.write_exr(out, mattes[name], like=L, attributes={"idmatte/name": name})
    buf = oiio.ImageBuf(str(out))
    assert buf.spec().get_string_attribute("idmatte/name") == name
    assert (buf.spec().x, buf.spec().full_width) == (167, 960)
    np.testing.assert_array_equal(idmatte.from_imagebuf(buf), mattes[name])
    rgba = np.zeros((3, 4, 4))
    idmatte.write_exr(tmp_path / "rgba.exr", rgba)
    assert list(oiio.ImageBuf(str(tmp_path / "rgba.exr")).spec().channelnames) == list("RGBA")
    idmatte.write_exr(tmp_path / "five.exr", np.zeros((2, 2, 5)))
    assert list(oiio.ImageBuf(str(tmp_path / "five.exr")).spec().channelnames) == [
        "c0", "c1", "c2", "c3", "c4"]
    with pytest.raises(idmatte.Error, match="1 channel names for 2 channels"):
        idmatte.write_exr(tmp_path / "two.exr", np.zeros((2, 2, 2)), channels=["R"])
    with pytest.raises(TypeError):
        idmatte.write_exr(tmp_path / "x.exr", np.zeros((2, 2)), attributes={"a": 1})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["five.exr", "one.exr", "rgba.exr"]


@pytest.mark.parametrize("array, error, message", [
    (np.zeros((0, 4), np.float32), idmatte.UsageError, r"the array is empty \(shape \(0, 4\)\)"),
    (np.zeros((3, 0, 4)), idmatte.UsageError, "the array is empty"),
    ([[0.5, None], [1.0, 0.0]], TypeError, "got None"),
    (np.zeros((2, 2), object), TypeError, "got None"),
    (np.zeros((2, 2), np.complex64), TypeError, "got complex64 elements"),
    (np.full((2, 2), 255, np.uint8), TypeError, r"uint8 .*convert to float32.*/ 255"),
    (np.zeros((2, 2), np.int64), TypeError, "int64 .*convert to float32"),
    (np.zeros((2, 2), np.uint32), TypeError, r"view\(np\.float32\)"),
])
def test_write_exr_refuses_arrays_it_would_write_wrong(tmp_path, array, error, message):
    with pytest.raises(error, match=message):
        idmatte.write_exr(tmp_path / "x.exr", array)
    with pytest.raises(error, match=message):
        idmatte.to_imagebuf(array)
    assert list(tmp_path.iterdir()) == []


def test_write_exr_takes_every_float_type_and_bool(tmp_path):
    import OpenImageIO as oiio

    for dtype in (np.float16, np.float32, np.float64, bool):
        a = (np.arange(6).reshape(2, 3) % 2).astype(dtype)
        idmatte.write_exr(tmp_path / "x.exr", a)
        back = oiio.ImageBuf(str(tmp_path / "x.exr")).get_pixels(oiio.FLOAT)
        np.testing.assert_array_equal(back[..., 0], a.astype(np.float32))


# ----------------------------------------------------------------------------------------------
# Rendered scenes (the sampler): exact against the raw channels, analytic areas

def test_render_and_decode(demo_render):
    paths = [str(demo_render)]
    f = idmatte.open(paths[0])
    assert f.layers == ["CryptoAsset", "CryptoMaterial", "CryptoObject"]
    layers = {t.name: t for t in truth.truth_layers(paths[0])}
    for name in f.layers:
        L = f.layer(name)
        t = layers[name]
        for n, bits in t.manifest().items():
            assert bits == truth.hash_name(n)  # the sampler's manifest is the standard hash
            np.testing.assert_array_equal(L.matte([idmatte.escape_name(n)]),
                                          t.matte_of_ids({bits}))
    obj = f.layer("CryptoObject")
    assert sorted(obj.manifest) == ["bunny1:body", "bunny2:body", "comma, inside", "set:ground",
                                    "star*name"]
    assert sorted(f.layer("CryptoAsset").manifest) == ["bunny1", "bunny2", "default", "set"]
    # Area of the rectangle (fully visible, z nearest but one): 40 x 30 pixels.
    m = obj.matte(["comma, inside"])
    assert m.sum() == pytest.approx(40 * 30, rel=0.01)
    # A wildcard entry and the escaped literal name.
    np.testing.assert_array_equal(obj.matte(["bunny*"]), obj.matte("bunny1:body, bunny2:body"))
    star = obj.matte([idmatte.escape_name("star*name")])
    assert star.sum() == pytest.approx(0.5 * abs((150 - 110) * (100 - 60) - (120 - 110) * (70 - 60)),
                                       rel=0.02)


def test_render_path_and_errors(tmp_path):
    import json

    scene = {"width": 10, "height": 8, "objects": [
        {"name": "a", "shape": {"type": "rect", "min": [2, 2], "max": [7, 6]}}]}
    sp = tmp_path / "s.json"
    sp.write_text(json.dumps(scene))
    written = idmatte.render(sp, str(tmp_path / "r.exr"))
    assert written == [str(tmp_path / "r.exr")]
    m = idmatte.open(written[0]).layer("CryptoObject").matte(["a"])
    assert m.shape == (8, 10) and m.sum() == pytest.approx(20, rel=0.05)
    with pytest.raises(idmatte.Error, match="scene: bogus: unknown key"):
        idmatte.render(dict(scene, bogus=1), str(tmp_path / "x.exr"))
    with pytest.raises(idmatte.Error, match=r"radius"):
        idmatte.render({"width": 4, "height": 4, "objects": [
            {"name": "d", "shape": {"type": "disc", "center": [1, 1], "radius": -1}}]},
            str(tmp_path / "x.exr"))
    with pytest.raises(idmatte.Error, match="missing.json"):
        idmatte.render(str(tmp_path / "missing.json"), str(tmp_path / "x.exr"))
    assert not (tmp_path / "x.exr").exists()


def test_render_split_sidecar(tmp_path):
    scene = {"width": 8, "height": 6, "split": True, "manifest": "sidecar", "objects": [
        {"name": "ns:a", "shape": {"type": "rect", "min": [0, 0], "max": [4, 6]}}]}
    written = idmatte.render(scene, str(tmp_path / "r.exr"))
    exrs = [p for p in written if p.endswith(".exr")]
    assert len(exrs) == 3 and all(p.endswith(".json") for p in written[3:])
    for p in exrs:
        f = idmatte.open(p)
        L = f.layer()
        assert L.manifest_source == "sidecar" and len(L.manifest) >= 1


def test_nthreads_give_identical_results(demo_render):
    L = idmatte.open(str(demo_render)).layer("CryptoObject")
    for fn in (lambda n: L.matte("bunny*", nthreads=n), lambda n: L.keyable(nthreads=n),
               lambda n: L.preview("edges", nthreads=n)):
        np.testing.assert_array_equal(fn(1), fn(0))
        np.testing.assert_array_equal(fn(1), fn(3))


def test_arrays_own_their_memory(demo_render):
    import gc
    import weakref

    L = idmatte.open(str(demo_render)).layer("CryptoObject")
    m = L.matte("bunny*")
    assert m.base is not None  # a capsule owning the C++ buffer, not a copy
    del L
    gc.collect()
    assert m.sum() > 0  # still valid after the layer is gone
    ids, cov = idmatte.open(str(demo_render)).layer("CryptoObject").ranks()
    gc.collect()
    assert ids.shape == cov.shape and cov.sum() > 0
    mattes = idmatte.open(str(demo_render)).layer("CryptoObject").decrypt()
    crop, _ = mattes.crop("bunny1:body")
    ref = weakref.ref(mattes)
    del mattes
    gc.collect()
    assert crop.sum() > 0 and ref() is None
    assert math.isfinite(float(crop.max()))
