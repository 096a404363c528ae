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
