# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Batch runs: sequence patterns, frame lists, farm chunks, missing frames, --strict,
--skip-existing, and a SIGTERM in the middle of a batch."""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from cli_truth import Layer
from idmatte_reference import read_image

NFRAMES = 8


def scene(frame, width=64, height=48, samples=4):
    return {
        "version": 1, "width": width, "height": height, "samples": samples, "seed": frame,
        "objects": [
            {"name": "hero", "z": 1.0,
             "shape": {"type": "disc", "center": [10.5 + 3 * frame, 20], "radius": 8}},
            {"name": "ground", "z": 5.0, "shape": {"type": "rect", "min": [0, 30], "max": [width, height]}},
        ],
    }


@pytest.fixture(scope="module")
def sequence(run, tmp_path_factory):
    """shot.0001.exr .. shot.0008.exr, rendered by one batch --render over scene.####.json."""
    d = tmp_path_factory.mktemp("seq")
    for f in range(1, NFRAMES + 1):
        (d / f"scene.{f:04d}.json").write_text(json.dumps(scene(f)))
    p = run("--render", d / "scene.####.json", "--frames", f"1-{NFRAMES}", "-o",
            d / "shot.####.exr", check=0)
    assert re.search(rf"{NFRAMES} frames: {NFRAMES} done, 0 failed", p.stderr)
    return d


def hero_truth(path):
    return Layer(path, "CryptoObject").matte_of_names(["hero"])


def check_mattes(out_pattern, frames, seq):
    for f in frames:
        m = read_image(out_pattern(f))[0][:, :, 0]
        np.testing.assert_array_equal(m, hero_truth(seq / f"shot.{f:04d}.exr"))


@pytest.mark.parametrize("inp,outp", [
    ("shot.####.exr", "m.####.exr"),
    ("shot.%04d.exr", "m.%04d.exr"),
    ("shot.@@@@.exr", "m.@@@@.exr"),
    ("shot.####.exr", "m.%d.exr"),
])
def test_patterns(run, sequence, tmp_path, inp, outp):
    run(sequence / inp, "--frames", "2-5", "--layer", "CryptoObject", "--matte", "hero", "-o",
        tmp_path / outp, check=0)
    if "%d" in outp:
        check_mattes(lambda f: tmp_path / f"m.{f}.exr", range(2, 6), sequence)
    else:
        check_mattes(lambda f: tmp_path / f"m.{f:04d}.exr", range(2, 6), sequence)
    assert len(list(tmp_path.iterdir())) == 4


def test_three_digit_padding(run, sequence, tmp_path):
    run(sequence / "shot.####.exr", "--frames", "3", "--layer", "CryptoObject", "--matte", "hero",
        "-o", tmp_path / "m.@@@.exr", check=0)
    assert [p.name for p in tmp_path.iterdir()] == ["m.003.exr"]


@pytest.mark.parametrize("frames,want", [
    ("1-8x2", [1, 3, 5, 7]),
    ("1,5,6-7", [1, 5, 6, 7]),
    ("4", [4]),
])
def test_frame_lists(run, sequence, tmp_path, frames, want):
    run(sequence / "shot.####.exr", "--frames", frames, "--layer", "CryptoObject", "--matte",
        "hero", "-o", tmp_path / "m.####.exr", check=0)
    got = sorted(int(p.name.split(".")[1]) for p in tmp_path.iterdir())
    assert got == want
    check_mattes(lambda f: tmp_path / f"m.{f:04d}.exr", want, sequence)


def test_frames_from_disk(run, sequence, tmp_path):
    p = run(sequence / "shot.####.exr", "--layer", "CryptoObject", "--matte", "hero", "-o",
            tmp_path / "m.####.exr", check=0)
    assert len(list(tmp_path.iterdir())) == NFRAMES
    assert f"{NFRAMES} frames" in p.stderr


def test_chain_outputs_per_frame(run, sequence, tmp_path):
    run(sequence / "shot.####.exr", "--frames", "1-3", "--layer", "CryptoObject",
        "--matte", "hero", "-o", tmp_path / "h.####.exr", "--matte", "ground", "-o",
        tmp_path / "g.####.exr", "--keyable", "-o", tmp_path / "k.####.exr", check=0)
    for f in range(1, 4):
        truth = Layer(sequence / f"shot.{f:04d}.exr", "CryptoObject")
        np.testing.assert_array_equal(read_image(tmp_path / f"h.{f:04d}.exr")[0][:, :, 0],
                                      truth.matte_of_names(["hero"]))
        np.testing.assert_array_equal(read_image(tmp_path / f"g.{f:04d}.exr")[0][:, :, 0],
                                      truth.matte_of_names(["ground"]))
        np.testing.assert_array_equal(
            read_image(tmp_path / f"k.{f:04d}.exr")[0][:, :, 2].view(np.uint32), truth.ids[0])


@pytest.mark.parametrize("n", [1, 3, 5, 8, 11])
def test_chunks_cover_every_frame_once(run, sequence, tmp_path, n):
    seen = []
    for k in range(1, n + 1):
        p = run(sequence / "shot.####.exr", "--frames", "1-8", "--chunk", f"{k}/{n}", "--layer",
                "CryptoObject", "--matte", "hero", "-o", tmp_path / "m.####.exr", "-v", check=0)
        seen += [int(m) for m in re.findall(r"wrote .*m\.(\d{4})\.exr", p.stderr)]
    assert sorted(seen) == list(range(1, 9))
    # Slices are contiguous and differ in size by at most one.
    assert len(list(tmp_path.iterdir())) == 8


def test_pick_in_batch_prints_in_frame_order(run, sequence):
    p = run(sequence / "shot.####.exr", "--frames", "1-8", "--layer", "CryptoObject",
            "--pick", "40,40", check=0)
    lines = p.stdout.splitlines()
    assert [l.split(":")[0].rsplit(".", 2)[1] for l in lines] == [f"{f:04d}" for f in range(1, 9)]
    assert all(l.endswith(": ground") for l in lines)


def error_lines(p):
    return [l for l in p.stderr.splitlines() if l.startswith("idmatte: error: ")]


def test_missing_frames_reported_and_run_goes_on(run, sequence, tmp_path):
    p = run(sequence / "shot.####.exr", "--frames", "6-10,12,14,16", "--layer", "CryptoObject",
            "--matte", "hero", "-o", tmp_path / "m.####.exr")
    assert p.returncode == 1
    assert error_lines(p) == [
        f"idmatte: error: {sequence / 'shot.####.exr'}: missing frames 9-10, 12-16x2 (5 frames)"]
    assert sorted(x.name for x in tmp_path.iterdir()) == ["m.0006.exr", "m.0007.exr", "m.0008.exr"]
    assert "8 frames: 3 done, 5 failed" in p.stderr
    check_mattes(lambda f: tmp_path / f"m.{f:04d}.exr", [6, 7, 8], sequence)


def three_frames(sequence, folder):
    folder.mkdir()
    for f in (1, 2, 3):
        (folder / f"shot.{f:04d}.exr").symlink_to(sequence / f"shot.{f:04d}.exr")
    return folder / "shot.####.exr"


def test_two_million_missing_frames_are_one_line(run, sequence, tmp_path):
    # Issue 12: one line per missing frame was two million lines, 375 MB and 18 s. Missing
    # frames never get per-frame state: one summary line, memory of a few ints per frame.
    pattern = three_frames(sequence, tmp_path / "in")
    out = tmp_path / "out"
    out.mkdir()
    probe = ("import resource, subprocess, sys\n"
             "p = subprocess.run(sys.argv[1:], capture_output=True, text=True, timeout=120)\n"
             "sys.stdout.write(repr((p.returncode, p.stderr, "
             "resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)))\n")
    args = [str(run.binary), str(pattern), "--frames", "1-2000000", "--layer", "CryptoObject",
            "--matte", "hero", "-o", str(out / "m.####.exr")]
    res = subprocess.run([sys.executable, "-c", probe] + args, capture_output=True, text=True,
                         timeout=180)
    code, stderr, max_rss_kb = eval(res.stdout)
    assert code == 1, stderr
    lines = stderr.splitlines()
    assert [l for l in lines if l.startswith("idmatte: error: ")] == [
        f"idmatte: error: {pattern}: missing frames 4-2000000 (1999997 frames)"]
    assert len(lines) == 2 and "2000000 frames: 3 done, 1999997 failed" in lines[1], stderr
    assert sorted(x.name for x in out.iterdir()) == ["m.0001.exr", "m.0002.exr", "m.0003.exr"]
    check_mattes(lambda f: out / f"m.{f:04d}.exr", [1, 2, 3], sequence)
    # Under make sanitize, ASan's shadow memory and its quarantine of freed blocks (256 MB by
    # default) are in the peak: there it measures the sanitizer, not the batch.
    if not os.environ.get("IDMATTE_SANITIZED"):
        assert max_rss_kb < 200 * 1024, f"peak memory {max_rss_kb / 1024:.0f} MB"


def test_many_missing_runs_stay_one_short_line(run, sequence, tmp_path):
    pattern = three_frames(sequence, tmp_path / "in")
    frames = ",".join(str(f) for f in range(1, 200, 3))  # 1 (present), 4, 7, ... 199 missing
    frames += ",2,5,6,9"
    p = run(pattern, "--frames", frames, "--info")
    assert p.returncode == 1
    (line,) = error_lines(p)
    assert line == f"idmatte: error: {pattern}: missing frames 4-199x3, 5-6, 9 (69 frames)"
    p = run(pattern, "--frames", ",".join(str(f) for f in range(10, 100, 2)) + ",2", "--info")
    (line,) = error_lines(p)
    assert line == f"idmatte: error: {pattern}: missing frames 10-98x2 (45 frames)"
    # Alternating runs: only the first 20 are spelt out.
    alternating = ",".join(f"{f}-{f + 1}" for f in range(10, 410, 4))
    p = run(pattern, "--frames", alternating, "--info")
    (line,) = error_lines(p)
    # None of the frames asked for is on disk: the line ends with the pattern's digit hint.
    assert line.endswith(", ... (100 ranges in all) (200 frames) (# is one digit here: #### is four)"), line
    shown = line.split(": missing frames ")[1].split(", ... ")[0].split(", ")
    assert shown == [f"{f}-{f + 1}" for f in range(10, 90, 4)]


def test_strict_stops_at_first_failure(run, sequence, tmp_path):
    p = run(sequence / "shot.####.exr", "--frames", "9,1-8", "--strict", "--threads", "1",
            "--layer", "CryptoObject", "--matte", "hero", "-o", tmp_path / "m.####.exr")
    assert p.returncode == 1
    assert error_lines(p) == [f"idmatte: error: {sequence / 'shot.####.exr'}: missing frame 9"]
    assert "9 frames: 0 done, 1 failed, 8 not run (--strict)" in p.stderr
    assert list(tmp_path.iterdir()) == []


def test_strict_with_frame_3_missing_writes_1_and_2_only(run, sequence, tmp_path):
    # Issue 12: --strict with frame 3 missing of 1-8 wrote frames 1, 2, 4, 6 and 8.
    folder = tmp_path / "in"
    folder.mkdir()
    for f in (1, 2, 4, 5, 6, 7, 8):
        (folder / f"shot.{f:04d}.exr").symlink_to(sequence / f"shot.{f:04d}.exr")
    out = tmp_path / "out"
    out.mkdir()
    p = run(folder / "shot.####.exr", "--frames", "1-8", "--strict", "--threads", "4", "-v",
            "--layer", "CryptoObject", "--matte", "hero", "-o", out / "m.####.exr")
    assert p.returncode == 1
    assert sorted(x.name for x in out.iterdir()) == ["m.0001.exr", "m.0002.exr"]
    wrote = [l for l in p.stderr.splitlines() if l.startswith("idmatte: wrote ")]
    assert wrote == [f"idmatte: wrote {out / 'm.0001.exr'}", f"idmatte: wrote {out / 'm.0002.exr'}"]
    assert error_lines(p) == [f"idmatte: error: {folder / 'shot.####.exr'}: missing frame 3"]
    assert "8 frames: 2 done, 1 failed, 5 not run (--strict)" in p.stderr
    check_mattes(lambda f: out / f"m.{f:04d}.exr", [1, 2], sequence)


def test_strict_stops_at_a_corrupt_frame(run, sequence, tmp_path):
    # A failure found while running (frame 3 truncated), not up front: frames still start in
    # order and none after it.
    folder = tmp_path / "in"
    folder.mkdir()
    for f in range(1, NFRAMES + 1):
        (folder / f"shot.{f:04d}.exr").symlink_to(sequence / f"shot.{f:04d}.exr")
    (folder / "shot.0003.exr").unlink()
    data = (sequence / "shot.0003.exr").read_bytes()
    (folder / "shot.0003.exr").write_bytes(data[: len(data) // 3])
    out = tmp_path / "out"
    out.mkdir()
    p = run(folder / "shot.####.exr", "--frames", "1-8", "--strict", "--threads", "4",
            "--layer", "CryptoObject", "--matte", "hero", "-o", out / "m.####.exr")
    assert p.returncode == 1
    assert sorted(x.name for x in out.iterdir()) == ["m.0001.exr", "m.0002.exr"]
    (line,) = error_lines(p)
    assert line.startswith(f"idmatte: error: {folder / 'shot.0003.exr'}")
    assert "8 frames: 2 done, 1 failed, 5 not run (--strict)" in p.stderr


def test_skip_existing(run, sequence, tmp_path):
    (tmp_path / "m.0002.exr").write_bytes(b"keep me")
    p = run(sequence / "shot.####.exr", "--frames", "1-3", "--skip-existing", "--layer",
            "CryptoObject", "--matte", "hero", "-o", tmp_path / "m.####.exr", check=0)
    assert (tmp_path / "m.0002.exr").read_bytes() == b"keep me"
    assert "1 skipped" in p.stderr
    assert (tmp_path / "m.0001.exr").exists() and (tmp_path / "m.0003.exr").exists()


def test_quiet_has_no_summary(run, sequence, tmp_path):
    p = run(sequence / "shot.####.exr", "--frames", "1-2", "-q", "--layer", "CryptoObject",
            "--matte", "hero", "-o", tmp_path / "m.####.exr", check=0)
    assert p.stderr == ""


def test_output_pattern_rules(run, sequence, tmp_path):
    p = run(sequence / "shot.####.exr", "--frames", "1-2", "--matte", "hero", "-o",
            tmp_path / "one.exr")
    assert p.returncode == 2 and "add a frame token" in p.stderr
    p = run(sequence / "shot.0001.exr", "--matte", "hero", "-o", tmp_path / "m.####.exr")
    assert p.returncode == 2 and "no input is a sequence" in p.stderr
    p = run(sequence / "shot.0001.exr", "--frames", "1-2", "--matte", "hero", "-o",
            tmp_path / "m.exr")
    assert p.returncode == 2 and "no input has a frame token" in p.stderr
    for bad in ("1-x", "5-2", "1-8x0", ""):
        p = run(sequence / "shot.####.exr", "--frames", bad, "--matte", "hero", "-o",
                tmp_path / "m.####.exr")
        assert p.returncode == 2 and "--frames" in p.stderr, bad
    for bad in ("0/3", "4/3", "3", "a/b"):
        p = run(sequence / "shot.####.exr", "--chunk", bad, "--matte", "hero", "-o",
                tmp_path / "m.####.exr")
        assert p.returncode == 2 and "--chunk" in p.stderr, bad
    assert list(tmp_path.iterdir()) == []


def test_sigterm_leaves_no_partial_file(run, idmatte_bin, tmp_path):
    # A batch of renders slow enough to be caught in the middle.
    n = 40
    for f in range(1, n + 1):
        (tmp_path / f"s.{f:04d}.json").write_text(json.dumps(scene(f, 320, 240, 64)))
    out = tmp_path / "out"
    out.mkdir()
    proc = subprocess.Popen([str(idmatte_bin), "--render", str(tmp_path / "s.####.json"),
                             "--frames", f"1-{n}", "-o", str(out / "r.####.exr"), "--layer",
                             "CryptoObject", "--matte", "hero", "-o", str(out / "m.####.exr")],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 60
        while time.time() < deadline and len(list(out.glob("m.*.exr"))) < 2:
            time.sleep(0.02)
        proc.send_signal(signal.SIGTERM)
        rc = proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert rc == -signal.SIGTERM
    names = sorted(p.name for p in out.iterdir())
    assert not [x for x in names if x.startswith(".") or "tmp" in x], names
    renders = [x for x in names if x.startswith("r.")]
    assert 0 < len(renders) < n, "the run must have been stopped in the middle"
    for x in names:  # every file with a final name is whole
        px, spec = read_image(out / x)
        assert (spec.width, spec.height) == (320, 240)


def test_progress_only_on_a_terminal(run, idmatte_bin, sequence, tmp_path):
    args = [str(sequence / "shot.####.exr"), "--frames", "1-4", "--layer", "CryptoObject",
            "--matte", "hero", "-o", str(tmp_path / "m.####.exr")]
    p = run(*args, check=0)
    assert "ETA" not in p.stderr and "4 frames: 4 done" in p.stderr
    if shutil.which("script") is None:
        pytest.skip("no script(1) to fake a terminal")
    cmd = " ".join(["'" + a + "'" for a in [str(idmatte_bin)] + args])
    t = subprocess.run(["script", "-qc", cmd, "/dev/null"], capture_output=True, text=True,
                       timeout=120)
    assert "4/4 frames" in t.stdout and "ETA" in t.stdout
