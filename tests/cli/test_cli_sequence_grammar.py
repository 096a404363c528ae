# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The command's sequence grammar against the shared table tests/data/sequence_grammar.json
(tests/python/test_sequence_grammar.py holds Python to the same table, and to the CLI's
messages). Each frame file is a symlink to one small render; `--info` prints one description
per frame in frame order, which shows the frames the CLI chose and the paths it read."""

import re

import pytest
from sequence_table import TABLE, expected_frames


def frames_read(stdout, name):
    """The frames whose files --info described, in order (a file's path repeats within its
    own description, never after another frame)."""
    found = [int(m) for m in re.findall(re.escape(name) + r"\.(\d+)\.exr", stdout)]
    return [f for i, f in enumerate(found) if i == 0 or f != found[i - 1]]


def make_sequence(folder, frames, source):
    folder.mkdir(exist_ok=True)
    for f in frames:
        link = folder / f"in.{f:04d}.exr"
        if not link.exists():
            link.symlink_to(source)
    return folder / "in.####.exr"


def error_line(p):
    lines = p.stderr.splitlines()
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith("idmatte: error: "), lines[0]
    return lines[0][len("idmatte: error: "):]


@pytest.mark.parametrize("row", TABLE["frames"], ids=lambda r: repr(r["text"]))
def test_frame_list(row, run, render_file, tmp_path):
    if "error" in row:
        seq = make_sequence(tmp_path / "seq", [1], render_file)
        p = run(seq, "--frames", row["text"], "--info")
        assert p.returncode == 2, p.stderr
        message = error_line(p)
        assert message.startswith(f"--frames {row['text']}: "), message
        assert row["error"] in message
        return
    frames = expected_frames(row)
    seq = make_sequence(tmp_path / "seq", frames, render_file)
    p = run(seq, "--frames", row["text"], "--info", check=0)
    assert frames_read(p.stdout, "in") == frames


@pytest.mark.parametrize("row", TABLE["patterns"], ids=lambda r: r["pattern"])
def test_path_pattern(row, run, render_file, tmp_path):
    pattern = tmp_path / row["pattern"]
    if "error" in row:
        p = run(pattern, "--info")
        assert p.returncode == 2
        assert error_line(p) == f"{pattern}: {row['error']}; use one (#### or %04d or @@@@)"
        return
    (tmp_path / row["path"]).symlink_to(render_file)
    p = run(pattern, "--frames", str(row["frame"]), "--info", check=0)
    assert str(tmp_path / row["path"]) in p.stdout
    # Without --frames, the sequence is the files on disk: just this one.
    p = run(pattern, "--info", check=0)
    assert str(tmp_path / row["path"]) in p.stdout and "1 frames: 1 done" in p.stderr


@pytest.mark.parametrize("row", TABLE["chunks"], ids=lambda r: f"{r['frames']}@{r['chunk']}")
def test_chunk(row, run, render_file, tmp_path):
    seq = make_sequence(tmp_path / "seq", range(1, 13), render_file)
    p = run(seq, "--frames", row["frames"], "--chunk", row["chunk"], "--info")
    if "error" in row:
        assert p.returncode == 2
        message = error_line(p)
        assert message.startswith(f"--chunk {row['chunk']}: ") and row["error"] in message
        return
    assert p.returncode == 0, p.stderr
    assert frames_read(p.stdout, "in") == row["slice"]
