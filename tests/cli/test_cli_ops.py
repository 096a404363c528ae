# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Every single-frame command of `idmatte`, on the Psyop fixtures and on a rendered scene,
checked against numpy truth over the raw channels (cli_truth.py, idmatte_reference.py)."""

import json
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

from cli_truth import (Layer, expand_to_display, keyable, parse_list, preview_colors, srgb_encode,
                       unescape_entry)
from idmatte_reference import (bits_to_float, crypto_attributes, crypto_pixels, hash_name,
                               read_image, write_channels)

FIXTURE_LAYERS = [
    ("cornellBox_CryptoWildcard.0001.exr", "uCryptoWildcard"),
    ("cornellBox_CryptoWildcard.0002.exr", "uCryptoWildcard"),
    ("multichannel.exr", "crypto_asset"),
    ("multichannel.exr", "crypto_material"),
    ("multichannel.exr", "crypto_object"),
    ("sidecar_manifest.exr", "crypto_asset"),
    ("special_chars.exr", "special_chars"),
]


def test_truth_hash_vectors():
    # The truth's own hash must match FORMAT.md before it can judge anything.
    assert f"{hash_name('hello'):08x}" == "248bfa47"
    assert f"{hash_name('bunny'):08x}" == "13851a76"
    assert f"{hash_name('равнина'):08x}" == "9623511e"
    assert f"{hash_name(''):08x}" == "00800000"
    assert f"{hash_name('flowerA.flowerA_petal11.:778'):08x}" == "008586a5"


# ---------------------------------------------------------------------------------------------
# --info

def test_info_text_lists_layers(run, psyop):
    for f, layer in FIXTURE_LAYERS:
        p = run(psyop / f, "--info", check=0)
        assert f"layer '{layer}'" in p.stdout
        assert "depth 6" in p.stdout


def test_info_json_schema(run, psyop):
    j = json.loads(run(psyop / "cornellBox_CryptoWildcard.0001.exr", "--info:format=json",
                       check=0).stdout)
    assert j["file"].endswith("cornellBox_CryptoWildcard.0001.exr")
    assert j["subimages"][0]["data_window"] == {"x": 167, "y": 0, "width": 626, "height": 540}
    assert j["subimages"][0]["display_window"] == {"x": 0, "y": 0, "width": 960, "height": 540}
    (L,) = j["layers"]
    truth = Layer(psyop / "cornellBox_CryptoWildcard.0001.exr", "uCryptoWildcard")
    assert L["name"] == "uCryptoWildcard" and L["key"] == "2ae4678"
    assert L["hash"] == "MurmurHash3_32" and L["conversion"] == "uint32_to_float32"
    assert L["depth"] == truth.ids.shape[0] == 6
    assert L["channels"][:2] == ["uCryptoWildcard00.R", "uCryptoWildcard00.G"]
    assert len(L["channels"]) == 12
    assert L["id_channel_type"] == "float"
    assert L["manifest"] == {"source": "inline", "path": None, "names": len(truth.manifest),
                             "ids": len(set(truth.manifest.values()))}
    assert L["data_window"] == {"x": 167, "y": 0, "width": 626, "height": 540}
    assert isinstance(L["warnings"], list) and isinstance(j["warnings"], list)


def test_info_json_sidecar_and_multilayer(run, psyop):
    j = json.loads(run(psyop / "sidecar_manifest.exr", "--info:format=json", check=0).stdout)
    m = j["layers"][0]["manifest"]
    side = json.loads((psyop / "sidecar_manifest.crypto_asset.json").read_text())
    assert m["source"] == "sidecar" and m["path"] == "sidecar_manifest.crypto_asset.json"
    assert m["names"] == len(side)
    j = json.loads(run(psyop / "multichannel.exr", "--info:format=json", check=0).stdout)
    assert [l["name"] for l in j["layers"]] == ["crypto_asset", "crypto_material", "crypto_object"]
    assert j["subimages"][0]["tiled"] is True


def test_info_check_passes_on_fixtures(run, psyop):
    for f in sorted({f for f, _ in FIXTURE_LAYERS}):
        p = run(psyop / f, "--info:check=1", check=0)
        assert "check: OK" in p.stdout


def test_info_check_lists_every_problem(run, tmp_path):
    h, w = 4, 5
    good, stray = hash_name("a"), hash_name("not_listed")
    ids0 = np.full((h, w), good, np.uint32)
    ids0[0, 0] = stray
    ids1 = np.full((h, w), good, np.uint32)  # the same id in two ranks
    cov = np.full((h, w), 0.5, np.float32)
    px, names = crypto_pixels(h, w, [(ids0, cov), (ids1, cov)])
    attrs = {"cryptomatte/abc1234/name": "CryptoObject",  # no hash, no conversion
             "cryptomatte/abc1234/manifest": json.dumps({"a": f"{good:08x}", "b": "12345678"})}
    f = write_channels(tmp_path / "bad.exr", px, names, attrs)
    p = run(f, "--info:format=json:check=1")
    assert p.returncode == 1
    problems = json.loads(p.stdout)["problems"]
    text = "\n".join(problems)
    assert "no hash metadata" in text
    assert "no conversion metadata" in text
    assert "not the hash of their name" in text and "'b'" in text
    assert "same id in two ranks" in text
    assert "no manifest name" in text and f"{stray:08x}" in text
    assert len(problems) == 5


# ---------------------------------------------------------------------------------------------
# Mattes

def read_matte(path):
    px, spec = read_image(path)
    assert spec.nchannels == 1 and spec.channelnames[0] == "A"
    assert spec.format == oiio.FLOAT
    return px[:, :, 0], spec


@pytest.mark.parametrize("fname,layer", FIXTURE_LAYERS)
def test_decrypt_every_name_matches_truth(run, psyop, tmp_path, fname, layer):
    truth = Layer(psyop / fname, layer)
    out = tmp_path / "all.exr"
    run(psyop / fname, "--layer", layer, "--decrypt", "-o", out, check=0)
    px, spec = read_image(out)
    assert (spec.x, spec.y, spec.width, spec.height) == truth.data_window
    assert (spec.full_x, spec.full_y, spec.full_width, spec.full_height) == truth.display_window
    channel_names = json.loads(spec.getattribute("idmatte/channel_names"))
    manifest = json.loads(spec.getattribute("idmatte/manifest"))
    assert sorted(channel_names.values()) == sorted(truth.manifest)
    assert len(set(channel_names)) == len(channel_names)  # unique
    for ch, name in channel_names.items():
        assert all(c.isascii() and (c.isalnum() or c in "_-") for c in ch)
        assert int(manifest[name], 16) == truth.manifest[name]
        got = px[:, :, list(spec.channelnames).index(ch)]
        np.testing.assert_array_equal(got, truth.matte([truth.manifest[name]]))


def test_decrypt_split_one_file_per_name(run, psyop, tmp_path):
    f = psyop / "special_chars.exr"
    truth = Layer(f, "special_chars")
    p = run(f, "--decrypt:split=1", "-o", tmp_path / "{name}.exr", "-v", check=0)
    files = sorted(tmp_path.glob("*.exr"))
    assert len(files) == len(truth.manifest)
    seen = set()
    for path in files:
        m, spec = read_matte(path)
        # Each file's header names the one entry that selects exactly its name.
        (entry,) = parse_list(spec.getattribute("idmatte/matte_list"))
        name = unescape_entry(entry)
        assert name in truth.manifest and name not in seen
        seen.add(name)
        assert path.name in p.stderr
        # File names keep UTF-8 names (равнина stays равнина): only what a file name cannot
        # hold is replaced (these names do not collide after that).
        assert path.stem == file_stem(name), (path.stem, name)
        np.testing.assert_array_equal(m, truth.matte([truth.manifest[name]]))
    assert len(seen) == len(truth.manifest)
    assert "равнина.exr" in [p.name for p in files]


def file_stem(name):
    """The file name a split decrypt gives `name`: UTF-8 kept, / \\ control characters and a
    leading dot replaced by _, trailing spaces and dots dropped (no collisions assumed)."""
    s = "".join("_" if c in "/\\" or ord(c) < 0x20 or ord(c) == 0x7F else c for c in name)
    if s.startswith("."):
        s = "_" + s[1:]
    return s.rstrip(" .") or "unnamed"


def test_matte_special_characters_by_list(run, psyop, tmp_path):
    f = psyop / "special_chars.exr"
    truth = Layer(f, "special_chars")
    lst = r'"name, with, comma", "name containing a \"quote\"  ", равнина, name_containing/slash'
    out = tmp_path / "m.exr"
    run(f, "--matte", lst, "-o", out, check=0)
    m, spec = read_matte(out)
    np.testing.assert_array_equal(m, truth.matte(truth.manifest.values()))
    assert spec.getattribute("idmatte/layer") == "special_chars"
    # The header holds the list text as Nuke writes it: parse-equivalent to what was given.
    assert "равнина" in spec.getattribute("idmatte/matte_list")


def test_matte_wildcards_and_windows(run, psyop, tmp_path):
    f = psyop / "cornellBox_CryptoWildcard.0001.exr"
    truth = Layer(f, "uCryptoWildcard")
    out = tmp_path / "w.exr"
    run(f, "--layer", "uCryptoWildcard", "--matte", "rect*", "-o", out, check=0)
    m, spec = read_matte(out)
    want = truth.matte(v for n, v in truth.manifest.items() if n.startswith("rect"))
    np.testing.assert_array_equal(m, want)
    assert (spec.x, spec.y, spec.full_width) == (167, 0, 960)
    # A literal '*' in a name: \\* in list text is the escaped asterisk.
    out2 = tmp_path / "lit.exr"
    run(f, "--matte", r"has_\\*_asterisk", "-o", out2, check=0)
    np.testing.assert_array_equal(read_matte(out2)[0],
                                  truth.matte([truth.manifest["has_*_asterisk"]]))


def test_matte_raw_id_and_null_id(run, psyop, tmp_path):
    f = psyop / "multichannel.exr"
    truth = Layer(f, "crypto_object")
    name = sorted(truth.manifest)[3]
    idf = bits_to_float(truth.manifest[name])
    out = tmp_path / "raw.exr"
    run(f, "--layer", "crypto_object", "--matte", f"<{idf:.12g}>, <0>", "-o", out, check=0)
    np.testing.assert_array_equal(read_matte(out)[0], truth.matte([truth.manifest[name], 0]))


def test_matte_file_invert_and_sidecar(run, psyop, tmp_path):
    f = psyop / "sidecar_manifest.exr"
    truth = Layer(f, "crypto_asset")
    names = sorted(truth.manifest)[:2]
    lst = tmp_path / "names.txt"
    lst.write_text("\n".join(names) + "\n\n")
    out, inv = tmp_path / "m.exr", tmp_path / "inv.exr"
    run(f, "--matte-file", lst, "-o", out, "--invert", "-o", inv, check=0)
    want = truth.matte_of_names(names)
    np.testing.assert_array_equal(read_matte(out)[0], want)
    m, spec = read_matte(inv)
    np.testing.assert_allclose(m, 1.0 - want, atol=1e-7)
    assert spec.getattribute("idmatte/inverted") == 1


def test_premult_multiplies_beauty(run, psyop, tmp_path):
    f = psyop / "multichannel.exr"
    truth = Layer(f, "crypto_object")
    names = sorted(truth.manifest)[:5]
    out = tmp_path / "pm.exr"
    run(f, "--layer", "crypto_object", "--matte", ", ".join(names), "--premult", "-o", out, check=0)
    px, spec = read_image(out)
    assert list(spec.channelnames) == ["R", "G", "B", "A"]
    want = truth.beauty() * truth.matte_of_names(names)[:, :, None]
    assert want.max() > 0
    np.testing.assert_allclose(px, want, rtol=1e-6, atol=1e-7)


def test_keep_metadata(run, psyop, tmp_path):
    f = psyop / "sidecar_manifest.exr"
    plain, kept = tmp_path / "plain.exr", tmp_path / "kept.exr"
    run(f, "--matte", "*", "-o", plain, "-o:keep-metadata=1", kept, check=0)
    assert crypto_attributes(read_image(plain)[1]) == {}
    a = crypto_attributes(read_image(kept)[1])
    assert a["cryptomatte/28322e9/name"] == "crypto_asset"
    assert a["cryptomatte/28322e9/hash"] == "MurmurHash3_32"
    # The sidecar would not resolve next to the output: it is carried inline.
    side = json.loads((psyop / "sidecar_manifest.crypto_asset.json").read_text())
    assert json.loads(a["cryptomatte/28322e9/manifest"]) == side
    assert "cryptomatte/28322e9/manif_file" not in a


# ---------------------------------------------------------------------------------------------
# Keyable and previews

def test_keyable_exr(run, psyop, tmp_path):
    f = psyop / "cornellBox_CryptoWildcard.0001.exr"
    truth = Layer(f, "uCryptoWildcard")
    out = tmp_path / "k.exr"
    run(f, "--keyable", "-o", out, check=0)
    px, spec = read_image(out)
    r, g, b = keyable(truth)
    np.testing.assert_allclose(px[:, :, 0], r, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(px[:, :, 1], g, rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(px[:, :, 2].view(np.uint32), b)  # bit-exact ids
    assert (spec.x, spec.full_width) == (167, 960)


@pytest.mark.parametrize("mode", ["colors", "edges"])
def test_preview_exr(run, psyop, tmp_path, mode):
    f = psyop / "multichannel.exr"
    truth = Layer(f, "crypto_material")
    out = tmp_path / "p.exr"
    run(f, "--layer", "crypto_material", f"--preview:mode={mode}", "-o", out, check=0)
    px, _ = read_image(out)
    np.testing.assert_allclose(px, preview_colors(truth, mode), rtol=1e-5, atol=1e-6)


def test_preview_highlight(run, psyop, tmp_path):
    f = psyop / "multichannel.exr"
    truth = Layer(f, "crypto_asset")
    plain, hi = tmp_path / "p.exr", tmp_path / "h.exr"
    name = sorted(truth.manifest)[0]
    run(f, "--layer", "crypto_asset", "--preview", "-o", plain,
        f"--preview:highlight={name}", "-o", hi, check=0)
    a, b = read_image(plain)[0], read_image(hi)[0]
    m = truth.matte_of_names([name])
    assert np.all(b[m == 0] == a[m == 0])
    assert np.all(b[m > 0.5] > a[m > 0.5])


def test_png_outputs_display_transform(run, psyop, tmp_path):
    f = psyop / "cornellBox_CryptoWildcard.0001.exr"
    truth = Layer(f, "uCryptoWildcard")
    pp, mp, raw = tmp_path / "p.png", tmp_path / "m.png", tmp_path / "raw.png"
    run(f, "--preview", "-o", pp, "-o:colorspace=none", raw, "--matte", "rect*", "-o", mp,
        check=0)
    # The colour preview goes through linear -> sRGB, expanded to the display window.
    px, spec = read_image(pp)
    assert spec.format == oiio.UINT16 and (spec.width, spec.height) == (960, 540)
    want = expand_to_display(srgb_encode(preview_colors(truth)), truth.data_window,
                             truth.display_window)
    np.testing.assert_allclose(px, np.clip(want, 0, 1), atol=2.5 / 65535)
    rawpx = read_image(raw)[0]
    np.testing.assert_allclose(rawpx, np.clip(expand_to_display(preview_colors(truth),
                               truth.data_window, truth.display_window), 0, 1), atol=1.5 / 65535)
    # A matte is data: no transform, just quantised.
    m = read_image(mp)[0][:, :, 0]
    want_m = expand_to_display(truth.matte(v for n, v in truth.manifest.items()
                                           if n.startswith("rect")), truth.data_window,
                               truth.display_window)
    np.testing.assert_allclose(m, np.clip(want_m, 0, 1), atol=1.0 / 65535)


def test_ocio_env_overrides(run, psyop, tmp_path):
    cfg = Path(__file__).resolve().parents[1] / "support" / "half_view.ocio"
    f = psyop / "special_chars.exr"
    truth = Layer(f, "special_chars")
    out = tmp_path / "p.tif"
    run(f, "--preview", "-o", out, env={"OCIO": str(cfg)}, check=0)
    np.testing.assert_allclose(read_image(out)[0], np.clip(0.5 * preview_colors(truth), 0, 1),
                               atol=1.5 / 65535)


# ---------------------------------------------------------------------------------------------
# Pick

def first_pixel(truth, pred):
    ys, xs = np.nonzero(pred)
    return int(xs[0]) + truth.data_window[0], int(ys[0]) + truth.data_window[1]


def test_pick_add_remove_json(run, psyop):
    f = psyop / "special_chars.exr"
    truth = Layer(f, "special_chars")
    x, y = first_pixel(truth, (truth.ids[0] != 0) & (truth.cov[0] > 0.5))
    dx, dy = x - truth.data_window[0], y - truth.data_window[1]
    want_id = int(truth.ids[0][dy, dx])
    want_name = {v: n for n, v in truth.manifest.items()}[want_id]
    j = json.loads(run(f, "--pick", f"{x},{y}:format=json", check=0).stdout)
    assert j["id"] == f"{want_id:08x}" and j["name"] == want_name and j["rank"] == 0
    assert j["coverage"] == pytest.approx(float(truth.cov[0][dy, dx]))
    # Picking again adds the next rank; remove drops the name from the list.
    p = run(f, "--matte", "other", "--pick", f"{x},{y}", "--pick:mode=remove", f"{x},{y}",
            check=0)
    lines = p.stdout.splitlines()
    assert len(lines) == 2 and lines[0].startswith("other, ") and lines[1] == "other"


def test_pick_edits_matte_then_writes_it(run, render_file, tmp_path):
    truth = Layer(render_file, "CryptoObject")
    x, y = 30, 30  # the centre of the bunny disc
    out = tmp_path / "m.exr"
    p = run(render_file, "--layer", "CryptoObject", "--matte", "ground", "--pick", f"{x},{y}",
            "-o", out, check=0)
    assert p.stdout.strip() == "ground, body"
    m, spec = read_matte(out)
    np.testing.assert_array_equal(m, truth.matte_of_names(["ground", "body"]))
    assert spec.getattribute("idmatte/matte_list") == "ground, body"


def test_pick_outside_prints_unchanged_list(run, psyop):
    f = psyop / "cornellBox_CryptoWildcard.0001.exr"
    p = run(f, "--matte", "a", "--pick", "5,5", check=0)  # x=5 is left of the data window
    assert p.stdout.strip() == "a" and "nothing to add" in p.stderr


# ---------------------------------------------------------------------------------------------
# Render and chains

def test_render_then_mattes(run, render_file, scene_file, tmp_path):
    truth = Layer(render_file, "CryptoObject")
    assert set(truth.manifest) == {"body", "ground", "comma, inside"}
    out = tmp_path / "r.exr"
    a, b = tmp_path / "a.exr", tmp_path / "b.exr"
    run("--render", scene_file, "-o", out, "--layer", "CryptoObject",
        "--matte", 'body, "comma, inside"', "-o", a, "--layer", "CryptoMaterial",
        "--matte", "fur", "-o", b, check=0)
    np.testing.assert_array_equal(read_matte(a)[0],
                                  Layer(out, "CryptoObject").matte_of_names(["body", "comma, inside"]))
    np.testing.assert_array_equal(read_matte(b)[0], Layer(out, "CryptoMaterial").matte_of_names(["fur"]))
    assert not list(tmp_path.glob(".*"))  # no temporary files left


def test_chain_three_outputs(run, render_file, tmp_path):
    truth = Layer(render_file, "CryptoObject")
    outs = [tmp_path / f"{n}.exr" for n in ("a", "b", "c")]
    p = run(render_file, "--layer", "CryptoObject", "--matte", "body", "-o", outs[0],
            "--matte", "ground", "-o", outs[1], "--keyable", "-o", outs[2], "-v", check=0)
    np.testing.assert_array_equal(read_matte(outs[0])[0], truth.matte_of_names(["body"]))
    np.testing.assert_array_equal(read_matte(outs[1])[0], truth.matte_of_names(["ground"]))
    np.testing.assert_array_equal(read_image(outs[2])[0][:, :, 2].view(np.uint32), truth.ids[0])
    for o in outs:
        assert f"wrote {o}" in p.stderr


def test_chain_of_mattes_of_one_layer(run, psyop, tmp_path):
    # Mattes only, of one layer: made in one pass over the file (each output its own list,
    # the invert of the right one), on a data window off the origin.
    f = psyop / "cornellBox_CryptoWildcard.0001.exr"
    truth = Layer(f, "uCryptoWildcard")
    names = sorted(truth.manifest)
    lst = tmp_path / "names.txt"
    lst.write_text("\n".join(names[2:4]) + "\n")
    outs = [tmp_path / f"{n}.exr" for n in ("a", "inv", "b", "c")]
    run(f, "--layer", "uCryptoWildcard", "--matte", "rect*", "-o", outs[0], "--invert", "-o", outs[1],
        "--matte-file", lst, "-o", outs[2], "--matte", names[0], "-o", outs[3], check=0)
    rect = truth.matte(v for n, v in truth.manifest.items() if n.startswith("rect"))
    np.testing.assert_array_equal(read_matte(outs[0])[0], rect)
    np.testing.assert_allclose(read_matte(outs[1])[0], 1.0 - rect, atol=1e-7)
    np.testing.assert_array_equal(read_matte(outs[2])[0], truth.matte_of_names(names[2:4]))
    m, spec = read_matte(outs[3])
    np.testing.assert_array_equal(m, truth.matte_of_names([names[0]]))
    assert (spec.x, spec.y, spec.full_width) == (167, 0, 960)


def test_existing_output_is_overwritten(run, render_file, tmp_path):
    out = tmp_path / "m.exr"
    out.write_bytes(b"old")
    run(render_file, "--layer", "CryptoObject", "--matte", "body", "-o", out, check=0)
    assert read_matte(out)[0].shape == (64, 96)
