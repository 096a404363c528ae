# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""--graph over sequences: one graph file, loaded once, evaluated per frame in its own context
(frames in parallel), with the batch's missing-frame reports, --strict, --chunk,
--skip-existing and signals. Each output's matte is the truth of its own frame's file (decoded
with numpy)."""

import json
import re
import signal
import subprocess
import time

import numpy as np
import pytest

from cli_truth import Layer
from idmatte_reference import read_image

NFRAMES = 6


def scene(frame, width=64, height=48, samples=4):
    return {
        "version": 1, "width": width, "height": height, "samples": samples, "seed": frame,
        "objects": [
            {"name": "hero", "z": 1.0,
             "shape": {"type": "disc", "center": [10.5 + 5 * frame, 20], "radius": 8}},
            {"name": "ground", "z": 5.0,
             "shape": {"type": "rect", "min": [0, 30], "max": [width, height]}},
        ],
    }


def comp(folder, file="shot.####.exr"):
    graph = {"version": 1, "nodes": [
        {"name": "src", "type": "CryptoSource", "params": {"file": file, "layer": "CryptoObject"}},
        {"name": "key", "type": "Keyer", "inputs": {"source": "src"},
         "params": {"matte_list": "hero", "output": "matte_only"}}],
        "output": "key"}
    path = folder / "comp.json"
    path.write_text(json.dumps(graph))
    return path


@pytest.fixture(scope="module")
def sequence(run, tmp_path_factory):
    d = tmp_path_factory.mktemp("graphseq")
    for f in range(1, NFRAMES + 1):
        (d / f"scene.{f:04d}.json").write_text(json.dumps(scene(f)))
    run("--render", d / "scene.####.json", "--frames", f"1-{NFRAMES}", "-o", d / "shot.####.exr",
        check=0)
    return d


def check(out, frames, seq):
    for f in frames:
        got = read_image(out / f"m.{f:04d}.exr")[0][..., 3]
        truth = Layer(seq / f"shot.{f:04d}.exr", "CryptoObject").matte_of_names(["hero"])
        np.testing.assert_allclose(got, truth, atol=1e-6)


def errors(p):
    return [l for l in p.stderr.splitlines() if l.startswith("idmatte: error")]


def test_every_frame_is_its_own_files_matte(run, sequence, tmp_path):
    p = run("--graph", comp(sequence), "--frames", f"1-{NFRAMES}", "--threads", "2",
            "-o", tmp_path / "m.####.exr")
    assert p.returncode == 0, p.stderr
    assert f"{NFRAMES} frames: {NFRAMES} done, 0 failed" in p.stderr
    check(tmp_path, range(1, NFRAMES + 1), sequence)
    # Provenance names each frame's own file.
    import OpenImageIO as oiio
    spec = oiio.ImageInput.open(str(tmp_path / "m.0003.exr")).spec()
    assert json.loads(spec.get_string_attribute("idmatte/graph"))["sources"] == [
        str(sequence / "shot.0003.exr")]


def test_missing_frames_are_reported_and_the_run_goes_on(run, sequence, tmp_path):
    p = run("--graph", comp(sequence), "--frames", "5-8", "-o", tmp_path / "m.####.exr")
    assert p.returncode == 1
    assert len(errors(p)) == 1 and "missing frames 7-8" in errors(p)[0], p.stderr
    assert sorted(x.name for x in tmp_path.iterdir()) == ["m.0005.exr", "m.0006.exr"]
    assert "4 frames: 2 done, 2 failed" in p.stderr
    check(tmp_path, [5, 6], sequence)


def test_strict_stops_at_the_first_failure(run, sequence, tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    for f in (1, 2, 4, 5, 6):
        (folder / f"shot.{f:04d}.exr").symlink_to(sequence / f"shot.{f:04d}.exr")
    out = tmp_path / "out"
    out.mkdir()
    p = run("--graph", comp(folder), "--frames", "1-6", "--strict", "--threads", "2",
            "-o", out / "m.####.exr")
    assert p.returncode == 1
    assert sorted(x.name for x in out.iterdir()) == ["m.0001.exr", "m.0002.exr"]
    assert "6 frames: 2 done, 1 failed, 3 not run (--strict)" in p.stderr
    check(out, [1, 2], sequence)


@pytest.mark.parametrize("n", [2, 3])
def test_chunks_cover_every_frame_once(run, sequence, tmp_path, n):
    seen = []
    for k in range(1, n + 1):
        out = tmp_path / f"c{k}"
        out.mkdir()
        p = run("--graph", comp(sequence), "--frames", f"1-{NFRAMES}", "--chunk", f"{k}/{n}",
                "-o", out / "m.####.exr", check=0)
        frames = sorted(int(re.search(r"m\.(\d+)\.exr", x.name).group(1)) for x in out.iterdir())
        check(out, frames, sequence)
        seen += frames
    assert sorted(seen) == list(range(1, NFRAMES + 1))


def test_skip_existing(run, sequence, tmp_path):
    (tmp_path / "m.0002.exr").write_bytes(b"keep me")
    p = run("--graph", comp(sequence), "--frames", "1-3", "--skip-existing",
            "-o", tmp_path / "m.####.exr", check=0)
    assert (tmp_path / "m.0002.exr").read_bytes() == b"keep me"
    assert "1 skipped" in p.stderr
    check(tmp_path, [1, 3], sequence)


def test_interrupt_leaves_no_partial_file(run, idmatte_bin, tmp_path):
    n = 30
    for f in range(1, n + 1):
        (tmp_path / f"s.{f:04d}.json").write_text(json.dumps(scene(f, 640, 480, 4)))
    run("--render", tmp_path / "s.####.json", "--frames", f"1-{n}", "-o",
        tmp_path / "shot.####.exr", check=0)
    out = tmp_path / "out"
    out.mkdir()
    proc = subprocess.Popen([str(idmatte_bin), "--graph", str(comp(tmp_path)), "--frames",
                             f"1-{n}", "--threads", "1", "-o:compression=zip:9",
                             str(out / "m.####.exr")],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 60
        while time.time() < deadline and len(list(out.glob("m.*.exr"))) < 2:
            time.sleep(0.01)
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert rc != 0
    names = sorted(p.name for p in out.iterdir())
    assert not [x for x in names if x.startswith(".") or "tmp" in x], names
    assert 0 < len(names) < n, "the run must have been stopped in the middle"
    for x in names:  # every file with a final name is whole
        _, spec = read_image(out / x)
        assert (spec.width, spec.height) == (640, 480)
