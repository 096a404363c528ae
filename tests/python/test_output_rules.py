# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The core's output rule and frame resolution as Python meets them (issue 19): a write never
replaces a file its inputs came from, errors name the path the user gave (never a temporary
one), and sequences resolve with the CLI's rules and words. Pixels are compared with the
independent reference decoder (tests/support/idmatte_reference.py)."""

import os

import numpy as np
import pytest

import idmatte
import idmatte_reference as ref
from conftest import DEMO_SCENE


@pytest.fixture
def render_copy(demo_render, tmp_path):
    f = tmp_path / "render.exr"
    f.write_bytes(demo_render.read_bytes())
    return f


# ---------------------------------------------------------------------------------------------
# 0. Every write protects the files its inputs came from

@pytest.mark.parametrize("spelling", ["same", "dot", "symlink"])
def test_write_exr_like_a_layer_never_overwrites_its_file(render_copy, spelling):
    folder = render_copy.parent
    if spelling == "symlink":
        (folder / "alias.exr").symlink_to(render_copy)
    target = {"same": str(render_copy), "dot": f"{folder}/./render.exr",
              "symlink": str(folder / "alias.exr")}[spelling]
    before = render_copy.read_bytes()
    L = idmatte.open(str(render_copy)).layer("CryptoObject")
    m = L.matte("bunny1:*")
    with pytest.raises(idmatte.OutputError, match="is also an input: refusing to overwrite"):
        idmatte.write_exr(target, m, like=L)
    with pytest.raises(idmatte.OutputError, match="is also an input"):
        L.save_matte("bunny1:*", target)
    assert render_copy.read_bytes() == before
    assert not [n for n in os.listdir(folder) if ".tmp-" in n]


def test_write_exr_like_a_layer_writes_elsewhere(render_copy, tmp_path):
    L = idmatte.open(str(render_copy)).layer("CryptoObject")
    out = tmp_path / "m.exr"
    idmatte.write_exr(str(out), L.matte("bunny1:*"), like=L)
    pixels, _ = ref.read_image(out)
    truth = ref.read_image(render_copy)
    assert pixels.shape[:2] == truth[0].shape[:2]
    np.testing.assert_array_equal(pixels[..., 0], L.matte("bunny1:*"))


# ---------------------------------------------------------------------------------------------
# 13. Errors name the path the user gave

def test_render_into_a_missing_folder_names_the_given_path(tmp_path):
    target = tmp_path / "nonexist" / "x.exr"
    with pytest.raises(idmatte.OutputError) as e:
        idmatte.render(DEMO_SCENE, str(target))
    assert str(e.value).startswith(f"{target}: "), str(e.value)
    assert "does not exist" in str(e.value) and ".tmp-" not in str(e.value)


def test_writer_errors_never_name_the_temporary_file(tmp_path):
    # A file where the folder should be.
    (tmp_path / "blocker").write_text("x")
    for write in (lambda p: idmatte.write_exr(p, np.zeros((2, 2), np.float32)),
                  lambda p: idmatte.render(DEMO_SCENE, p)):
        with pytest.raises(idmatte.Error) as e:
            write(str(tmp_path / "blocker" / "x.exr"))
        assert str(e.value).startswith(str(tmp_path / "blocker" / "x.exr") + ": ")
        assert "is not a folder" in str(e.value) and ".tmp-" not in str(e.value)


def test_output_directory_is_named_a_directory(tmp_path):
    (tmp_path / "adir.exr").mkdir()
    with pytest.raises(idmatte.OutputError, match="is a directory"):
        idmatte.write_exr(str(tmp_path / "adir.exr"), np.zeros((2, 2), np.float32))


# ---------------------------------------------------------------------------------------------
# 16. Frame resolution and the missing-frames text, from the core

def test_sequence_frames_given_or_on_disk(tmp_path):
    for f in (1, 2, 10):
        (tmp_path / f"s.{f:04d}.exr").write_bytes(b"")
    pattern = str(tmp_path / "s.####.exr")
    assert idmatte.sequence_frames(pattern) == [1, 2, 10]
    assert idmatte.sequence_frames(pattern, "1-3, 5") == [1, 2, 3, 5]
    assert idmatte.sequence_frames(idmatte.PathPattern(pattern), [5, 1, 5, np.int64(2)]) == \
        [5, 1, 2]
    assert idmatte.sequence_frames(pattern, []) == []
    with pytest.raises(idmatte.UsageError, match="frames are 0 or more"):
        idmatte.sequence_frames(pattern, [1, -2])
    with pytest.raises(TypeError):
        idmatte.sequence_frames(pattern, [1.5])
    with pytest.raises(TypeError):
        idmatte.sequence_frames(pattern, 5.5)
    assert idmatte.sequence_frames(str(tmp_path / "still.exr")) == [0]
    with pytest.raises(idmatte.UsageError, match="has no frame token"):
        idmatte.sequence_frames(str(tmp_path / "still.exr"), "1-3")


def test_missing_frames_and_their_text(tmp_path):
    for f in (1, 2, 10):
        (tmp_path / f"s.{f:04d}.exr").write_bytes(b"")
    pattern = str(tmp_path / "s.####.exr")
    frames = list(range(1, 13))
    missing = idmatte.missing_frames(pattern, frames)
    assert missing == [3, 4, 5, 6, 7, 8, 9, 11, 12]
    assert idmatte.missing_frames_text(pattern, missing, len(frames)) == \
        "missing frames 3-9, 11-12 (9 frames)"
    assert idmatte.missing_frames_text(pattern, [3], 12) == "missing frame 3"
    assert idmatte.missing_frames_text(pattern, [], 12) == ""
    assert idmatte.missing_frames_text(str(tmp_path / "x.exr"), [0], 1) == "no such file"


def test_hash_pattern_matching_nothing_gets_the_hint(tmp_path):
    for f in (1, 2):
        (tmp_path / f"s.{f:04d}.exr").write_bytes(b"")
    hint = "(# is one digit here: #### is four)"
    one = str(tmp_path / "s.#.exr")
    with pytest.raises(idmatte.UsageError) as e:
        idmatte.sequence_frames(one)
    assert str(e.value) == f"{one}: no files match this sequence {hint}"
    assert idmatte.missing_frames_text(one, [1, 2], 2) == f"missing frames 1-2 (2 frames) {hint}"
    # @ tokens get their own spelling; printf tokens have no such confusion.
    assert idmatte.missing_frames_text(str(tmp_path / "s.@.exr"), [1], 1) == \
        "missing frame 1 (@ is one digit here: @@@@ is four)"
    assert idmatte.missing_frames_text(str(tmp_path / "s.%d.exr"), [7], 1) == "missing frame 7"


def test_jobs_resolve_frames_through_the_core(render_sequence, tmp_path):
    from idmatte import jobs

    assert not hasattr(jobs, "frame_path") and not hasattr(jobs, "parse_frames")
    out = str(tmp_path / "m.####.exr")
    report = jobs.extract_sequence(render_sequence, [2, 1, 2], "CryptoObject", "bunny1:*", out)
    assert [r.frame for r in report] == [2, 1]
    with pytest.raises(idmatte.UsageError, match="frames are 0 or more"):
        jobs.extract_sequence(render_sequence, [-1], "CryptoObject", "bunny1:*", out)
