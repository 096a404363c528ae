# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Python's sequence grammar (idmatte.PathPattern, parse_frame_list, sequence_frames,
parse_chunk, chunk_slice, which idmatte.jobs and the viewer use) against the shared table tests/data/sequence_grammar.json,
which tests/cli/test_cli_sequence_grammar.py runs through the command. The error messages are
the CLI's: the part after the context is the same text."""

import pytest
from sequence_table import TABLE, expected_frames

import idmatte


def message_of(error):
    """The message after the context, as the CLI prints it after its own context."""
    text = str(error)
    assert text.startswith(error.context + ": "), (text, error.context)
    return text[len(error.context) + 2:]


@pytest.mark.parametrize("row", TABLE["frames"], ids=lambda r: repr(r["text"]))
def test_frame_list(row):
    if "error" in row:
        for parse in (idmatte.parse_frame_list, lambda t: idmatte.sequence_frames("s.#.exr", t)):
            with pytest.raises(idmatte.UsageError) as e:
                parse(row["text"])
            assert e.value.kind == "usage"
            assert e.value.context == f"frames '{row['text']}'"
            assert row["error"] in message_of(e.value)
        return
    frames = expected_frames(row)
    assert idmatte.parse_frame_list(row["text"]) == frames
    assert idmatte.sequence_frames("s.#.exr", row["text"]) == frames


@pytest.mark.parametrize("row", TABLE["patterns"], ids=lambda r: r["pattern"])
def test_path_pattern(row):
    if "error" in row:
        with pytest.raises(idmatte.UsageError) as e:
            idmatte.PathPattern(row["pattern"])
        assert str(e.value) == f"{row['pattern']}: {row['error']}; use one (#### or %04d or @@@@)"
        assert e.value.context == row["pattern"]
        with pytest.raises(idmatte.UsageError):
            idmatte.sequence_frames(row["pattern"], "1")
        return
    p = idmatte.PathPattern(row["pattern"])
    assert p.has_frame and p.text == row["pattern"]
    assert p.at(row["frame"]) == row["path"]


@pytest.mark.parametrize("row", TABLE["chunks"], ids=lambda r: f"{r['frames']}@{r['chunk']}")
def test_chunk(row):
    if "error" in row:
        with pytest.raises(idmatte.UsageError) as e:
            idmatte.parse_chunk(row["chunk"])
        assert row["error"] in message_of(e.value)
        return
    k, n = idmatte.parse_chunk(row["chunk"])
    assert idmatte.chunk_slice(idmatte.parse_frame_list(row["frames"]), k, n) == row["slice"]


def test_frames_from_ints_follow_the_grammar():
    # An iterable of ints is held to the rules of the text: in order, repeats dropped, no
    # negative frames.
    frames = lambda f: idmatte.sequence_frames("s.#.exr", f)  # noqa: E731
    assert frames([5, 1, 5, 2]) == [5, 1, 2]
    assert frames(range(3)) == [0, 1, 2]
    assert frames([]) == []
    with pytest.raises(idmatte.UsageError, match="frames are 0 or more"):
        frames([1, -2])
    with pytest.raises(TypeError):
        frames([1.5])


def test_pattern_without_token_and_on_disk(tmp_path):
    plain = idmatte.PathPattern(tmp_path / "plain.exr")
    assert not plain.has_frame and plain.at(9) == str(tmp_path / "plain.exr")
    assert plain.frames_on_disk() == []
    for name in ("s.0001.exr", "s.0010.exr", "s.12345.exr", "s.001.exr", "s.01234.exr",
                 "s.abcd.exr", "t.0002.exr"):
        (tmp_path / name).write_bytes(b"")
    # Exactly the names at() writes: 4 digits, or more without a leading zero.
    assert idmatte.PathPattern(str(tmp_path / "s.####.exr")).frames_on_disk() == [1, 10, 12345]
    assert idmatte.PathPattern(str(tmp_path / "s.%d.exr")).frames_on_disk() == [12345]
    with pytest.raises(idmatte.UsageError, match="negative"):
        idmatte.PathPattern("s.####.exr").at(-1)
    assert repr(idmatte.PathPattern("s.#.exr")) == "idmatte.PathPattern('s.#.exr')"
