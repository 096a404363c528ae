# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Small builders of ranked ID-coverage (Cryptomatte) EXRs for the reliability corpus and the
fuzz seeds. Independent of idmatte: the hash and the layout are written here from FORMAT.md, so
the tests can use them as truth.
"""
import json
import struct

import numpy as np
import OpenImageIO as oiio


def _rotl(x, r):
    return ((x << r) | (x >> (32 - r))) & 0xFFFFFFFF


def murmur3_32(data: bytes, seed: int = 0) -> int:
    """MurmurHash3_x86_32 over bytes."""
    c1, c2 = 0xCC9E2D51, 0x1B873593
    h = seed
    n = len(data) // 4
    for i in range(n):
        k = struct.unpack_from("<I", data, 4 * i)[0]
        k = (k * c1) & 0xFFFFFFFF
        k = _rotl(k, 15)
        k = (k * c2) & 0xFFFFFFFF
        h ^= k
        h = _rotl(h, 13)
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
        k = _rotl(k, 15)
        k = (k * c2) & 0xFFFFFFFF
        h ^= k
    h ^= len(data)
    h ^= h >> 16
    h = (h * 0x85EBCA6B) & 0xFFFFFFFF
    h ^= h >> 13
    h = (h * 0xC2B2AE35) & 0xFFFFFFFF
    h ^= h >> 16
    return h


def djb2(data: bytes) -> int:
    h = 5381
    for c in data:
        h = (h * 33 + c) & 0xFFFFFFFF
    return h


def fix_exponent(h: int) -> int:
    e = (h >> 23) & 0xFF
    return h ^ (1 << 23) if e in (0, 255) else h


def id_bits(name: str, hash_kind: str = "MurmurHash3_32") -> int:
    raw = name.encode("utf-8")
    return fix_exponent(djb2(raw) if hash_kind == "DJB2" else murmur3_32(raw))


def id_hex(name: str, hash_kind: str = "MurmurHash3_32") -> str:
    return "%08x" % id_bits(name, hash_kind)


def layer_key(layer: str) -> str:
    return id_hex(layer)[:7]


def manifest_json(names, hash_kind="MurmurHash3_32") -> str:
    return json.dumps({n: id_hex(n, hash_kind) for n in names})


class Layer:
    """One crypto layer: ids (uint32, h x w x depth), coverage (float32, same shape)."""

    def __init__(self, name, ids, coverage, metadata=None, hash_kind="MurmurHash3_32",
                 manifest=None, sidecar=None, declare=True, channels=True, id_type="float",
                 spelling="RGBA", key=None):
        self.name = name
        self.ids = np.ascontiguousarray(ids, dtype=np.uint32)
        self.coverage = np.ascontiguousarray(coverage, dtype=np.float32)
        self.hash_kind = hash_kind
        self.manifest = manifest          # inline JSON text, or None
        self.sidecar = sidecar            # manif_file value, or None
        self.declare = declare            # write cryptomatte/<key>/... metadata
        self.channels = channels          # write the rank channels
        self.id_type = id_type            # "float" or "half"
        self.spelling = spelling          # "RGBA", "rgba" or "long"
        self.key = key or layer_key(name)
        self.extra = metadata or {}

    @property
    def depth(self):
        return self.ids.shape[2]

    def channel_list(self):
        """[(channel name, 'id'|'cov', rank)] in rank order."""
        comps = {"RGBA": "RGBA", "rgba": "rgba"}.get(self.spelling)
        names = comps if comps else ["red", "green", "blue", "alpha"]
        out = []
        for r in range(self.depth):
            nn, second = divmod(r, 2)
            out.append(("%s%02d.%s" % (self.name, nn, names[2 * second]), "id", r))
            out.append(("%s%02d.%s" % (self.name, nn, names[2 * second + 1]), "cov", r))
        return out

    def attributes(self):
        if not self.declare:
            return {}
        p = "cryptomatte/%s/" % self.key
        a = {p + "name": self.name, p + "hash": self.hash_kind, p + "conversion": "uint32_to_float32"}
        if self.manifest is not None:
            a[p + "manifest"] = self.manifest
        if self.sidecar is not None:
            a[p + "manif_file"] = self.sidecar
        a.update(self.extra)
        return a


def _part(layers, width, height, origin=(0, 0), display=None, beauty=True, tiled=None,
          compression="zip", extra=None):
    names, types, planes = [], [], []
    if beauty:
        for c in "RGBA":
            names.append(c)
            types.append(oiio.HALF)
            planes.append(np.full((height, width), 0.5, np.float32))
    for L in layers:
        if not L.channels:
            continue
        for ch, kind, r in L.channel_list():
            names.append(ch)
            if kind == "id":
                types.append(oiio.HALF if L.id_type == "half" else oiio.FLOAT)
                planes.append(L.ids[:, :, r].view(np.float32))
            else:
                types.append(oiio.FLOAT)
                planes.append(L.coverage[:, :, r])
    if not names:
        names, types, planes = ["R"], [oiio.HALF], [np.zeros((height, width), np.float32)]
    spec = oiio.ImageSpec(width, height, len(names), oiio.FLOAT)
    spec.channelnames = tuple(names)
    spec.channelformats = tuple(types)
    spec.x, spec.y = origin
    dx, dy, dw, dh = display if display else (origin[0], origin[1], width, height)
    spec.full_x, spec.full_y, spec.full_width, spec.full_height = dx, dy, dw, dh
    spec.attribute("compression", compression)
    if tiled:
        spec.tile_width, spec.tile_height = tiled
    for L in layers:
        for k, v in L.attributes().items():
            spec.attribute(k, v)
    for k, v in (extra or {}).items():
        spec.attribute(k, v)
    # Pixels as float32 interleaved; OIIO converts per channel on write. Id channels are float
    # in the file, so the float32 bits pass through unchanged.
    pixels = np.stack(planes, axis=-1).astype(np.float32, copy=False)
    return spec, pixels


def write_exr(path, parts, **_):
    """parts: list of dicts with keys of _part (layers, width, height, ...)."""
    built = [_part(**p) for p in parts]
    out = oiio.ImageOutput.create(path)
    if out is None:
        raise RuntimeError(oiio.geterror())
    if len(built) == 1:
        ok = out.open(path, built[0][0])
    else:
        ok = out.open(path, [b[0] for b in built])
    if not ok:
        raise RuntimeError(out.geterror())
    for i, (spec, pixels) in enumerate(built):
        if i > 0 and not out.open(path, spec, "AppendSubimage"):
            raise RuntimeError(out.geterror())
        if not out.write_image(pixels):
            raise RuntimeError(out.geterror())
    out.close()
    return path


def simple_layer(name, names, width, height, depth=6, seed=0, **kw):
    """A layer whose pixels hold the given names' ids with random coverages summing to 1, ranks
    sorted by coverage (except where the caller shuffles)."""
    rng = np.random.default_rng(seed)
    bits = np.array([id_bits(n, kw.get("hash_kind", "MurmurHash3_32")) for n in names], np.uint32)
    ids = np.zeros((height, width, depth), np.uint32)
    cov = np.zeros((height, width, depth), np.float32)
    k = min(depth, len(names))
    for y in range(height):
        for x in range(width):
            pick = rng.choice(len(names), size=k, replace=False)
            w = rng.random(k).astype(np.float32) + np.float32(0.05)
            w = np.sort(w / w.sum())[::-1]
            ids[y, x, :k] = bits[pick]
            cov[y, x, :k] = w
    return Layer(name, ids, cov, **kw)


def write_simple(path, layer_name="CryptoObject", names=("bunny", "cube", "set"), width=8,
                 height=6, depth=6, manifest=True, seed=0, part_kw=None, **layer_kw):
    L = simple_layer(layer_name, list(names), width, height, depth=depth, seed=seed,
                     manifest=manifest_json(names, layer_kw.get("hash_kind", "MurmurHash3_32"))
                     if manifest is True else manifest, **layer_kw)
    write_exr(path, [dict(layers=[L], width=width, height=height, **(part_kw or {}))])
    return L


def read_layer_truth(path, layer, subimage=0):
    """Independent decode of a layer's ranks with OIIO + numpy: (ids uint32, cov float32)."""
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise RuntimeError(oiio.geterror())
    if not inp.seek_subimage(subimage, 0):
        raise RuntimeError("no subimage %d in %s" % (subimage, path))
    spec = inp.spec()
    names = list(spec.channelnames)
    # The explicit-subimage form: read_image(chbegin, chend, type) reads subimage 0 whatever
    # seek_subimage chose (OIIO 2.4's Python binding).
    data = inp.read_image(subimage, 0, 0, spec.nchannels, oiio.FLOAT)
    inp.close()
    ids, cov = [], []
    nn = 0
    while True:
        found = False
        for a, b in (("R", "G"), ("B", "A"), ("r", "g"), ("b", "a"), ("red", "green"), ("blue", "alpha")):
            ia, ib = "%s%02d.%s" % (layer, nn, a), "%s%02d.%s" % (layer, nn, b)
            if ia in names and ib in names:
                ids.append(np.ascontiguousarray(data[:, :, names.index(ia)]).view(np.uint32))
                cov.append(data[:, :, names.index(ib)])
                found = True
        if not found:
            break
        nn += 1
    return np.stack(ids, -1), np.stack(cov, -1)


def matte_truth(path, layer, id_set, subimage=0):
    ids, cov = read_layer_truth(path, layer, subimage)
    sel = np.isin(ids, np.array(sorted(id_set), np.uint32))
    return (cov * sel).sum(axis=-1, dtype=np.float32)
