# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""idmatte.jobs on the local thread pool (the Dask path is tests/python/test_dask.py)."""

import os

import numpy as np
import pytest

import idmatte
from idmatte import jobs


def read_exr(path):
    import OpenImageIO as oiio

    buf = oiio.ImageBuf(str(path))
    return idmatte.from_imagebuf(buf), buf.spec()


def test_frame_path_and_parse_frames():
    assert jobs.frame_path("shot.####.exr", 7) == "shot.0007.exr"
    assert jobs.frame_path("a/#.exr", 12) == "a/12.exr"
    assert jobs.frame_path("shot.%04d.exr", 7) == "shot.0007.exr"
    assert jobs.frame_path("shot.%d.exr", 7) == "shot.7.exr"
    assert jobs.frame_path("still.exr", 7) == "still.exr"
    assert jobs.parse_frames("1-5") == [1, 2, 3, 4, 5]
    assert jobs.parse_frames("1-10x3, 20") == [1, 4, 7, 10, 20]
    assert jobs.parse_frames(range(3)) == [0, 1, 2]
    assert jobs.parse_frames([np.int64(4)]) == [4]
    with pytest.raises(idmatte.Error, match="'1-'"):
        jobs.parse_frames("1-")
    with pytest.raises(idmatte.UsageError, match="ends before it starts"):
        jobs.parse_frames("5-1")
    with pytest.raises(TypeError):
        jobs.parse_frames(5.5)
    with pytest.raises(TypeError):
        jobs.parse_frames([1.5])


def test_extract_sequence_reports_each_frame(render_sequence, tmp_path):
    out = str(tmp_path / "matte.####.exr")
    seen = []
    report = jobs.extract_sequence(render_sequence, "1-5", "CryptoObject", ["bunny1:*"], out,
                                   progress=seen.append)
    assert isinstance(report, jobs.SequenceReport)
    assert [r.frame for r in report] == [1, 2, 3, 4, 5]
    assert sorted(r.frame for r in seen) == [1, 2, 3, 4, 5]
    assert [r.frame for r in report.written] == [1, 2, 5]
    assert not report.ok
    by_frame = {r.frame: r for r in report}
    assert "shot.0003.exr: no such file" in by_frame[3].message
    assert "shot.0004.exr" in by_frame[4].message and by_frame[4].status == "failed"
    assert "2 failed" in report.summary() and "3 written" in report.summary()
    # Exactly the written frames exist: no partial file, no temporary left behind.
    assert sorted(os.listdir(tmp_path)) == ["matte.0001.exr", "matte.0002.exr", "matte.0005.exr"]
    for r in report.written:
        L = idmatte.open(r.input).layer("CryptoObject")
        pixels, spec = read_exr(r.output)
        np.testing.assert_array_equal(pixels, L.matte(["bunny1:*"]))
        assert spec.get_string_attribute("idmatte/matte_list") == "bunny1:*"
    # The bunny moves 8 pixels per frame: the mattes differ.
    a, _ = read_exr(by_frame[1].output)
    b, _ = read_exr(by_frame[2].output)
    assert not np.array_equal(a, b)


def test_extract_sequence_one_worker_and_list_text(render_sequence, tmp_path):
    out = tmp_path / "m.%04d.exr"
    report = jobs.extract_sequence(render_sequence, [5, 1], "CryptoObject",
                                   'bunny1:body, "comma, inside"', out, max_workers=1)
    assert [r.frame for r in report] == [5, 1] and report.ok
    L = idmatte.open(jobs.frame_path(render_sequence, 5)).layer("CryptoObject")
    pixels, _ = read_exr(tmp_path / "m.0005.exr")
    np.testing.assert_array_equal(pixels, L.matte(["bunny1:body", "comma, inside"]))


def test_extract_sequence_bad_usage(render_sequence, tmp_path):
    out = str(tmp_path / "m.####.exr")
    with pytest.raises(idmatte.Error, match="unclosed quote"):
        jobs.extract_sequence(render_sequence, "1-2", "CryptoObject", '"open', out)
    with pytest.raises(idmatte.Error, match="add a frame token"):
        jobs.extract_sequence(render_sequence, "1-2", "CryptoObject", "a", str(tmp_path / "m.exr"))
    with pytest.raises(idmatte.Error, match="the input pattern"):
        jobs.extract_sequence(render_sequence, "1-2", "CryptoObject", "a", render_sequence)
    with pytest.raises(TypeError):
        jobs.extract_sequence(render_sequence, "1-2", 5, "a", out)
    with pytest.raises(TypeError):
        jobs.extract_sequence(render_sequence, "1-2", "CryptoObject", 5, out)
    with pytest.raises(TypeError):
        jobs.extract_sequence(render_sequence, "1-2", "CryptoObject", ["a", 5], out)
    with pytest.raises(TypeError):
        jobs.extract_sequence(5, "1-2", "CryptoObject", "a", out)
    assert os.listdir(tmp_path) == []
    assert jobs.extract_sequence(render_sequence, [], "CryptoObject", "a", out) == []


def test_wrong_layer_fails_every_frame(render_sequence, tmp_path):
    report = jobs.extract_sequence(render_sequence, "1-2", "CryptoObjekt", "a",
                                   str(tmp_path / "m.####.exr"))
    assert [r.status for r in report] == ["failed", "failed"]
    assert all("no layer 'CryptoObjekt'" in r.message for r in report)
    assert os.listdir(tmp_path) == []
