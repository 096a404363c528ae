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


def test_frames_resolve_as_the_cli_resolves_them():
    # jobs keeps no grammar of its own: the core's PathPattern and sequence_frames.
    assert idmatte.PathPattern("shot.####.exr").at(7) == "shot.0007.exr"
    assert idmatte.PathPattern("a/#.exr").at(12) == "a/12.exr"
    assert idmatte.PathPattern("shot.%04d.exr").at(7) == "shot.0007.exr"
    assert idmatte.PathPattern("shot.%d.exr").at(7) == "shot.7.exr"
    assert idmatte.PathPattern("still.exr").at(7) == "still.exr"
    frames = lambda f: idmatte.sequence_frames("shot.####.exr", f)  # noqa: E731
    assert frames("1-5") == [1, 2, 3, 4, 5]
    assert frames("1-10x3, 20") == [1, 4, 7, 10, 20]
    assert frames(range(3)) == [0, 1, 2]
    assert frames([np.int64(4)]) == [4]
    with pytest.raises(idmatte.Error, match="'1-'"):
        frames("1-")
    with pytest.raises(idmatte.UsageError, match="ends before it starts"):
        frames("5-1")
    with pytest.raises(TypeError):
        frames(5.5)
    with pytest.raises(TypeError):
        frames([1.5])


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
    L = idmatte.open(idmatte.PathPattern(render_sequence).at(5)).layer("CryptoObject")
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


# ----------------------------------------------------------------------------------------------
# What the CLI's batch does: frames on disk, --no-clobber, several mattes from one read

def truth_matte(path, names):
    from idmatte_reference import hash_name, matte_of_ids, read_layer_truth

    ids, cov = read_layer_truth(str(path), "CryptoObject")
    return matte_of_ids(ids, cov, {hash_name(n) for n in names})


def test_frames_none_means_the_frames_on_disk(render_sequence, tmp_path):
    report = jobs.extract_sequence(render_sequence, None, "CryptoObject", "bunny1:body",
                                   str(tmp_path / "m.####.exr"))
    assert [r.frame for r in report] == [1, 2, 4, 5]  # 3 is not on disk, 4 is cut short
    assert [r.frame for r in report.written] == [1, 2, 5]
    empty = str(tmp_path / "none.####.exr")
    with pytest.raises(idmatte.UsageError, match=r"none\.####\.exr: no files match"):
        jobs.extract_sequence(empty, None, "CryptoObject", "a", str(tmp_path / "o.####.exr"))


def test_skip_existing_leaves_outputs_alone(render_sequence, tmp_path):
    out = tmp_path / "m.####.exr"
    (tmp_path / "m.0002.exr").write_bytes(b"kept")
    report = jobs.extract_sequence(render_sequence, "1,2,5", "CryptoObject", "bunny1:body",
                                   str(out), skip_existing=True)
    assert [(r.frame, r.status) for r in report] == [(1, "written"), (2, "skipped"),
                                                     (5, "written")]
    assert report.ok and report.skipped[0].frame == 2 and "1 skipped" in report.summary()
    assert (tmp_path / "m.0002.exr").read_bytes() == b"kept"
    # Without it the file is replaced.
    again = jobs.extract_sequence(render_sequence, "2", "CryptoObject", "bunny1:body", str(out))
    assert again.written and (tmp_path / "m.0002.exr").read_bytes() != b"kept"


def test_several_mattes_from_one_read(render_sequence, tmp_path):
    sel = idmatte.open(render_sequence.replace("####", "0001")).layer("CryptoObject").select(
        "bunny1:*")
    outputs = {str(tmp_path / "bunny.####.exr"): sel,            # a Selection: its entries
               str(tmp_path / "ground.####.exr"): ["set:ground"],
               str(tmp_path / "both.####.exr"): 'bunny1:body, "set:ground"'}
    report = jobs.extract_sequence(render_sequence, "1,2,3", "CryptoObject", outputs)
    assert [(r.frame, os.path.basename(r.output)) for r in report] == [
        (f, name) for f in (1, 2, 3)
        for name in (f"bunny.{f:04d}.exr", f"ground.{f:04d}.exr", f"both.{f:04d}.exr")]
    assert [r.status for r in report if r.frame == 3] == ["failed"] * 3
    names = {"bunny": ["bunny1:body"], "ground": ["set:ground"],
             "both": ["bunny1:body", "set:ground"]}
    for r in report.written:
        pixels, spec = read_exr(r.output)
        want = truth_matte(r.input, names[os.path.basename(r.output).split(".")[0]])
        np.testing.assert_allclose(pixels, want, rtol=0, atol=1e-6)
    assert read_exr(tmp_path / "bunny.0001.exr")[1].get_string_attribute(
        "idmatte/matte_list") == "bunny1:*"
    with pytest.raises(TypeError, match="not both"):
        jobs.extract_sequence(render_sequence, "1", "CryptoObject", outputs, "x.####.exr")
    with pytest.raises(TypeError, match="out_pattern is missing"):
        jobs.extract_sequence(render_sequence, "1", "CryptoObject", "a")
    with pytest.raises(idmatte.UsageError, match="is the input pattern"):
        jobs.extract_sequence(render_sequence, "1", "CryptoObject", {render_sequence: "a"})


class ElsewhereClient:
    """A stand-in for dask.distributed.Client whose 'workers' run in another folder."""

    def __init__(self, folder):
        self.folder, self.calls = folder, []

    def map(self, fn, *iterables, pure=True):
        self.calls.append(iterables)
        here = os.getcwd()
        os.chdir(self.folder)
        try:
            results = [fn(*args) for args in zip(*iterables)]
        finally:
            os.chdir(here)

        class Done:
            def __init__(self, value):
                self.value = value

            def result(self):
                return self.value

        return [Done(r) for r in results]


def test_paths_are_absolute_before_they_reach_workers(render_sequence, tmp_path, monkeypatch):
    folder, name = os.path.split(render_sequence)
    monkeypatch.chdir(folder)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    client = ElsewhereClient(elsewhere)
    report = jobs.extract_sequence(name, "1,2", "CryptoObject", "bunny1:body",
                                   os.path.relpath(tmp_path / "m.####.exr"), client=client)
    assert report.ok, report.summary()
    (frames, inputs, outputs, _), = client.calls
    assert all(os.path.isabs(p) for p in inputs)
    assert all(os.path.isabs(o) for outs in outputs for o, _ in outs)
    assert sorted(os.listdir(tmp_path)) == ["elsewhere", "m.0001.exr", "m.0002.exr"]
