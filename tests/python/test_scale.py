# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Production-scale manifests (issue 22): one frame of 1,536 visible props written twice, with
a manifest of its own 1,536 names and with 250,000 (or 1,000,000) city names around them
(bench/inputs.py writes both, with numpy and OpenImageIO). Mattes are checked bit for bit
between the two files and against numpy over the raw channels; manifests against the JSON the
generator wrote, decoded by Python's json module."""

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import idmatte
import idmatte_reference as ref

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
import inputs  # noqa: E402  (the generator: numpy + OpenImageIO, never idmatte)

SIZE = (480, 270)  # the pixels do not depend on the manifest; small frames keep this quick
DISCS = 1536


@pytest.fixture(scope="module")
def frames(tmp_path_factory):
    d = tmp_path_factory.mktemp("scale")
    small = inputs.write_input(d / "small.exr", SIZE, DISCS, city=DISCS)
    big = inputs.write_input(d / "big.exr", SIZE, DISCS, city=250_000)
    return small, big


def truth_matte(path, names):
    layer = ref.truth_layers(path)[0]
    return layer.matte_of_ids({ref.hash_name(n) for n in names})


@pytest.mark.parametrize("entries", [
    ["/city/block_0003/prop_001/geo"],              # by exact name
    ["/city/block_0003/*"],                          # by wildcard
    ["/city/block_01?[0-4]/*", "/city/block_0200/prop_005/geo"],
])
def test_scale_mattes_equal_on_small_and_big_manifest(frames, entries):
    small, big = frames
    visible = inputs.disc_names(DISCS, city=DISCS)
    from fnmatch import fnmatchcase
    names = [n for n in visible if any(fnmatchcase(n, e) for e in entries)]
    assert names, "the entries must match visible props"
    want = truth_matte(small, names)
    a = idmatte.open(str(small)).layer("CryptoObject").matte(entries)
    b = idmatte.open(str(big)).layer("CryptoObject").matte(entries)
    assert a.tobytes() == b.tobytes()
    assert np.array_equal(a, want)
    assert want.max() > 0


def test_scale_manifest_is_the_written_one(frames):
    _, big = frames
    written = {n: ref.fix_exponent(int(v, 16))
               for n, v in json.loads(inputs.manifest_text(DISCS, 250_000)).items()}
    L = idmatte.open(str(big)).layer("CryptoObject")
    m = L.manifest
    assert len(m) == len(written) == 250_000
    for n in ["/city/block_0000/prop_000/geo", "/city/block_0249/prop_999/geo",
              inputs.disc_names(DISCS, city=DISCS)[1000]]:
        assert int(m[n], 16) == written[n]
    assert "/city/block_0250/prop_000/geo" not in m


def test_scale_cli_matte_and_listing(frames, tmp_path, build_dir):
    small, big = frames
    exe = str(build_dir / "bin" / "idmatte")
    outs = []
    for f in (small, big):
        out = tmp_path / (f.stem + "_m.exr")
        subprocess.run([exe, str(f), "--matte", "/city/block_0003/*", "-o", str(out)],
                       check=True, timeout=120)
        outs.append(ref.read_image(out)[0][:, :, 0])
    assert outs[0].tobytes() == outs[1].tobytes()
    assert np.array_equal(outs[0], truth_matte(small, [n for n in inputs.disc_names(DISCS, DISCS)
                                                       if n.startswith("/city/block_0003/")]))
    r = subprocess.run([exe, str(big), "--info:names=1:format=json"], check=True,
                       capture_output=True, text=True, timeout=120)
    entries = json.loads(r.stdout)["layers"][0]["manifest"]["entries"]
    assert len(entries) == 250_000
    assert entries["/city/block_0123/prop_456/geo"] == ref.id_hex("/city/block_0123/prop_456/geo")


@pytest.mark.slow
def test_scale_million_names_open_key_and_list(tmp_path, build_dir):
    """Marked slow, still part of `make test`: a 45 MB manifest must open, key by wildcard and
    list in well under 20 s."""
    start = time.monotonic()
    path = inputs.write_input(tmp_path / "million.exr", (320, 180), 256, city=1_000_000)
    L = idmatte.open(str(path)).layer("CryptoObject")
    entries = ["/city/block_000[0-9]/*"]
    visible = [n for n in inputs.disc_names(256, city=256) if n.startswith("/city/block_000")]
    assert np.array_equal(L.matte(entries), truth_matte(path, visible))
    assert len(L.manifest) == 1_000_000
    exe = str(build_dir / "bin" / "idmatte")
    r = subprocess.run([exe, str(path), "--info:names=1"], check=True, capture_output=True,
                       text=True, timeout=60)
    # The listing's lines ("      <id_hex>  <name>"), not the collision warnings that name some.
    listed = re.findall(r"^      ([0-9a-f]{8})  (/city/block_\S+)$", r.stdout, re.M)
    assert len(listed) == 1_000_000
    assert dict((n, h) for h, n in listed)["/city/block_0999/prop_999/geo"] == \
        ref.id_hex("/city/block_0999/prop_999/geo")
    assert time.monotonic() - start < 20


# VmHWM, not getrusage's ru_maxrss: Linux keeps that across exec, so a child forked from this
# big test process would report the parent's peak.
PEAK_CHILD = r"""
import sys
import idmatte
L = idmatte.open(sys.argv[1]).layer("CryptoObject")
assert L.matte(["/city/block_000[0-9]/*"]).max() > 0
assert len(L.manifest) == int(sys.argv[2])
print([l.split()[1] for l in open("/proc/self/status") if l.startswith("VmHWM:")][0])  # KiB
"""


@pytest.mark.slow
def test_scale_million_name_manifest_peak_memory_at_most_three_times_its_json(tmp_path):
    """Issue 22: the manifest's peak memory <= 3x its JSON. Measured as the peak RSS of a fresh
    process that opens, keys by wildcard and counts the names of the 1,000,000-name file, less
    the same process on the same pixels with a 256-name manifest."""
    start = time.monotonic()
    small = inputs.write_input(tmp_path / "small.exr", (320, 180), 256, city=256)
    big = inputs.write_input(tmp_path / "million.exr", (320, 180), 256, city=1_000_000)
    json_bytes = len(inputs.manifest_text(256, 1_000_000).encode())
    peak = {}
    for path, names in ((small, 256), (big, 1_000_000)):
        r = subprocess.run([sys.executable, "-c", PEAK_CHILD, str(path), str(names)],
                           check=True, capture_output=True, text=True, timeout=60)
        peak[names] = int(r.stdout.split()[-1]) * 1024
    cost = peak[1_000_000] - peak[256]
    print(f"manifest JSON {json_bytes / 1e6:.1f} MB; peak RSS {peak[256] / 1e6:.0f} MB "
          f"(256 names) vs {peak[1_000_000] / 1e6:.0f} MB (1,000,000): the manifest costs "
          f"{cost / 1e6:.0f} MB = {cost / json_bytes:.2f}x its JSON")
    # Under make sanitize, ASan's shadow memory and redzones grow with every allocation (4.1x
    # there): the bound is the program's, so it is checked on the plain build.
    if not os.environ.get("IDMATTE_SANITIZED"):
        assert cost <= 3 * json_bytes
    assert time.monotonic() - start < 20
