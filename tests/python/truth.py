# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Ground truth for the fixture tests, written from FORMAT.md alone and never through idmatte.

- MurmurHash3_x86_32 (seed 0) and DJB2 in plain Python, the exponent fix, ids as float32 bits.
- A decoder of ranked ID-coverage layers: header metadata read with OpenImageIO's Python
  module, rank channels found by name in every spelling, id channels read as float32 and viewed
  as uint32, mattes as numpy sums.
"""

import json
import os
import re
import struct

import numpy as np
from pathlib import Path

MASK32 = 0xFFFFFFFF


def murmur3_32(data: bytes, seed: int = 0) -> int:
    """MurmurHash3_x86_32 of `data` (bytes) as an unsigned 32-bit int."""
    c1, c2 = 0xCC9E2D51, 0x1B873593

    def rotl(x, r):
        return ((x << r) | (x >> (32 - r))) & MASK32

    h = seed & MASK32
    n = len(data)
    nblocks = n // 4
    for i in range(nblocks):
        k = int.from_bytes(data[4 * i:4 * i + 4], "little")
        k = (k * c1) & MASK32
        k = rotl(k, 15)
        k = (k * c2) & MASK32
        h ^= k
        h = rotl(h, 13)
        h = (h * 5 + 0xE6546B64) & MASK32
    tail = data[4 * nblocks:]
    k = 0
    if len(tail) >= 3:
        k ^= tail[2] << 16
    if len(tail) >= 2:
        k ^= tail[1] << 8
    if len(tail) >= 1:
        k ^= tail[0]
        k = (k * c1) & MASK32
        k = rotl(k, 15)
        k = (k * c2) & MASK32
        h ^= k
    h ^= n
    h ^= h >> 16
    h = (h * 0x85EBCA6B) & MASK32
    h ^= h >> 13
    h = (h * 0xC2B2AE35) & MASK32
    h ^= h >> 16
    return h


def djb2(data: bytes) -> int:
    h = 5381
    for c in data:
        h = (h * 33 + c) & MASK32
    return h


def fix_exponent(h: int) -> int:
    e = (h >> 23) & 0xFF
    if e == 0 or e == 0xFF:
        h ^= 1 << 23
    return h


def hash_name(name: str, kind: str = "MurmurHash3_32") -> int:
    data = name.encode("utf-8")
    h = djb2(data) if kind == "DJB2" else murmur3_32(data)
    return fix_exponent(h)


def bits_to_float(bits: int) -> float:
    return struct.unpack("<f", struct.pack("<I", bits))[0]


# ----------------------------------------------------------------------------------------------
# The independent decoder

_COMPONENT = {"r": 0, "red": 0, "g": 1, "green": 1, "b": 2, "blue": 2, "a": 3, "alpha": 3}


def fixtures_dir() -> str:
    env = os.environ.get("IDMATTE_FIXTURES")
    if env:
        return env
    return "/work/shared/fixtures"


class TruthLayer:
    """One layer as the raw file holds it: ids (h, w, depth) uint32, coverage (h, w, depth) f32."""

    def __init__(self, path, subimage, spec, name, attrs):
        self.path = path
        self.subimage = subimage
        self.name = name
        self.attrs = attrs  # field -> value (name, hash, manifest, manif_file, conversion)
        self.data_window = (spec.x, spec.y, spec.width, spec.height)
        self.display_window = (spec.full_x, spec.full_y, spec.full_width, spec.full_height)
        names = list(spec.channelnames)
        groups = {}
        pat = re.compile(re.escape(name) + r"(\d\d)\.([A-Za-z]+)$")
        for idx, ch in enumerate(names):
            m = pat.match(ch)
            if not m:
                continue
            comp = _COMPONENT.get(m.group(2).lower())
            if comp is None:
                continue
            groups.setdefault(int(m.group(1)), [None] * 4)[comp] = idx
        ranks = []  # (id channel, coverage channel)
        g = 0
        while g in groups and groups[g][0] is not None and groups[g][1] is not None:
            ranks.append((groups[g][0], groups[g][1]))
            if groups[g][2] is None or groups[g][3] is None:
                break
            ranks.append((groups[g][2], groups[g][3]))
            g += 1
        self.rank_channels = ranks
        self.id_formats = [str(spec.channelformat(i)) for i, _ in ranks]
        self._ids = None
        self._cov = None

    @property
    def depth(self):
        return len(self.rank_channels)

    def _load(self):
        if self._ids is not None:
            return
        inp = __import__("OpenImageIO").ImageInput.open(self.path)
        assert inp, self.path
        ids, cov = [], []
        for id_ch, cov_ch in self.rank_channels:
            # One channel at a time, as float32: float32 data is copied bit for bit.
            a = inp.read_image(self.subimage, 0, id_ch, id_ch + 1, "float")
            c = inp.read_image(self.subimage, 0, cov_ch, cov_ch + 1, "float")
            assert a is not None and c is not None, inp.geterror()
            ids.append(np.ascontiguousarray(a, dtype=np.float32).reshape(a.shape[0], a.shape[1]).view(np.uint32))
            cov.append(np.asarray(c, dtype=np.float32).reshape(c.shape[0], c.shape[1]))
        inp.close()
        self._ids = np.stack(ids, axis=-1)
        self._cov = np.stack(cov, axis=-1)

    @property
    def ids(self):
        self._load()
        return self._ids

    @property
    def coverage(self):
        self._load()
        return self._cov

    def manifest(self):
        """{name: id bits} with the exponent fix, from the sidecar (preferred) or inline JSON."""
        text = None
        if "manif_file" in self.attrs:
            with open(os.path.join(os.path.dirname(self.path), self.attrs["manif_file"]), "rb") as f:
                text = f.read().decode("utf-8")
        elif "manifest" in self.attrs:
            text = self.attrs["manifest"]
        if text is None:
            return {}
        return {k: fix_exponent(int(v, 16)) for k, v in json.loads(text).items()}

    def matte_of_ids(self, id_set):
        """Sum of coverage over the ranks whose id is in id_set, float32 summed in rank order."""
        ids, cov = self.ids, self.coverage
        want = np.array(sorted(id_set), dtype=np.uint32)
        hit = np.isin(ids, want)
        out = np.zeros(ids.shape[:2], dtype=np.float32)
        for k in range(ids.shape[2]):
            out = out + np.where(hit[:, :, k], cov[:, :, k], np.float32(0)).astype(np.float32)
        return out


def truth_layers(path):
    """Every crypto layer of every subimage of `path`, found from its metadata."""
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(path)
    assert inp, oiio.geterror()
    layers = []
    s = 0
    while inp.seek_subimage(s, 0):
        spec = inp.spec()
        by_key = {}
        for a in spec.extra_attribs:
            name = a.name
            if name.startswith("exr/"):
                name = name[4:]
            parts = name.split("/")
            if len(parts) != 3 or parts[0] != "cryptomatte":
                continue
            by_key.setdefault(parts[1], {})[parts[2]] = a.value
        for key, attrs in sorted(by_key.items()):
            if "name" in attrs:
                layers.append(TruthLayer(path, s, spec, attrs["name"], attrs))
        s += 1
    inp.close()
    return layers


# ----------------------------------------------------------------------------------------------
# Synthetic files, written with OpenImageIO's Python module from FORMAT.md alone.


def write_crypto_exr(path, ids, coverage, *, layer="CryptoObject", manifest=None, sidecar=None,
                     hash_name="MurmurHash3_32", id_type="float", origin=(0, 0), display=None,
                     key="0000000", extra_attributes=None):
    """Write a ranked ID-coverage EXR.

    ids: (h, w, depth) uint32 id bits; coverage: (h, w, depth) float32. Channels
    `<layer>NN.R/G/B/A` (the last group RG only for odd depth). manifest: {name: "%08x"} stored
    inline; sidecar: a manif_file value to store instead. id_type "half" writes a corrupt file.
    """
    import OpenImageIO as oiio

    ids = np.asarray(ids, dtype=np.uint32)
    coverage = np.asarray(coverage, dtype=np.float32)
    h, w, depth = ids.shape
    names, formats, planes = [], [], []
    for k in range(depth):
        group, second = divmod(k, 2)
        comps = ("B", "A") if second else ("R", "G")
        names += [f"{layer}{group:02d}.{comps[0]}", f"{layer}{group:02d}.{comps[1]}"]
        formats += [id_type, "float"]
        planes += [ids[:, :, k].view(np.float32), coverage[:, :, k]]
    pixels = np.ascontiguousarray(np.stack(planes, axis=-1), dtype=np.float32)
    spec = oiio.ImageSpec(w, h, len(names), oiio.FLOAT)
    spec.channelnames = tuple(names)
    spec.channelformats = tuple(oiio.TypeDesc(f) for f in formats)
    spec.x, spec.y = origin
    if display is None:
        display = (origin[0], origin[1], origin[0] + w, origin[1] + h)
    spec.full_x, spec.full_y = display[0], display[1]
    spec.full_width, spec.full_height = display[2] - display[0], display[3] - display[1]
    spec.attribute("compression", "zip")
    prefix = f"cryptomatte/{key}/"
    spec.attribute(prefix + "name", layer)
    spec.attribute(prefix + "hash", hash_name)
    spec.attribute(prefix + "conversion", "uint32_to_float32")
    if manifest is not None:
        spec.attribute(prefix + "manifest", json.dumps(manifest))
    if sidecar is not None:
        spec.attribute(prefix + "manif_file", sidecar)
    for k, v in (extra_attributes or {}).items():
        spec.attribute(k, v)
    out = oiio.ImageOutput.create(str(path))
    assert out is not None, oiio.geterror()
    assert out.open(str(path), spec), out.geterror()
    assert out.write_image(pixels), out.geterror()
    out.close()
    return Path(path)
