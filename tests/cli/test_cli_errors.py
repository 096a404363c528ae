# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Bad input and bad usage: each gives one line on stderr naming the file and the problem,
exit 2, and no output file. Also --help, --version and output safety."""

import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest

from idmatte_reference import crypto_pixels, hash_name, write_channels

ALL_OPTIONS = ["--info", "--layer", "--matte", "--matte-file", "--invert", "--premult",
               "--keyable", "--preview", "--pick", "--decrypt", "--render", "-o", "--frames",
               "--chunk", "--strict", "--skip-existing", "--threads", "-q", "-v", "--help",
               "--version"]
ALL_MODIFIERS = ["format=", "check=", "mode=", "highlight=", "split=", "keep-metadata=",
                 "colorspace=", "type="]


def one_error_line(p, *words):
    assert p.stdout == ""
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    for w in words:
        assert str(w) in lines[0], (w, lines[0])
    return lines[0]


def small_crypto(tmp_path, name="ok.exr", attrs=None, fmt="float", layer_names=("CryptoObject",)):
    h, w = 4, 6
    ids = np.full((h, w), hash_name("a"), np.uint32)
    cov = np.ones((h, w), np.float32)
    px, names = crypto_pixels(h, w, [(ids, cov), (np.zeros((h, w), np.uint32), 0 * cov)])
    chans, cols = [], []
    a = {}
    for i, ln in enumerate(layer_names):
        chans += [n.replace("CryptoObject", ln) for n in names]
        cols.append(px)
        key = f"{i:07x}"
        a.update({f"cryptomatte/{key}/name": ln, f"cryptomatte/{key}/hash": "MurmurHash3_32",
                  f"cryptomatte/{key}/conversion": "uint32_to_float32",
                  f"cryptomatte/{key}/manifest": json.dumps({"a": f"{hash_name('a'):08x}"})})
    a.update(attrs or {})
    return write_channels(tmp_path / name, np.concatenate(cols, axis=-1), chans, a, fmt=fmt)


def test_help_lists_every_option_and_modifier(run):
    p = run("--help", check=0)
    for o in ALL_OPTIONS:
        assert f"\n  {o}" in p.stdout or f", {o}" in p.stdout, o
    for m in ALL_MODIFIERS:
        assert f":{m}" in p.stdout, m
    assert "Examples:" in p.stdout and "overwritten" in p.stdout


def test_version(run):
    p = run("--version", check=0)
    assert p.stdout.startswith("idmatte ") and "OpenImageIO" in p.stdout


def test_no_arguments_is_usage(run):
    assert run().returncode == 2


def test_truncated_exr(run, psyop, tmp_path):
    src = (psyop / "multichannel.exr").read_bytes()
    bad = tmp_path / "trunc.exr"
    bad.write_bytes(src[: len(src) // 3])
    p = run(bad, "--layer", "crypto_object", "--matte", "*", "-o", tmp_path / "m.exr")
    assert p.returncode == 2
    one_error_line(p, bad)
    assert not (tmp_path / "m.exr").exists()
    assert [x.name for x in tmp_path.iterdir()] == ["trunc.exr"]


def test_no_crypto_metadata(run, tmp_path):
    f = write_channels(tmp_path / "plain.exr", np.zeros((4, 4, 4)), ["R", "G", "B", "A"])
    p = run(f, "--matte", "a", "-o", tmp_path / "m.exr")
    assert p.returncode == 2
    one_error_line(p, f, "no Cryptomatte layers")
    assert not (tmp_path / "m.exr").exists()


def test_half_ids_refused(run, tmp_path):
    f = small_crypto(tmp_path, fmt="half")
    p = run(f, "--matte", "a", "-o", tmp_path / "m.exr")
    assert p.returncode == 2
    one_error_line(p, f, "half")
    assert not (tmp_path / "m.exr").exists()


def test_sidecar_with_dotdot_refused(run, tmp_path):
    (tmp_path / "x.json").write_text('{"a": "00000000"}')
    sub = tmp_path / "sub"
    sub.mkdir()
    f = small_crypto(sub, attrs={"cryptomatte/0000000/manif_file": "../x.json"})
    p = run(f, "--matte", "a", "-o", sub / "m.exr")
    assert p.returncode == 2
    one_error_line(p, f, "'..'")
    assert not (sub / "m.exr").exists()


def test_unclosed_quote(run, tmp_path):
    f = small_crypto(tmp_path)
    p = run(f, "--matte", 'a, "b', "-o", tmp_path / "m.exr")
    assert p.returncode == 2
    one_error_line(p, "--matte", "unclosed quote")
    assert not (tmp_path / "m.exr").exists()


def test_layer_matches_nothing(run, tmp_path):
    f = small_crypto(tmp_path)
    p = run(f, "--layer", "CryptoMaterial", "--matte", "a", "-o", tmp_path / "m.exr")
    assert p.returncode == 2
    one_error_line(p, f, "no layer 'CryptoMaterial'", "CryptoObject")
    assert not (tmp_path / "m.exr").exists()


def test_layer_matches_two(run, tmp_path):
    f = small_crypto(tmp_path, layer_names=("A.CryptoObject", "B.CryptoObject"))
    p = run(f, "--layer", "CryptoObject", "--matte", "a", "-o", tmp_path / "m.exr")
    assert p.returncode == 2
    one_error_line(p, f, "ambiguous", "A.CryptoObject", "B.CryptoObject")
    p = run(f, "--matte", "a", "-o", tmp_path / "m.exr")
    assert p.returncode == 2
    one_error_line(p, f, "several layers")
    assert not (tmp_path / "m.exr").exists()


def test_missing_input(run, tmp_path):
    p = run(tmp_path / "nope.exr", "--matte", "a", "-o", tmp_path / "m.exr")
    assert p.returncode == 2
    one_error_line(p, tmp_path / "nope.exr", "no such file")


def test_unwritable_extension_before_any_work(run, tmp_path):
    f = small_crypto(tmp_path)
    p = run(f, "--matte", "a", "-o", tmp_path / "first.exr", "-o", tmp_path / "m.xyz")
    assert p.returncode == 2
    one_error_line(p, "m.xyz", "cannot write")
    assert not (tmp_path / "first.exr").exists()  # nothing was done


def test_usage_errors(run, tmp_path):
    f = small_crypto(tmp_path)
    cases = [
        (["--bogus"], "unknown option"),
        ([f, "--matte"], "needs an argument"),
        ([f, "-o", tmp_path / "m.exr"], "nothing to write"),
        ([f, "--invert", "-o", tmp_path / "m.exr"], "needs a matte"),
        ([f, "--keyable", "--premult", "-o", tmp_path / "m.exr"], "needs a matte"),
        ([f, "--pick", "1"], "X,Y"),
        ([f, "--pick:mode=sideways", "1,1"], "add or remove"),
        ([f, "--preview:mode=rainbow", "-o", tmp_path / "p.exr"], "colors"),
        ([f, "--info:colour=1"], "unknown modifier"),
        ([f, "--matte", "a", "-o", tmp_path / "m.exr", "-o", tmp_path / "m.exr"], "written twice"),
        ([f, "--matte", "a", "-o", f], "input"),
        ([f, "--decrypt", "-o", tmp_path / "d.png"], ".exr"),
        ([f, "--matte", "a", "-o", tmp_path / "nodir" / "m.exr"], "does not exist"),
        ([f, "--matte-file", tmp_path / "none.txt"], "cannot read"),
        (["--render", tmp_path / "s.json", "--matte", "a"], "followed by -o"),
        ([f, "--threads", "many"], "--threads"),
        ([f, "--matte", "a", "-o:colorspace=Nowhere", tmp_path / "m.png"], "Nowhere"),
    ]
    before = sorted(x.name for x in tmp_path.iterdir())
    for args, words in cases:
        p = run(*args)
        assert p.returncode == 2, (args, p.stderr)
        one_error_line(p, words)
    assert sorted(x.name for x in tmp_path.iterdir()) == before


def test_output_equal_to_input_other_spelling(run, tmp_path):
    f = small_crypto(tmp_path)
    before = f.read_bytes()
    p = run(f, "--matte", "a", "-o", f"{tmp_path}/./{f.name}")
    assert p.returncode != 0 and "input" in p.stderr
    assert f.read_bytes() == before


def test_bad_scene(run, tmp_path):
    s = tmp_path / "s.json"
    s.write_text('{"width": 10, "height": 10, "objects": [], "colour": 1}')
    p = run("--render", s, "-o", tmp_path / "r.exr")
    assert p.returncode == 2
    one_error_line(p, s, "colour")
    assert not (tmp_path / "r.exr").exists()


def test_read_only_folder(run):
    # Our own folder under /tmp (pytest's are private to root), so that `nobody` can read the
    # input when the tests run as root (root ignores permissions; nobody does not).
    base = Path(tempfile.mkdtemp(prefix="idmatte-ro-"))
    try:
        os.chmod(base, 0o755)
        f = small_crypto(base)
        os.chmod(f, 0o644)
        ro = base / "ro"
        ro.mkdir()
        os.chmod(ro, 0o555)
        preexec = None
        if os.geteuid() == 0:
            def preexec():
                os.setgid(65534)
                os.setuid(65534)
        p = run(f, "--matte", "a", "-o", ro / "m.exr", preexec_fn=preexec)
        assert p.returncode == 2
        one_error_line(p, ro / "m.exr", "not writable")
        assert list(ro.iterdir()) == []
    finally:
        os.chmod(base / "ro", 0o755)
        shutil.rmtree(base)


def test_disk_full_leaves_nothing(run, psyop, tmp_path):
    # /dev/full fails every write: the folder of the output is fine, the write is not. A
    # symlink cannot stand in for the temporary name, so use a tiny tmpfs when we may mount.
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("needs root to mount a tiny tmpfs")
    mnt = tmp_path / "full"
    mnt.mkdir()
    if os.system(f"mount -t tmpfs -o size=64k tmpfs {mnt} 2>/dev/null") != 0:
        pytest.skip("cannot mount tmpfs here")
    try:
        p = run(psyop / "cornellBox_CryptoWildcard.0001.exr", "--keyable", "-o", mnt / "k.exr")
        assert p.returncode == 1
        one_error_line(p, mnt / "k.exr")
        assert list(mnt.iterdir()) == []
    finally:
        os.system(f"umount {mnt}")
