# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""idmatte.jobs.graph_sequence on the local thread pool (the Dask path is in test_dask.py): a
node graph over a sequence, each frame written as the graph evaluates it alone, its matte
equal to the one decoded independently from the raw channels (numpy)."""

import json
import os

import numpy as np
import pytest

import idmatte
from idmatte import jobs, nodes
from test_nodes import truth_matte


def read_exr(path):
    import OpenImageIO as oiio

    buf = oiio.ImageBuf(str(path))
    return idmatte.from_imagebuf(buf), buf.spec()


def comp(pattern):
    src = nodes.CryptoSource(file=pattern, layer="CryptoObject", name="src")
    key = nodes.Keyer(src, name="key", matte_list="bunny1:body")
    grade = nodes.MatteGrade(src, key, name="grade",
                             transform={"type": "cdl", "slope": [1.5, 1.0, 0.5]})
    return nodes.Graph([src, key, grade], output="grade")


def test_each_frame_is_written_as_the_graph_evaluates_it_alone(render_sequence, tmp_path):
    g = comp(render_sequence)
    outputs = {str(tmp_path / "grade.####.exr"): "grade", str(tmp_path / "key.####.exr"): "key"}
    seen = []
    report = jobs.graph_sequence(g, "1-5", outputs, progress=seen.append)
    assert isinstance(report, jobs.SequenceReport)
    assert [(r.frame, os.path.basename(r.output)) for r in report] == [
        (f, f"{n}.{f:04d}.exr") for f in range(1, 6) for n in ("grade", "key")]
    assert sorted((r.frame, r.output) for r in seen) == sorted((r.frame, r.output) for r in report)
    assert sorted({r.frame for r in report.written}) == [1, 2, 5]
    by_frame = {r.frame: r for r in report}
    assert "shot.0003.exr" in by_frame[3].message and by_frame[3].status == "failed"
    assert "shot.0004.exr" in by_frame[4].message and by_frame[4].status == "failed"
    assert by_frame[1].input == idmatte.PathPattern(render_sequence).at(1)
    # Exactly the written frames exist: no partial file, no temporary left behind.
    assert sorted(os.listdir(tmp_path)) == sorted(
        f"{n}.{f:04d}.exr" for f in (1, 2, 5) for n in ("grade", "key"))
    for r in report.written:
        pixels, spec = read_exr(r.output)
        name = os.path.basename(r.output).split(".")[0]
        nodes.clear_cache()  # the frame evaluated alone, in a context of its own
        np.testing.assert_array_equal(pixels, g.evaluate(nodes.Context(frame=r.frame), name))
        if name == "key":
            np.testing.assert_allclose(pixels[..., 3], truth_matte(r.input, ["bunny1:body"]),
                                       atol=1e-6)
        provenance = json.loads(spec.get_string_attribute("idmatte/graph"))
        assert provenance["sources"] == [r.input]
    # The frames differ (the bunny moves): each frame read its own file.
    a, _ = read_exr(tmp_path / "key.0001.exr")
    b, _ = read_exr(tmp_path / "key.0002.exr")
    assert not np.array_equal(a, b)


def test_a_graph_file_skip_existing_and_one_worker(render_sequence, tmp_path):
    # A graph file naming its sequence relative to its own folder, run from elsewhere.
    graph_path = tmp_path / "comp.json"
    graph = comp(os.path.relpath(render_sequence, tmp_path)).to_dict()
    graph_path.write_text(json.dumps(graph))
    out = tmp_path / "out"
    out.mkdir()
    kept = out / "m.0002.exr"
    kept.write_bytes(b"not an image")
    report = jobs.graph_sequence(str(graph_path), [5, 2, 1], str(out / "m.####.exr"),
                                 max_workers=1, skip_existing=True)
    assert [(r.frame, r.status) for r in report] == [(5, "written"), (2, "skipped"),
                                                     (1, "written")]
    assert kept.read_bytes() == b"not an image"
    g = comp(render_sequence)
    for frame in (1, 5):
        pixels, _ = read_exr(out / f"m.{frame:04d}.exr")
        np.testing.assert_array_equal(pixels, g.evaluate(nodes.Context(frame=frame)))


def test_bad_usage_raises_before_any_frame_runs(render_sequence, tmp_path):
    g = comp(render_sequence)
    out = str(tmp_path / "m.####.exr")
    with pytest.raises(idmatte.UsageError, match="no node 'nope'"):
        jobs.graph_sequence(g, "1-2", out, node="nope")
    with pytest.raises(idmatte.UsageError, match="every frame would write this one file"):
        jobs.graph_sequence(g, "1-2", str(tmp_path / "m.exr"))
    with pytest.raises(idmatte.UsageError, match="ends before it starts"):
        jobs.graph_sequence(g, "5-1", out)
    still = comp(idmatte.PathPattern(render_sequence).at(1))
    with pytest.raises(idmatte.UsageError, match="reads no sequence"):
        jobs.graph_sequence(still, "1-2", out)
    with pytest.raises(TypeError, match="nodes.Graph or a path"):
        jobs.graph_sequence(5, "1-2", out)
    with pytest.raises(idmatte.UsageError, match="the output pattern is the input pattern"):
        jobs.graph_sequence(g, "1-2", render_sequence)
    assert os.listdir(tmp_path) == []


def test_an_output_the_layout_shows_cannot_be_written_computes_nothing(render_sequence, tmp_path):
    src = nodes.CryptoSource(file=render_sequence, layer="CryptoObject", name="src")
    names = nodes.Decrypt(src, name="names")
    g = nodes.Graph([src, names], output="names")
    nodes.clear_cache()
    with pytest.raises(idmatte.UsageError, match=r"m\.0001\.png: a png file holds at most 4 "
                                                  r"channels \(R, G, B, A\), the image has \d+"):
        jobs.graph_sequence(g, "1-2", str(tmp_path / "m.####.png"))
    assert src.compute_count == names.compute_count == 0
    assert nodes.cache_stats()["entries"] == 0
    assert os.listdir(tmp_path) == []


def test_a_png_frame_is_the_one_the_cli_writes(render_sequence, tmp_path, build_dir):
    # One writer of graph outputs: a script's PNG frames go through the display transform, with
    # the CLI's header, as `idmatte --graph` writes them (Graph.write wrote the linear floats
    # straight into the 8-bit file, without the transform).
    import subprocess

    import OpenImageIO as oiio

    graph_path = tmp_path / "comp.json"
    graph_path.write_text(json.dumps(comp(render_sequence).to_dict()))
    report = jobs.graph_sequence(str(graph_path), [1], str(tmp_path / "py.####.png"))
    assert [r.status for r in report] == ["written"], [r.message for r in report]
    p = subprocess.run([str(build_dir / "bin" / "idmatte"), "--graph", str(graph_path),
                        "--frames", "1", "-o", str(tmp_path / "cli.####.png")],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    py, cli = oiio.ImageBuf(str(tmp_path / "py.0001.png")), oiio.ImageBuf(str(tmp_path / "cli.0001.png"))
    np.testing.assert_array_equal(py.get_pixels(oiio.UINT8), cli.get_pixels(oiio.UINT8))
    assert py.spec().get_string_attribute("Software") == cli.spec().get_string_attribute("Software") != ""
    # ... and that is display colour (sRGB of the unpremultiplied colour), not the linear
    # values clipped: the grade's mid-tones (its blue, 0.5 in linear) are brighter.
    nodes.clear_cache()
    rgba = comp(render_sequence).evaluate(nodes.Context(frame=1))
    shown = py.get_pixels(oiio.FLOAT)
    solid = rgba[..., 3] > 0.9
    linear = rgba[..., :3][solid] / rgba[..., 3:][solid]
    display = shown[..., :3][solid] / np.maximum(shown[..., 3:][solid], 1e-6)
    mid = (linear > 0.05) & (linear < 0.6)
    assert mid.any() and (display[mid] > linear[mid] + 0.05).all()
