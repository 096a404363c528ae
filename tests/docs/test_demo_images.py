# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The pictures the README shows (docs/images/*.png) are what `make demo` renders now: the
demo script runs into a fresh folder and every picture's decoded pixels must equal the
committed one's (the sampler is deterministic, so any difference is a change of behaviour:
re-run `make demo` and commit the new pictures with the change that explains them)."""

import os
import pathlib
import subprocess

import numpy as np
import OpenImageIO as oiio
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = pathlib.Path(os.environ.get("IDMATTE_BUILD", ROOT / "build"))
PICTURES = ("keyable.png", "preview.png", "matte.png", "graded.png", "merged.png")


def pixels(path):
    buf = oiio.ImageBuf(str(path))
    assert not buf.has_error, f"{path}: {buf.geterror()}"
    return buf.get_pixels(oiio.UINT16), buf.spec()


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    proc = subprocess.run(["bash", str(ROOT / "examples" / "demo.sh"), str(BUILD), str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return out


@pytest.mark.parametrize("name", PICTURES)
def test_readme_picture_is_what_the_demo_renders(demo, name):
    committed, spec = pixels(ROOT / "docs" / "images" / name)
    rendered, rspec = pixels(demo / name)
    assert (rspec.width, rspec.height, rspec.nchannels) == (spec.width, spec.height, spec.nchannels)
    assert np.array_equal(committed, rendered), f"docs/images/{name} differs from the demo's"


def test_readme_shows_every_picture():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    for name in PICTURES:
        assert f"docs/images/{name}" in text, name


def test_graded_bunny_is_warmer_and_nothing_else_changed(demo):
    # graded.png differs from the same graph with an identity grade only inside bunny2's
    # matte, where it is warmer.
    graded, _ = pixels(demo / "graded.png")
    plain_out = demo / "plain.png"
    subprocess.run([str(BUILD / "bin" / "idmatte"), str(demo / "render.exr"), "--layer",
                    "CryptoObject", "--matte", "bunny2:*", "-o", str(demo / "bunny2.exr")],
                   check=True, capture_output=True)
    m = oiio.ImageBuf(str(demo / "bunny2.exr")).get_pixels(oiio.FLOAT)[:, :, 0]
    subprocess.run([str(BUILD / "bin" / "idmatte"), "--graph", str(ROOT / "examples" / "comp.json"),
                    "--set", f"src.file={demo / 'render.exr'}",
                    "--set", 'grade.transform={"type": "cdl"}', "-o", str(plain_out)],
                   check=True, capture_output=True)
    plain, _ = pixels(plain_out)
    outside = m == 0
    assert np.array_equal(graded[outside], plain[outside])
    inside = m > 0.99
    assert inside.sum() > 100
    g, p = graded[inside].astype(float), plain[inside].astype(float)
    assert (g[:, 0] - g[:, 2]).mean() > (p[:, 0] - p[:, 2]).mean() + 1000  # redder, less blue
