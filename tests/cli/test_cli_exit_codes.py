# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Exit codes come from the kind of the error (idmatte::ErrorKind), one case per kind and code:
0 ok; 2 bad usage, or the one input of a run that cannot be read (Input), is corrupt (Format)
or is too large (Resource); 1 an output that cannot be written, any failed frame of a batch,
or --info:check=1 finding problems. Each error is one stderr line naming what is at fault."""

import os

import numpy as np
import pytest

from bad_files import claim_huge_window
from idmatte_reference import hash_name, write_crypto_exr


def small(path):
    ids = np.full((4, 6, 2), 0, np.uint32)
    ids[..., 0] = hash_name("a")
    cov = np.zeros((4, 6, 2), np.float32)
    cov[..., 0] = 1
    return write_crypto_exr(path, ids, cov, manifest={"a": f"{hash_name('a'):08x}"})


def huge_window(path):
    """A small file whose header claims a 60000 x 60000 data window."""
    small(path)
    return claim_huge_window(path, 60000)


def one_line(p, *words):
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("idmatte: error: "), p.stderr
    for w in words:
        assert str(w) in lines[0], (w, lines[0])


def test_ok_is_0(run, tmp_path):
    f = small(tmp_path / "in.exr")
    p = run(f, "--matte", "a", "-o", tmp_path / "m.exr")
    assert p.returncode == 0 and p.stderr == "" and (tmp_path / "m.exr").exists()


@pytest.mark.parametrize("args,words", [
    (["--lyer", "x"], ["--lyer", "unknown option"]),
    (["--matte", '"a', "-o", "m.exr"], ["--matte", "unclosed quote"]),
    (["--frames", "3-1", "--info"], ["--frames 3-1", "ends before it starts"]),
    (["--layer", "Nope", "--matte", "a", "-o", "m.exr"], ["no layer 'Nope'"]),
])
def test_usage_is_2(run, tmp_path, args, words):
    f = small(tmp_path / "in.####.exr" if "--frames" in args else tmp_path / "in.exr")
    p = run(f, *args, cwd=tmp_path)
    assert p.returncode == 2
    one_line(p, *words)
    assert not (tmp_path / "m.exr").exists()


def test_input_is_2(run, tmp_path):
    p = run(tmp_path / "missing.exr", "--matte", "a", "-o", tmp_path / "m.exr")
    assert p.returncode == 2
    one_line(p, tmp_path / "missing.exr", "no such file")
    if os.geteuid() != 0:  # root reads anything
        f = small(tmp_path / "locked.exr")
        f.chmod(0)
        p = run(f, "--matte", "a", "-o", tmp_path / "m.exr")
        assert p.returncode == 2
        one_line(p, f, "cannot open")
    assert not (tmp_path / "m.exr").exists()


def test_format_is_2(run, tmp_path):
    text = tmp_path / "text.exr"
    text.write_text("not an image\n")
    p = run(text, "--matte", "a", "-o", tmp_path / "m.exr")
    assert p.returncode == 2
    one_line(p, text, "cannot open")
    ids = np.full((4, 6, 2), hash_name("a"), np.uint32)
    half = write_crypto_exr(tmp_path / "half.exr", ids, np.ones((4, 6, 2), np.float32),
                            id_type="half")
    p = run(half, "--matte", "a", "-o", tmp_path / "m.exr")
    assert p.returncode == 2
    one_line(p, half, "layer 'CryptoObject'", "half")
    assert not (tmp_path / "m.exr").exists()


def test_resource_is_2(run, tmp_path):
    # The keyable image needs the decoded ranks: 60000x60000 of them do not fit. (A single matte
    # streams them, and fails on the truncated pixel data instead; see below.)
    f = huge_window(tmp_path / "huge.exr")
    p = run(f, "--keyable", "-o", tmp_path / "k.exr", timeout=60)
    assert p.returncode == 2
    one_line(p, f, "layer 'CryptoObject'", "60000x60000 is too large to decode")
    assert not (tmp_path / "k.exr").exists()


def test_streamed_matte_of_a_huge_truncated_window_fails_on_its_pixels(run, tmp_path):
    # One matte streams: it needs the matte's 14 GB, not the ranks', so this machine may hold
    # it, and the truncated pixel data is what fails (quickly, before the matte is touched).
    f = huge_window(tmp_path / "huge.exr")
    p = run(f, "--matte", "a", "-o", tmp_path / "m.exr", timeout=60)
    assert p.returncode == 2
    one_line(p, f, "layer 'CryptoObject'")
    assert "too large" in p.stderr or "cannot read pixels" in p.stderr, p.stderr
    assert not (tmp_path / "m.exr").exists()


def test_output_that_is_an_input_is_2(run, tmp_path):
    # The output is the input under another name: bad usage, found by file identity while
    # planning (issue 19: one check, one message, one exit code).
    f = small(tmp_path / "in.exr")
    (tmp_path / "alias.exr").symlink_to(f)
    before = f.read_bytes()
    p = run(f, "--matte", "a", "-o", tmp_path / "alias.exr")
    assert p.returncode == 2
    one_line(p, tmp_path / "alias.exr", "is also an input: refusing to overwrite")
    assert f.read_bytes() == before


def test_failed_frame_of_a_batch_is_1(run, tmp_path):
    # Frame 2 is missing: an Input error, but in a batch the other frames are written.
    for frame in (1, 3):
        small(tmp_path / f"in.{frame:04d}.exr")
    p = run(tmp_path / "in.####.exr", "--frames", "1-3", "--matte", "a",
            "-o", tmp_path / "m.####.exr")
    assert p.returncode == 1
    assert (tmp_path / "m.0001.exr").exists() and (tmp_path / "m.0003.exr").exists()
    assert not (tmp_path / "m.0002.exr").exists()
    errors = [l for l in p.stderr.splitlines() if l.startswith("idmatte: error: ")]
    assert errors == [f"idmatte: error: {tmp_path / 'in.####.exr'}: missing frame 2"], p.stderr


def test_check_finding_problems_is_1(run, tmp_path):
    ids = np.full((4, 6, 2), hash_name("a"), np.uint32)
    f = write_crypto_exr(tmp_path / "nomanifest.exr", ids, np.ones((4, 6, 2), np.float32))
    p = run(f, "--info:check=1")
    assert p.returncode == 1 and "no manifest" in p.stdout
