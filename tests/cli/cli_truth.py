# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Ground truth for the CLI tests, computed independently of idmatte.

Everything here reads raw channels with OpenImageIO's Python module and computes with numpy
from the rules of FORMAT.md; nothing calls idmatte or reads its outputs to make a truth.
"""

import json
import math
import struct
from pathlib import Path

import numpy as np
import OpenImageIO as oiio


# ---------------------------------------------------------------------------------------------
# Ids from names (FORMAT.md "IDs from names")

def murmur3_32(data: bytes, seed: int = 0) -> int:
    c1, c2 = 0xCC9E2D51, 0x1B873593
    h = seed
    n = len(data) // 4
    for i in range(n):
        k = struct.unpack_from("<I", data, 4 * i)[0]
        k = (k * c1) & 0xFFFFFFFF
        k = ((k << 15) | (k >> 17)) & 0xFFFFFFFF
        k = (k * c2) & 0xFFFFFFFF
        h ^= k
        h = ((h << 13) | (h >> 19)) & 0xFFFFFFFF
        h = (h * 5 + 0xE6546B64) & 0xFFFFFFFF
    tail = data[4 * n:]
    k = 0
    if len(tail) >= 3:
        k ^= tail[2] << 16
    if len(tail) >= 2:
        k ^= tail[1] << 8
    if len(tail) >= 1:
        k ^= tail[0]
        k = (k * c1) & 0xFFFFFFFF
        k = ((k << 15) | (k >> 17)) & 0xFFFFFFFF
        k = (k * c2) & 0xFFFFFFFF
        h ^= k
    h ^= len(data)
    h ^= h >> 16
    h = (h * 0x85EBCA6B) & 0xFFFFFFFF
    h ^= h >> 13
    h = (h * 0xC2B2AE35) & 0xFFFFFFFF
    h ^= h >> 16
    return h


def fix_exponent(h: int) -> int:
    e = (h >> 23) & 0xFF
    return h ^ (1 << 23) if e in (0, 255) else h


def name_id(name: str) -> int:
    return fix_exponent(murmur3_32(name.encode("utf-8")))


def bits_to_float(bits: int) -> float:
    return struct.unpack("<f", struct.pack("<I", bits))[0]


# ---------------------------------------------------------------------------------------------
# Reading layers

class Layer:
    """One crypto layer of a file, decoded with numpy: ids (uint32) and coverage per rank."""

    def __init__(self, path, name, subimage=0):
        inp = oiio.ImageInput.open(str(path))
        assert inp, oiio.geterror()
        assert inp.seek_subimage(subimage, 0)
        spec = inp.spec()
        pixels = inp.read_image(subimage, 0, 0, spec.nchannels, "float")
        inp.close()
        pixels = np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels)
        names = list(spec.channelnames)
        spell = {"r": ("r", "R", "red"), "g": ("g", "G", "green"), "b": ("b", "B", "blue"),
                 "a": ("a", "A", "alpha")}

        def find(nn, c):
            for s in spell[c]:
                ch = f"{name}{nn:02d}.{s}"
                if ch in names:
                    return names.index(ch)
            return None

        self.ids, self.cov = [], []
        for nn in range(100):
            r, g, b, a = (find(nn, c) for c in "rgba")
            if r is None or g is None:
                break
            self.ids.append(pixels[:, :, r].copy().view(np.uint32))
            self.cov.append(pixels[:, :, g].copy())
            if b is None or a is None:
                break
            self.ids.append(pixels[:, :, b].copy().view(np.uint32))
            self.cov.append(pixels[:, :, a].copy())
        self.ids = np.stack(self.ids)  # (depth, h, w)
        self.cov = np.stack(self.cov)
        self.spec = spec
        self.data_window = (spec.x, spec.y, spec.width, spec.height)
        self.display_window = (spec.full_x, spec.full_y, spec.full_width, spec.full_height)
        self.name = name
        self.pixels = pixels
        self.channelnames = names
        self.manifest = read_manifest(path, spec, name)

    def matte(self, ids):
        ids = np.array(sorted(set(int(i) for i in ids)), dtype=np.uint32)
        return np.where(np.isin(self.ids, ids), self.cov, 0.0).sum(axis=0, dtype=np.float32)

    def matte_of_names(self, names):
        return self.matte([self.manifest.get(n, name_id(n)) for n in names])

    def beauty(self):
        idx = [self.channelnames.index(c) for c in "RGBA"]
        return self.pixels[:, :, idx]


def crypto_attributes(spec):
    out = {}
    for p in spec.extra_attribs:
        n = p.name[4:] if p.name.startswith("exr/") else p.name
        if n.startswith("cryptomatte/"):
            out[n] = p.value
    return out


def read_manifest(path, spec, layer_name):
    """name -> id bits (exponent fix applied), from the inline JSON or the sidecar."""
    attrs = crypto_attributes(spec)
    key = None
    for n, v in attrs.items():
        if n.endswith("/name") and v == layer_name:
            key = n.split("/")[1]
    if key is None:
        return {}
    text = None
    if f"cryptomatte/{key}/manif_file" in attrs:
        text = (Path(path).parent / attrs[f"cryptomatte/{key}/manif_file"]).read_text()
    elif f"cryptomatte/{key}/manifest" in attrs:
        text = attrs[f"cryptomatte/{key}/manifest"]
    if not text:
        return {}
    return {n: fix_exponent(int(h, 16)) for n, h in json.loads(text).items()}


def read_image(path):
    """(pixels float32 (h, w, c), spec)."""
    inp = oiio.ImageInput.open(str(path))
    assert inp, oiio.geterror()
    spec = inp.spec()
    px = inp.read_image(0, 0, 0, spec.nchannels, "float")
    inp.close()
    return np.asarray(px, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels), spec


# ---------------------------------------------------------------------------------------------
# Images built for artists (FORMAT.md)

def keyable(layer: Layer):
    u = layer.ids.astype(np.uint64)
    c1 = ((u << np.uint64(8)) & np.uint64(0xFFFFFFFF)).astype(np.float64) / 4294967295.0
    c2 = ((u << np.uint64(16)) & np.uint64(0xFFFFFFFF)).astype(np.float64) / 4294967295.0
    r = (layer.cov * c1.astype(np.float32)).sum(axis=0)
    g = (layer.cov * c2.astype(np.float32)).sum(axis=0)
    return r, g, layer.ids[0]


def preview_colors(layer: Layer, mode="colors"):
    depth = min(4, layer.ids.shape[0])
    f = np.abs(layer.ids[:depth].view(np.float32))
    mant, _ = np.frexp(f)
    out = []
    for factor in (1.0, 16.0, 64.0):
        out.append((np.fmod(mant * np.float32(factor), np.float32(0.25)) * layer.cov[:depth]).sum(axis=0))
    rgb = np.stack(out, axis=-1)
    if mode == "edges":
        rgb = rgb * (2.0 * layer.cov[1])[..., None]
    return rgb


def srgb_encode(x):
    x = np.clip(x, 0.0, None)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def expand_to_display(img, data_window, display_window):
    """A data-window image placed in its display window, zeros outside."""
    x, y, w, h = data_window
    fx, fy, fw, fh = display_window
    out = np.zeros((fh, fw) + img.shape[2:], dtype=img.dtype)
    out[y - fy:y - fy + h, x - fx:x - fx + w] = img
    return out


def parse_list(text):
    """List text -> entries, FORMAT.md level 1 (a small independent reading of the rules)."""
    entries, i, n = [], 0, len(text)
    while i < n:
        while i < n and text[i] == " ":
            i += 1
        cur, quoted = [], False
        if i < n and text[i] == '"':
            quoted, i = True, i + 1
        while i < n:
            c = text[i]
            if c == "\\" and i + 1 < n:
                cur.append(text[i + 1])
                i += 2
                continue
            if quoted and c == '"':
                i += 1
                quoted = False
                continue
            if not quoted and c == ",":
                break
            cur.append(c)
            i += 1
        entries.append("".join(cur))
        i += 1  # the comma
    return entries


def unescape_entry(entry):
    """Entry -> the name it matches literally (level 2: drop the backslashes)."""
    out, i = [], 0
    while i < len(entry):
        if entry[i] == "\\" and i + 1 < len(entry):
            i += 1
        out.append(entry[i])
        i += 1
    return "".join(out)


def write_exr(path, pixels, channels, attrs=None, fmt="float", window=None, full=None):
    """A synthetic EXR written with OpenImageIO only (never through idmatte)."""
    pixels = np.ascontiguousarray(pixels, dtype=np.float32)
    h, w, c = pixels.shape
    spec = oiio.ImageSpec(w, h, c, fmt)
    spec.channelnames = tuple(channels)
    if window:
        spec.x, spec.y = window
    if full:
        spec.full_x, spec.full_y, spec.full_width, spec.full_height = full
    for k, v in (attrs or {}).items():
        spec.attribute(k, v)
    out = oiio.ImageOutput.create(str(path))
    assert out.open(str(path), spec), out.geterror()
    assert out.write_image(pixels), out.geterror()
    out.close()
    return Path(path)


def crypto_pixels(h, w, ranks):
    """Rank channels for `ranks` = [(id_bits (h, w) uint32, coverage (h, w))]: returns
    (pixels, channel names) for layer "CryptoObject"."""
    cols, names = [], []
    for k, (ids, cov) in enumerate(ranks):
        nn, (ic, cc) = k // 2, (("R", "G") if k % 2 == 0 else ("B", "A"))
        cols += [np.asarray(ids, dtype=np.uint32).view(np.float32), np.asarray(cov, dtype=np.float32)]
        names += [f"CryptoObject{nn:02d}.{ic}", f"CryptoObject{nn:02d}.{cc}"]
    return np.stack(cols, axis=-1), names
