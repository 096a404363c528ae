# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Issue 6: the bad-input corpus through the built CLI, and concurrency.

For every case of make_corpus.py, the exact expectation (a matte equal to an independent numpy
decode, or exit 2 with one stderr line naming the file and the problem), and never: a crash or a
sanitizer report, a hang (every process under a timeout), unbounded memory (an address-space
limit, except under ASan which reserves terabytes of shadow memory), an output or temporary file
left behind after a failure, or a change to any input (sha256 and mtime of every corpus file).

The CLI is $IDMATTE_BUILD/bin/idmatte (default: build/ next to this repository's top).
"""
import atexit
import hashlib
import os
import re
import resource
import shutil
import stat
import subprocess
import sys
import tempfile
import threading

import numpy as np
import OpenImageIO as oiio
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import exrgen as g  # noqa: E402
import make_corpus  # noqa: E402
from idmatte_reference import hash_name, matte_of_ids, read_layer_truth  # noqa: E402

ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
BUILD = os.environ.get("IDMATTE_BUILD", os.path.join(ROOT, "build"))
CLI = os.path.join(BUILD, "bin", "idmatte")
TIMEOUT = float(os.environ.get("IDMATTE_TEST_TIMEOUT", "120"))
MEMORY_LIMIT = 4 << 30  # bytes of address space per CLI process

pytestmark = pytest.mark.skipif(not os.access(CLI, os.X_OK), reason="no CLI at %s" % CLI)

# The corpus is built once per session into a temporary folder (2 s, ~3 MB).
CORPUS = tempfile.mkdtemp(prefix="idmatte-corpus-")
atexit.register(shutil.rmtree, CORPUS, True)
CASES = make_corpus.build(CORPUS)


def _sanitized():
    if os.environ.get("IDMATTE_SANITIZED"):
        return True
    try:
        return b"__asan_init" in open(CLI, "rb").read()
    except OSError:
        return False


SANITIZED = _sanitized()


def _limit_memory():
    if not SANITIZED:
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def run_cli(args, cwd=None, timeout=TIMEOUT):
    """Run the CLI; fail on a timeout, a signal, or a sanitizer / terminate report."""
    try:
        p = subprocess.run([CLI] + list(args), cwd=cwd, capture_output=True, timeout=timeout,
                           preexec_fn=_limit_memory)
    except subprocess.TimeoutExpired:
        pytest.fail("timeout after %ss: idmatte %s" % (timeout, " ".join(args)))
    err = p.stderr.decode("utf-8", "replace")
    assert p.returncode >= 0, "killed by signal %d: %s\n%s" % (-p.returncode, args, err)
    for bad in ("AddressSanitizer", "LeakSanitizer", "runtime error:", "terminate called",
                "Segmentation fault", "std::bad_alloc", "Traceback"):
        assert bad not in err, "%s in stderr of %s:\n%s" % (bad, args, err)
    return p.returncode, p.stdout.decode("utf-8", "replace"), err


def snapshot(folder):
    """{relative path: (sha256, mtime_ns)} of every regular file (symlinks as links)."""
    out = {}
    for dirpath, _, files in os.walk(folder):
        for f in files:
            path = os.path.join(dirpath, f)
            if os.path.islink(path):
                out[os.path.relpath(path, folder)] = ("link", os.readlink(path))
                continue
            st = os.lstat(path)
            if not stat.S_ISREG(st.st_mode):  # the FIFO of the sidecar_fifo case
                out[os.path.relpath(path, folder)] = ("special", st.st_mode, st.st_mtime_ns)
                continue
            with open(path, "rb") as fh:
                digest = hashlib.sha256(fh.read()).hexdigest()
            out[os.path.relpath(path, folder)] = (digest, os.stat(path).st_mtime_ns)
    return out


INPUTS_BEFORE = snapshot(CORPUS)


@pytest.fixture
def outdir(tmp_path):
    d = tmp_path / "out"
    d.mkdir()
    return d


@pytest.fixture(autouse=True)
def inputs_untouched():
    yield
    after = snapshot(CORPUS)
    assert after == INPUTS_BEFORE, "the corpus changed: %s" % sorted(
        k for k in set(after) | set(INPUTS_BEFORE) if after.get(k) != INPUTS_BEFORE.get(k))


def truth_matte(path, layer, ids, subimage=0):
    """Sum of coverage over ranks whose id is in `ids`, accumulated in rank order as float32."""
    return matte_of_ids(*read_layer_truth(path, layer, subimage), ids)


def read_matte(path):
    inp = oiio.ImageInput.open(path)
    assert inp is not None, oiio.geterror()
    spec = inp.spec()
    data = inp.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT)
    inp.close()
    return spec, data


def windows(path, subimage=0):
    inp = oiio.ImageInput.open(path)
    inp.seek_subimage(subimage, 0)
    s = inp.spec()
    inp.close()
    return (s.x, s.y, s.width, s.height), (s.full_x, s.full_y, s.full_width, s.full_height)


def check_matte(out, src, layer, ids, subimage=0):
    spec, data = read_matte(out)
    assert list(spec.channelnames) == ["A"], spec.channelnames
    assert spec.channelformat(0) == oiio.FLOAT
    dw, full = windows(src, subimage)
    assert ((spec.x, spec.y, spec.width, spec.height),
            (spec.full_x, spec.full_y, spec.full_width, spec.full_height)) == (dw, full)
    expected = truth_matte(src, layer, ids, subimage)
    got = data[:, :, 0]
    assert got.shape == expected.shape
    bad = np.argwhere(got != expected)
    assert bad.size == 0, "matte differs at %d pixels, first (y, x) %s: got %r expected %r" % (
        len(bad), tuple(bad[0]), got[tuple(bad[0])], expected[tuple(bad[0])])


def by_kind(kind):
    return [pytest.param(c, id=c["name"]) for c in CASES if c["expect"] == kind]


@pytest.mark.parametrize("case", by_kind("ok"))
def test_correct_output(case, outdir):
    src = os.path.join(CORPUS, case["input"])
    out = str(outdir / "matte.exr")
    code, _, err = run_cli([src, "--layer", case["layer"], "--matte", case["list"],
                            case["output_flag"], out] + case["args"],
                           timeout=case["timeout"] or TIMEOUT)
    assert code == 0, "exit %d: %s" % (code, err)
    assert sorted(os.listdir(outdir)) == ["matte.exr"], "left behind: %s" % os.listdir(outdir)
    check_matte(out, src, case["layer"], case["ids"], case["subimage"])


@pytest.mark.parametrize("case", by_kind("error"))
def test_clear_error(case, outdir):
    if case.get("needs_memory_limit") and SANITIZED:
        pytest.skip("needs an address-space limit, which ASan cannot run under")
    src = os.path.join(CORPUS, case["input"])
    out = str(outdir / "out.exr")
    if case["args"]:
        args = [a.format(input=src, output=out) for a in case["args"]]
    else:
        args = [src, "--layer", case["layer"], "--matte", case["list"], "-o", out]
    code, _, err = run_cli(args, timeout=case["timeout"] or TIMEOUT)
    lines = [l for l in err.splitlines() if l.strip()]
    assert code == 2, "exit %d (expected 2): %s" % (code, err)
    assert len(lines) == 1, "expected one stderr line, got %d:\n%s" % (len(lines), err)
    line = lines[0]
    assert os.path.basename(src) in line, "error does not name the file: %s" % line
    for word in case["problem"]:
        assert word.lower() in line.lower(), "error does not say %r: %s" % (word, line)
    assert os.listdir(outdir) == [], "left behind after a failure: %s" % os.listdir(outdir)


@pytest.mark.parametrize("case", by_kind("info"))
def test_info(case):
    src = os.path.join(CORPUS, case["input"])
    code, out, err = run_cli([src, "--info"])
    assert code == case["exit"], "exit %d: %s%s" % (code, out, err)
    for word in case["mentions"]:
        assert word in out + err, "--info does not mention %r:\n%s%s" % (word, out, err)
    code, out, err = run_cli([src, "--info:format=json"])
    assert code == case["exit"]


def test_collision_is_reported():
    src = os.path.join(CORPUS, "manifest_collision.exr")
    code, out, err = run_cli([src, "--info"])
    assert code == 0
    text = (out + err).lower()
    assert "collision" in text or "share" in text, out + err


def test_sidecar_outside_never_read(outdir):
    """A sidecar that escapes the folder is refused, never read: its one name never shows up."""
    for f in ("sidecar_dotdot.exr", "sidecar_absolute.exr", "sidecar_backslash.exr",
              "shot/sidecar_symlink.exr"):
        code, out, err = run_cli([os.path.join(CORPUS, f), "--info:format=json"])
        assert make_corpus.SECRET not in out + err, \
            "%s: --info shows a name read from outside the folder" % f


def test_truncated_info_never_crashes():
    for c in CASES:
        if c["name"].startswith("truncated_"):
            code, _, err = run_cli([os.path.join(CORPUS, c["input"]), "--info"])
            assert code in (0, 2), "%s: exit %d %s" % (c["name"], code, err)


# ---------------------------------------------------------------------------------------------
# Concurrency

def _frames(folder, n, w=64, h=48):
    paths = []
    for i in range(1, n + 1):
        p = os.path.join(folder, "shot.%04d.exr" % i)
        g.write_simple(p, names=make_corpus.NAMES, width=w, height=h, seed=i)
        paths.append(p)
    return paths


def test_batch_threads_agree(tmp_path):
    src = tmp_path / "in"
    src.mkdir()
    frames = _frames(str(src), 12)
    results = {}
    for threads in ("1", "8"):
        out = tmp_path / ("t" + threads)
        out.mkdir()
        code, _, err = run_cli([str(src / "shot.####.exr"), "--frames", "1-12", "--layer",
                                "CryptoObject", "--matte", "bunny, cube", "-o",
                                str(out / "matte.####.exr"), "--threads", threads])
        assert code == 0, err
        assert sorted(os.listdir(out)) == ["matte.%04d.exr" % i for i in range(1, 13)]
        results[threads] = [read_matte(str(out / ("matte.%04d.exr" % i)))[1] for i in range(1, 13)]
    for i, (a, b) in enumerate(zip(results["1"], results["8"])):
        assert np.array_equal(a, b), "frame %d differs between 1 and 8 threads" % (i + 1)
        expected = truth_matte(frames[i], "CryptoObject", {hash_name("bunny"), hash_name("cube")})
        assert np.array_equal(a[:, :, 0], expected)


def test_batch_bad_frame(tmp_path):
    """One unreadable frame: exit 1, the others written, no file for the bad one."""
    src = tmp_path / "in"
    src.mkdir()
    _frames(str(src), 3)
    bad = src / "shot.0002.exr"
    bad.write_bytes(bad.read_bytes()[:300])
    out = tmp_path / "out"
    out.mkdir()
    code, _, err = run_cli([str(src / "shot.####.exr"), "--frames", "1-3", "--layer",
                            "CryptoObject", "--matte", "bunny", "-o", str(out / "m.####.exr")])
    assert code == 1, err
    assert sorted(os.listdir(out)) == ["m.0001.exr", "m.0003.exr"]
    lines = [l for l in err.splitlines() if "shot.0002.exr" in l]
    assert len(lines) == 1, err


def test_two_writers_same_output(tmp_path):
    """Two processes writing one path: the result is one complete output, no temp files."""
    src = str(tmp_path / "big.exr")
    g.write_simple(src, names=make_corpus.NAMES, width=512, height=256, depth=6)
    truths = {lst: truth_matte(src, "CryptoObject", {hash_name(lst)}) for lst in ("bunny", "cube")}
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    out = str(out_dir / "matte.exr")
    for attempt in range(6):
        procs = [subprocess.Popen([CLI, src, "--layer", "CryptoObject", "--matte", lst, "-o", out],
                                  stderr=subprocess.PIPE, preexec_fn=_limit_memory)
                 for lst in ("bunny", "cube")]
        for p in procs:
            _, err = p.communicate(timeout=TIMEOUT)
            assert p.returncode == 0, err.decode()
        assert os.listdir(out_dir) == ["matte.exr"], "left behind: %s" % os.listdir(out_dir)
        got = read_matte(out)[1][:, :, 0]
        assert any(np.array_equal(got, t) for t in truths.values()), \
            "attempt %d: the output is neither writer's matte (mixed file)" % attempt


def test_many_threads_one_file(tmp_path):
    """Many concurrent readers of one input (threads of this test, each a CLI process)."""
    src = os.path.join(CORPUS, "depth20.exr")
    expected = truth_matte(src, "CryptoObject", {hash_name("bunny")})
    errors = []

    def worker(i):
        out = str(tmp_path / ("m%d.exr" % i))
        p = subprocess.run([CLI, src, "--layer", "CryptoObject", "--matte", "bunny", "-o", out],
                           capture_output=True, timeout=TIMEOUT, preexec_fn=_limit_memory)
        if p.returncode != 0 or not np.array_equal(read_matte(out)[1][:, :, 0], expected):
            errors.append((i, p.returncode, p.stderr.decode()))

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
