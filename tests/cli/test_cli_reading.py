# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Reading what users bring: a file whose sidecar is missing or broken, a truncated copy, raw
ids in hex, and the names a decrypt gives files and channels. Truth is computed with numpy over
the raw channels (cli_truth.Layer) and the reference hash, never with idmatte."""

import json
import shutil

import numpy as np
import OpenImageIO as oiio

from cli_truth import Layer
from idmatte_reference import hash_name, read_image, write_crypto_exr


def read_matte(path):
    px, spec = read_image(path)
    return px[:, :, 0], spec


def warnings_of(p):
    return [l for l in p.stderr.splitlines() if "warning" in l]


# ---------------------------------------------------------------------------------------------
# 1. A missing or broken sidecar: names are still hashed, the matte is written, one warning

def test_missing_sidecar_warns_once_and_the_matte_is_made_by_hash(run, psyop, tmp_path):
    f = tmp_path / "sidecar_manifest.exr"
    shutil.copy(psyop / "sidecar_manifest.exr", f)  # without its .json
    truth = Layer(psyop / "sidecar_manifest.exr", "crypto_asset")  # the same pixels
    out = tmp_path / "m.exr"
    p = run(f, "--matte", "leftAsset", "-o", out, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "symlink" not in p.stderr
    w = [l for l in warnings_of(p) if "sidecar" in l]
    assert len(w) == 1, p.stderr
    assert "sidecar manifest 'sidecar_manifest.crypto_asset.json' not found; names are still hashed" in w[0]
    want = truth.matte([hash_name("leftAsset")])
    assert want.max() > 0
    np.testing.assert_array_equal(read_matte(out)[0], want)
    # From another folder, by relative path: the same.
    p = run(f.name, "--matte", "leftAsset", "-o", "m2.exr", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    np.testing.assert_array_equal(read_matte(tmp_path / "m2.exr")[0], want)


def test_garbage_sidecar_warns_during_matte_too(run, psyop, tmp_path):
    f = tmp_path / "sidecar_manifest.exr"
    shutil.copy(psyop / "sidecar_manifest.exr", f)
    (tmp_path / "sidecar_manifest.crypto_asset.json").write_text('{"leftAsset": "ce40')
    out = tmp_path / "m.exr"
    p = run(f, "--matte", "leftAsset", "-o", tmp_path / "l.exr", "--keyable", "-o",
            tmp_path / "k.exr", "--matte", "rightAsset", "-o", out)
    assert p.returncode == 0, p.stderr
    w = [l for l in warnings_of(p) if "sidecar" in l or "manifest" in l]
    assert len(w) == 1, p.stderr  # once, though three commands use the layer
    assert "names are still hashed" in w[0] and str(f) in w[0]
    truth = Layer(psyop / "sidecar_manifest.exr", "crypto_asset")
    np.testing.assert_array_equal(read_matte(out)[0], truth.matte([hash_name("rightAsset")]))


# ---------------------------------------------------------------------------------------------
# 10. A truncated copy

def truncated_copy(psyop, tmp_path):
    src = psyop / "sidecar_manifest.exr"
    data = src.read_bytes()
    f = tmp_path / "cut.exr"
    f.write_bytes(data[: len(data) * 2 // 3])
    shutil.copy(psyop / "sidecar_manifest.crypto_asset.json",
                tmp_path / "sidecar_manifest.crypto_asset.json")
    return f, len(data) * 2 // 3


def test_info_says_a_file_is_truncated(run, psyop, tmp_path):
    f, size = truncated_copy(psyop, tmp_path)
    p = run(f, "--info")
    assert "truncated" in p.stdout, p.stdout
    assert "offset table" in p.stdout and "past the end" in p.stdout
    assert str(size) in p.stdout  # the file's real size
    j = json.loads(run(f, "--info:format=json").stdout)
    assert any("truncated" in w for w in j["warnings"]), j["warnings"]
    # An intact file says nothing of the kind.
    p = run(psyop / "sidecar_manifest.exr", "--info", check=0)
    assert "truncated" not in p.stdout


def test_matte_of_a_truncated_file_says_truncated_or_corrupt(run, psyop, tmp_path):
    f, _ = truncated_copy(psyop, tmp_path)
    out = tmp_path / "m.exr"
    p = run(f, "--matte", "leftAsset", "-o", out)
    assert p.returncode == 2, p.stderr
    errors = [l for l in p.stderr.splitlines() if "error" in l]
    assert len(errors) == 1, p.stderr
    assert str(f) in errors[0] and "truncated or corrupt" in errors[0], errors[0]
    assert "Unable to query" not in p.stderr
    assert not out.exists()
    # A pick reads the same ranks: the same error, not dressed as the option's own
    # ("--cannot read pixels ... (:origin=bottom)").
    p = run(f, "--pick:origin=bottom", "3,3")
    assert p.returncode == 2 and "truncated or corrupt" in p.stderr, p.stderr
    assert "--cannot" not in p.stderr and "origin=bottom" not in p.stderr, p.stderr


# ---------------------------------------------------------------------------------------------
# 11. Raw ids in hex, as --info prints them

def test_hex_raw_id_is_the_id_with_those_bits(run, psyop, tmp_path):
    f = psyop / "sidecar_manifest.exr"
    truth = Layer(f, "crypto_asset")
    bits = truth.manifest["leftAsset"]
    assert bits == hash_name("leftAsset")
    out = tmp_path / "hex.exr"
    run(f, "--matte", f"<0x{bits:08x}>", "-o", out, check=0)
    want = truth.matte([bits])
    assert want.max() > 0
    np.testing.assert_array_equal(read_matte(out)[0], want)
    # Upper-case digits are the same id.
    run(f, "--matte", f"<0x{bits:08X}>", "-o", out, check=0)
    np.testing.assert_array_equal(read_matte(out)[0], want)


def test_hex_raw_id_bits_that_are_no_finite_float(run, tmp_path):
    # An id whose bits read as a NaN (exponent 255) is still the id with those bits.
    h, w = 2, 3
    ids = np.full((h, w, 1), 0x7fc00001, np.uint32)
    cov = np.full((h, w, 1), 0.75, np.float32)
    f = write_crypto_exr(tmp_path / "nan.exr", ids, cov)
    out = tmp_path / "m.exr"
    run(f, "--matte", "<0x7fc00001>", "-o", out, check=0)
    np.testing.assert_array_equal(read_matte(out)[0], cov[:, :, 0])


def test_hex_without_0x_or_with_other_lengths_is_refused(run, psyop, tmp_path):
    f = psyop / "sidecar_manifest.exr"
    for bad, hint in (("<ce406a47>", "<0xce406a47>"), ("<0xce40>", "8 hex digits"),
                      ("<0xce406a47a>", "8 hex digits"), ("<0xce406a4g>", "8 hex digits")):
        p = run(f, "--matte", bad, "-o", tmp_path / "x.exr")
        assert p.returncode == 2, (bad, p.stderr)
        assert bad in p.stderr and hint in p.stderr, (bad, p.stderr)
        assert not (tmp_path / "x.exr").exists()


# ---------------------------------------------------------------------------------------------
# 18. Decrypt names

def test_decrypt_names_for_files_and_channels(run, tmp_path):
    names = ['name containing a "quote"  ', "dots...", "12345", "++", "ok"]
    h, w = 2, len(names)
    ids = np.array([[hash_name(n) for n in names]] * h, np.uint32)[:, :, None]
    cov = np.ones((h, w, 1), np.float32)
    f = write_crypto_exr(tmp_path / "n.exr", ids, cov,
                         manifest={n: f"{hash_name(n):08x}" for n in names})
    split = tmp_path / "split"
    split.mkdir()
    run(f, "--decrypt:split=1", "-o", split / "m.exr", check=0)
    files = sorted(p.name for p in split.iterdir())
    assert files == sorted(["m.name containing a \"quote\".exr", "m.dots.exr", "m.12345.exr",
                            "m.++.exr", "m.ok.exr"]), files
    out = tmp_path / "all.exr"
    run(f, "--decrypt", "-o", out, check=0)
    spec = oiio.ImageInput.open(str(out)).spec()
    want = ["name_containing_a__quote___", "dots___", f"id_{hash_name('12345'):08x}",
            f"id_{hash_name('++'):08x}", "ok"]
    got = dict(zip(json.loads(spec.getattribute("idmatte/channel_names")).values(),
                   json.loads(spec.getattribute("idmatte/channel_names")).keys()))
    assert [got[n] for n in names] == want, got
