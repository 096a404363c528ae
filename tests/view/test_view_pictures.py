# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Every view of the viewer is the picture the command line writes of it: `/api/image` (PNG,
full size) equals the CLI's 8-bit PNG of the same view, pixel for pixel. Both are decoded here by
OpenImageIO; the viewer and the CLI are separate processes sharing only the core."""

import json
import subprocess

import numpy as np
import OpenImageIO as oiio
import pytest
from conftest import BUILD, decode_png

LIST = "bunny1:body"
GRADE = {"exposure": 1.0, "saturation": 0.5, "slope": [1.2, 1.0, 0.8],
         "offset": [0.0, 0.0, 0.0], "power": [1.0, 1.0, 1.0]}


@pytest.fixture
def server(start_server, demo_exr):
    return start_server(demo_exr)


def cli_png(tmp_path, name, *args):
    out = tmp_path / f"{name}.png"
    p = subprocess.run([str(BUILD / "bin" / "idmatte"), *map(str, args), "-d", "uint8", "-o",
                        str(out)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    return stored_png(out)


def stored_png(path):
    """The values a PNG stores, read by OpenImageIO without associating its alpha."""
    config = oiio.ImageSpec()
    config.attribute("oiio:UnassociatedAlpha", 1)
    inp = oiio.ImageInput.open(str(path), config)
    assert inp, oiio.geterror()
    spec = inp.spec()
    px = inp.read_image(0, 0, 0, spec.nchannels, "uint8")
    inp.close()
    return np.asarray(px).reshape(spec.height, spec.width, spec.nchannels)


def over_black(rgba):
    """What an RGBA PNG shows over black, as the viewer's RGB beauty does. PNG stores colour
    unassociated (divided by alpha), so where alpha is fractional the file's values went
    through one more rounding than the viewer's: returned as (exact colour, where exact)."""
    alpha = rgba[..., 3:].astype(np.float64) / 255.0
    shown = np.floor(rgba[..., :3] * alpha + 0.5).astype(np.int64)
    exact = np.broadcast_to((rgba[..., 3:] == 255) | (rgba[..., 3:] == 0), shown.shape)
    return shown, exact


def assert_beauty(shown, cli_rgba, view):
    want, exact = over_black(cli_rgba)
    assert shown.shape == want.shape, (view, shown.shape, want.shape)
    diff = np.abs(shown.astype(np.int64) - want)
    assert not diff[exact].any(), f"{view}: {np.count_nonzero(diff[exact])} opaque values differ"
    assert diff.max() <= 1, f"{view}: differs by {diff.max()} where alpha is fractional"
    assert exact.mean() > 0.9  # the comparison is exact almost everywhere


def graph_png(tmp_path, name, demo_exr, nodes, output):
    """The CLI's PNG of a graph's output: the viewer's nodes, wired as the viewer wires them."""
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps({"version": 1, "nodes": nodes, "output": output}))
    return cli_png(tmp_path, name, "--graph", path)


def viewer_graph(demo_exr):
    g = GRADE
    return [
        {"name": "src", "type": "CryptoSource",
         "params": {"file": str(demo_exr), "layer": "CryptoObject"}},
        {"name": "key", "type": "Keyer", "inputs": {"source": "src"},
         "params": {"matte_list": LIST}},
        {"name": "keyable", "type": "Keyable", "inputs": {"source": "src"}},
        {"name": "exposure", "type": "MatteGrade", "inputs": {"image": "src", "matte": "key"},
         "params": {"transform": {"type": "exposure_contrast", "exposure": g["exposure"]}}},
        {"name": "cdl", "type": "MatteGrade", "inputs": {"image": "exposure", "matte": "key"},
         "params": {"transform": {"type": "cdl", "slope": g["slope"], "offset": g["offset"],
                                  "power": g["power"], "sat": g["saturation"]}}},
    ]


def viewer_png(server, view):
    status, _, data = server.request(f"/api/image?view={view}&format=png")
    assert status == 200, data
    return decode_png(data)


def test_every_view_is_the_clis_png(server, demo_exr, tmp_path):
    server.json("/api/list", {"list": LIST})
    server.json("/api/grade", {"grade": GRADE, "before": False})
    layer = ["--layer", "CryptoObject"]
    expected = {
        "matte": cli_png(tmp_path, "matte", demo_exr, *layer, "--matte", LIST),
        "preview": cli_png(tmp_path, "preview", demo_exr, *layer,
                           f"--preview:highlight={LIST}"),
        "keyable": graph_png(tmp_path, "keyable", demo_exr, viewer_graph(demo_exr),
                             "keyable")[..., :3],
    }
    for view, cli in expected.items():
        shown = viewer_png(server, view)
        assert shown.shape == cli.shape, (view, shown.shape, cli.shape)
        assert np.array_equal(shown, cli), (
            f"{view}: {np.count_nonzero(shown != cli)} values differ, at most by "
            f"{np.abs(shown.astype(int) - cli).max()}")
    # The graded beauty has alpha: the CLI's PNG shows it over black.
    assert_beauty(viewer_png(server, "beauty"),
                  graph_png(tmp_path, "beauty", demo_exr, viewer_graph(demo_exr), "cdl"), "beauty")
    # Before the grade: the source, as the CLI writes a CryptoSource's output.
    server.json("/api/grade", {"grade": GRADE, "before": True})
    assert_beauty(viewer_png(server, "beauty"),
                  graph_png(tmp_path, "source", demo_exr, viewer_graph(demo_exr)[:1], "src"),
                  "before")


def test_the_preview_goes_through_the_display_transform(server, demo_exr):
    """The bug: the viewer showed the preview's linear colour (0.21 where the CLI has 0.50)."""
    shown = viewer_png(server, "preview").astype(np.float64) / 255.0
    import idmatte

    linear = idmatte.open(demo_exr).layer("CryptoObject").preview("colors")
    # The shipped config's sRGB display: the sRGB curve of the linear colour.
    srgb = np.where(linear <= 0.0031308, 12.92 * linear,
                    1.055 * np.power(np.clip(linear, 0.0031308, None), 1 / 2.4) - 0.055)
    assert np.abs(shown - np.clip(srgb, 0, 1)).max() <= 1.5 / 255
