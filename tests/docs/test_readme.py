# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Every example in README.md runs as written, so the docs never rot.

Blocks are marked in the README with `<!-- example: KIND [file] -->` before the fence:
cli and batch blocks run in bash (with build/bin on PATH), python blocks in /usr/bin/python3
(with build/python on PYTHONPATH), and a cpp block must equal the example file that ctest
builds and runs. Each runs in a fresh folder holding a link to examples/.
"""
import os
import pathlib
import re
import subprocess
import sys

import numpy as np
import OpenImageIO as oiio
import pytest

import idmatte_paths

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = pathlib.Path(os.environ.get("IDMATTE_BUILD", ROOT / "build"))
README = (ROOT / "README.md").read_text(encoding="utf-8")
BLOCK = re.compile(r"<!-- example: (\w+)\s*([^ >]*)\s*-->\s*```\w*\n(.*?)```", re.S)


def examples(kind):
    return [(arg, code) for k, arg, code in BLOCK.findall(README) if k == kind]


def run_here(tmp_path, argv, code=None):
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    env = dict(os.environ)
    env["PATH"] = f"{BUILD / 'bin'}:{env['PATH']}"
    env["PYTHONPATH"] = str(BUILD / "python")
    proc = subprocess.run(argv, input=code, cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, f"example failed:\n{code}\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr}"
    return proc.stdout


def test_readme_has_every_kind_of_example():
    for kind in ("cli", "batch", "python", "cpp", "host"):
        assert examples(kind), f"README.md has no '{kind}' example"


def test_cli_example_runs_and_its_outputs_are_what_it_says(tmp_path):
    (_, code), = examples("cli")
    out = run_here(tmp_path, ["bash", "-euo", "pipefail"], code)
    # the comment says the pick at (120, 180) prints bunny1:body
    assert "bunny1:body" in out.splitlines()
    for name in ("render.exr", "matte.exr", "bunny2.exr", "not_bunny2.exr", "keyable.exr",
                 "preview.png", "materials.exr", "bunny1_rgba.exr", "info.json",
                 "from_names.exr"):
        assert (tmp_path / name).is_file(), name
    # names.txt holds the list of matte.exr, one entry per line, with a comment and a blank line
    named = oiio.ImageBuf(str(tmp_path / "from_names.exr")).get_pixels(oiio.FLOAT)
    assert np.array_equal(named, oiio.ImageBuf(str(tmp_path / "matte.exr")).get_pixels(oiio.FLOAT))
    # --invert after bunny2 is its complement
    a = oiio.ImageBuf(str(tmp_path / "bunny2.exr")).get_pixels(oiio.FLOAT)
    b = oiio.ImageBuf(str(tmp_path / "not_bunny2.exr")).get_pixels(oiio.FLOAT)
    assert np.allclose(a + b, 1.0, atol=1e-6)
    assert a.max() > 0.99
    # the raw id in hex is bunny2's id: the same matte as the name
    h = oiio.ImageBuf(str(tmp_path / "bunny2_by_id.exr")).get_pixels(oiio.FLOAT)
    assert np.array_equal(a, h)


def test_batch_example_runs_and_writes_every_frame(tmp_path):
    (_, code), = examples("batch")
    run_here(tmp_path, ["bash", "-euo", "pipefail"], code)
    for f in range(1, 7):
        assert (tmp_path / f"bunny1.{f:04d}.exr").is_file()
        assert (tmp_path / f"flower.{f:04d}.exr").is_file()
    assert not [p for p in tmp_path.iterdir() if ".tmp" in p.name], "temporary files left"


def test_python_example_runs(tmp_path):
    (_, code), = examples("python")
    out = run_here(tmp_path, ["/usr/bin/python3", "-"], code)
    assert "['CryptoAsset', 'CryptoMaterial', 'CryptoObject']" in out
    assert "bunny1:body" in out


def test_author_example_runs_and_prints_what_it_says(tmp_path):
    (_, code), = examples("author")
    out = run_here(tmp_path, ["/usr/bin/python3", "-"], code)
    assert out.splitlines() == ["['car', 'wheel'] 0.8", "0.8"]
    for name in ("merged.exr", "both.exr"):
        assert (tmp_path / name).is_file(), name


def test_author_cli_example_runs(tmp_path):
    (_, code), = examples("author_cli")
    run_here(tmp_path, ["bash", "-euo", "pipefail"], code)
    for name in ("merged.exr", "enc.exr", "merged.png", "packed.exr", "graph_merged.exr"):
        assert (tmp_path / name).is_file(), name


def test_python_typo_example_warns_and_strict_raises(tmp_path):
    (_, code), = examples("pytypo")
    out = run_here(tmp_path, ["/usr/bin/python3", "-"], code)
    lines = out.splitlines()
    assert "'bunny1:bdy' is not in the manifest" in lines[0] and "(strict=True)" in lines[0]
    assert "did you mean 'bunny1:body'?" in lines[1]


def test_host_cmake_snippet_is_the_host_example():
    # The README's CMake lines for a host application are the ones examples/host builds with
    # (ctest host_example builds and runs it against an installed prefix).
    blocks = re.findall(r"<!-- example: host (\S+) -->\s*```cmake\n(.*?)```\s*```cmake\n(.*?)```",
                        README, re.S)
    assert len(blocks) == 1
    arg, first, second = blocks[0]
    text = (ROOT / arg).read_text(encoding="utf-8")
    lines = text.splitlines()
    for line in first.splitlines() + [second.split("#")[0].strip()]:
        assert not line or line in lines, f"{arg} has no line {line!r}"


def test_cpp_example_is_the_built_file():
    (arg, code), = examples("cpp")
    assert (ROOT / arg).read_text(encoding="utf-8") == code


def test_cpp_example_extracts_the_named_matte(tmp_path):
    exe = BUILD / "bin" / "example_extract_matte"
    if not exe.exists():
        pytest.fail(f"{exe} is not built (IDMATTE_BUILD_TESTS=ON builds it)")
    src = idmatte_paths.psyop("special_chars.exr")
    out = tmp_path / "m.exr"
    subprocess.run([str(exe), str(src), "special_chars", '"name, with, comma"', str(out)],
                   check=True, timeout=60, capture_output=True)
    m = oiio.ImageBuf(str(out)).get_pixels(oiio.FLOAT)[..., 0]
    # independent decode: coverage of the ranks holding the name's id (from the manifest)
    buf = oiio.ImageBuf(str(src))
    spec = buf.spec()
    raw = buf.get_pixels(oiio.FLOAT)
    names = list(spec.channelnames)
    want = np.zeros(m.shape, np.float32)
    import json
    manifest = json.loads(spec.getattribute("cryptomatte/fbb35e3/manifest"))
    target = np.uint32(int(manifest["name, with, comma"], 16))
    for nn in range(3):
        for idc, covc in (("red", "green"), ("blue", "alpha")):
            ids = raw[..., names.index(f"special_chars{nn:02d}.{idc}")].copy().view(np.uint32)
            cov = raw[..., names.index(f"special_chars{nn:02d}.{covc}")]
            want += np.where(ids == target, cov, 0).astype(np.float32)
    assert np.array_equal(m, want)
    assert want.sum() > 10


def test_nodes_example_runs_and_prints_what_it_says(tmp_path):
    (_, code), = examples("nodes")
    out = run_here(tmp_path, ["/usr/bin/python3", "-"], code).splitlines()
    assert out == ["bunny1:body", "bunny1:body, bunny1:head", "bunny2:*"]
    assert (tmp_path / "comp.json").is_file()


def test_graph_example_runs(tmp_path):
    (_, code), = examples("graph")
    run_here(tmp_path, ["bash", "-euo", "pipefail"], code)
    for name in ("graded.exr", "bunny2_brighter.png", "warm_bunny2.png", "graded.0001.exr",
                 "graded.0002.exr"):
        assert (tmp_path / name).is_file(), name
    # bunny1 is one stop brighter (exposure 1.0 doubles linear light) and nothing else moved.
    src = oiio.ImageBuf(str(tmp_path / "render.exr")).get_pixels(oiio.FLOAT)[:, :, :4]
    out = oiio.ImageBuf(str(tmp_path / "graded.exr")).get_pixels(oiio.FLOAT)
    inside = (src[:, :, 3] == 1) & (np.abs(out[:, :, 0] - 2 * src[:, :, 0]) < 1e-5)
    assert inside[180, 120] and inside.sum() > 1000
    assert np.array_equal(out[40:60, 400:460], src[40:60, 400:460])  # the sky
