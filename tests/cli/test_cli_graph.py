# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""--graph over frame sequences: a CryptoSource file with any frame token of the sequence
grammar (#, @, %04d) makes the run a sequence over the frames on disk, each frame's matte the
truth of that frame's file (decoded here with numpy)."""

import json
import shutil

import numpy as np
import pytest

from cli_truth import Layer
from idmatte_reference import read_image


@pytest.mark.parametrize("token, name", [("####", "shot.{:04d}.exr"), ("@@@@", "shot.{:04d}.exr"),
                                         ("%04d", "shot.{:04d}.exr"), ("%d", "shot.{}.exr")])
def test_graph_sequence_with_any_frame_token(run, render_file, tmp_path, token, name):
    # Frames 1 and 2 on disk: the same render, so each output must hold the same matte.
    for frame in (1, 2):
        shutil.copy(render_file, tmp_path / name.format(frame))
    graph = {"version": 1, "nodes": [
        {"name": "src", "type": "CryptoSource",
         "params": {"file": f"shot.{token}.exr", "layer": "CryptoObject"}},
        {"name": "key", "type": "Keyer", "inputs": {"source": "src"},
         "params": {"matte_list": "bunny1:body", "output": "matte_only"}}],
        "output": "key"}
    (tmp_path / "comp.json").write_text(json.dumps(graph))
    p = run("--graph", tmp_path / "comp.json", "-o", tmp_path / "out.####.exr")
    assert p.returncode == 0, p.stderr
    truth = Layer(render_file, "CryptoObject").matte_of_names(["bunny1:body"])
    for frame in (1, 2):
        pixels, _ = read_image(tmp_path / f"out.{frame:04d}.exr")
        np.testing.assert_allclose(pixels[..., 3], truth, atol=1e-6)


def test_graph_output_records_its_provenance(run, render_file, tmp_path):
    # As a matte records its list, a graph's output records the graph (with --set applied),
    # the files it read and what each list resolved to (names from the file's own manifest).
    shutil.copy(render_file, tmp_path / "render.exr")
    graph = {"version": 1, "nodes": [
        {"name": "src", "type": "CryptoSource",
         "params": {"file": "render.exr", "layer": "CryptoObject"}},
        {"name": "key", "type": "Keyer", "inputs": {"source": "src"},
         "params": {"matte_list": "ground", "output": "matte_only"}}],
        "output": "key"}
    (tmp_path / "comp.json").write_text(json.dumps(graph))
    p = run("--graph", tmp_path / "comp.json", "--set", "key.matte_list=b*, comma*",
            "-o", tmp_path / "out.exr")
    assert p.returncode == 0, p.stderr
    import OpenImageIO as oiio
    spec = oiio.ImageInput.open(str(tmp_path / "out.exr")).spec()
    record = json.loads(spec.get_string_attribute("idmatte/graph"))
    assert record["graph"]["nodes"][1]["params"]["matte_list"] == "b*, comma*"
    assert record["graph"]["output"] == "key"
    assert record["sources"] == [str(tmp_path / "render.exr")]
    manifest = Layer(render_file, "CryptoObject").manifest
    assert record["lists"]["key"]["list"] == "b*, comma*"
    assert sorted(record["lists"]["key"]["names"]) \
        == sorted(n for n in manifest if n.startswith(("b", "comma"))) == ["body", "comma, inside"]


def test_graph_matte_grade_without_matte_is_a_usage_error(run, render_file, tmp_path):
    shutil.copy(render_file, tmp_path / "render.exr")
    graph = {"version": 1, "nodes": [
        {"name": "src", "type": "CryptoSource",
         "params": {"file": "render.exr", "layer": "CryptoObject"}},
        {"name": "grade", "type": "MatteGrade", "inputs": {"image": "src"}}],
        "output": "grade"}
    (tmp_path / "comp.json").write_text(json.dumps(graph))
    p = run("--graph", tmp_path / "comp.json", "-o", tmp_path / "out.exr")
    assert p.returncode == 2 and "node 'grade'" in p.stderr and "'matte' is not connected" \
        in p.stderr, p.stderr
    assert not (tmp_path / "out.exr").exists()
    graph["nodes"][1]["params"] = {"whole_image": True}
    (tmp_path / "comp.json").write_text(json.dumps(graph))
    assert run("--graph", tmp_path / "comp.json", "-o", tmp_path / "out.exr").returncode == 0


def test_export_looks_for_the_3d_side(run, render_file, tmp_path):
    # Each CDL grade as an ASC CDL ColorCorrection named after its node, its list in the
    # description (escaped once: OCIO's writer alone escaped the quotes twice); looks.json
    # names what each list selects (the file's own manifest).
    shutil.copy(render_file, tmp_path / "render.exr")
    graph = {"version": 1, "nodes": [
        {"name": "src", "type": "CryptoSource",
         "params": {"file": "render.exr", "layer": "CryptoObject"}},
        {"name": "key", "type": "Keyer", "inputs": {"source": "src"},
         "params": {"matte_list": 'b*, "comma, inside"'}},
        {"name": "warm", "type": "MatteGrade", "inputs": {"image": "src", "matte": "key"},
         "params": {"transform": {"type": "cdl", "slope": [1.25, 1, 0.75], "sat": 0.5}}},
        {"name": "look", "type": "MatteGrade", "inputs": {"image": "warm", "matte": "key"},
         "params": {"transform": {"type": "look", "name": "warm"}}}],
        "output": "look"}
    (tmp_path / "comp.json").write_text(json.dumps(graph))
    p = run("--graph", tmp_path / "comp.json", "--export-looks", tmp_path / "looks.ccc")
    assert p.returncode == 0, p.stderr
    import xml.etree.ElementTree as ET
    ns = {"cdl": "urn:ASC:CDL:v1.01"}
    root = ET.parse(tmp_path / "looks.ccc").getroot()
    ccs = root.findall("cdl:ColorCorrection", ns)
    assert [c.get("id") for c in ccs] == ["warm"]
    assert ccs[0].find("cdl:Description", ns).text == 'b*, "comma, inside"'
    slope = [float(v) for v in ccs[0].find("cdl:SOPNode/cdl:Slope", ns).text.split()]
    assert slope == [1.25, 1.0, 0.75]
    assert float(ccs[0].find("cdl:SatNode/cdl:Saturation", ns).text) == 0.5
    looks = json.loads((tmp_path / "looks.json").read_text())
    manifest = Layer(render_file, "CryptoObject").manifest
    assert looks["warm"]["list"] == 'b*, "comma, inside"' and looks["warm"]["keyer"] == "key"
    assert sorted(looks["warm"]["names"]) == sorted(
        n for n in manifest if n.startswith("b") or n == "comma, inside") == ["body", "comma, inside"]
    assert looks["look"]["transform"] == {"type": "look", "name": "warm"}
    p = run("--export-looks", tmp_path / "x.ccc")
    assert p.returncode == 2 and "needs --graph" in p.stderr


def test_an_output_the_layout_shows_cannot_be_written_is_refused_before_any_pixel(
        run, tmp_path):
    # A Decrypt's channels (one per manifest name: six here) cannot go into a PNG. The
    # source's header reads but its pixels do not: a run that computed anything would fail on
    # them; planning with the layout refuses the output first (exit 2), naming the path.
    scene = {"version": 1, "width": 64, "height": 32, "samples": 4, "seed": 1, "objects": [
        {"name": f"obj{i}", "z": float(i), "shape": {"type": "rect", "min": [10 * i, 0],
                                                     "max": [10 * i + 8, 32]}}
        for i in range(6)]}
    (tmp_path / "scene.json").write_text(json.dumps(scene))
    run("--render", tmp_path / "scene.json", "-o", tmp_path / "render.exr", check=0)
    data = (tmp_path / "render.exr").read_bytes()
    (tmp_path / "cut.exr").write_bytes(data[: len(data) // 2])
    graph = {"version": 1, "nodes": [
        {"name": "src", "type": "CryptoSource",
         "params": {"file": "cut.exr", "layer": "CryptoObject"}},
        {"name": "names", "type": "Decrypt", "inputs": {"source": "src"}}],
        "output": "names"}
    (tmp_path / "comp.json").write_text(json.dumps(graph))
    p = run("--graph", tmp_path / "comp.json", "-o", tmp_path / "names.png")
    assert p.returncode == 2, p.stderr
    assert "names.png: a png file holds at most 4 channels (R, G, B, A), the image has 6: " \
           "use .exr" in p.stderr
    assert "cannot read pixels" not in p.stderr
    assert not (tmp_path / "names.png").exists()
    # The same graph to an EXR passes planning and fails on the pixels: the source is cut.
    p = run("--graph", tmp_path / "comp.json", "-o", tmp_path / "names.exr")
    assert p.returncode != 0 and "cut.exr" in p.stderr and "cannot read pixels" in p.stderr
    assert not (tmp_path / "names.exr").exists()
