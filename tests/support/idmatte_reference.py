# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The independent reference of the Python-based test suites (tests/python, tests/cli,
tests/reliability and the fuzz seeds), written from /work/shared/FORMAT.md alone.

It must never import or call idmatte: it is what idmatte is checked against. Everything here is
plain Python, numpy and OpenImageIO's Python module.

Ids from names   murmur3_32, djb2, fix_exponent, hash_name, id_hex, layer_key, manifest_json,
                 bits_to_float; murmur3_32_fixed / fix_exponent_array (numpy, many names of one
                 length), city_name / city_manifest_json (production-scale manifests),
                 names_tree (names split on / and : with counts) (FORMAT.md's test vectors: tests/python/test_fixtures.py)
Reading          read_image, crypto_attributes, layer_attributes, read_manifest, rank_channels,
                 read_layer_truth, matte_of_ids, TruthLayer / truth_layers (every layer of a file)
Writing          CryptoLayer + crypto_part + write_exr (multi-part, several layers per part),
                 write_crypto_exr (one layer, one part), crypto_pixels + write_channels (any
                 channels, for files a writer of ranked layers would never produce)
"""

import json
import os
import re
import struct
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

MASK32 = 0xFFFFFFFF
MURMUR = "MurmurHash3_32"


# ----------------------------------------------------------------------------------------------
# Ids from names (FORMAT.md "IDs from names")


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


def murmur3_32_fixed(data: np.ndarray) -> np.ndarray:
    """murmur3_32 (seed 0) of every row of `data` (uint8, n x length, one name per row, all of
    one length): the same algorithm vectorised with numpy, for manifests of a million names."""
    data = np.ascontiguousarray(data, dtype=np.uint8)
    n, length = data.shape
    c1, c2 = np.uint32(0xCC9E2D51), np.uint32(0x1B873593)

    def rotl(x, r):
        return (x << np.uint32(r)) | (x >> np.uint32(32 - r))

    h = np.zeros(n, np.uint32)
    nblocks = length // 4
    blocks = data[:, :4 * nblocks].copy().view("<u4")
    with np.errstate(over="ignore"):
        for i in range(nblocks):
            k = rotl(blocks[:, i] * c1, 15) * c2
            h = rotl(h ^ k, 13) * np.uint32(5) + np.uint32(0xE6546B64)
        tail = data[:, 4 * nblocks:].astype(np.uint32)
        if tail.shape[1]:
            k = np.zeros(n, np.uint32)
            for j in range(tail.shape[1] - 1, -1, -1):
                k ^= tail[:, j] << np.uint32(8 * j)
            h ^= rotl(k * c1, 15) * c2
        h ^= np.uint32(length)
        h ^= h >> np.uint32(16)
        h *= np.uint32(0x85EBCA6B)
        h ^= h >> np.uint32(13)
        h *= np.uint32(0xC2B2AE35)
        h ^= h >> np.uint32(16)
    return h


def fix_exponent_array(h: np.ndarray) -> np.ndarray:
    """fix_exponent of every element of a uint32 array."""
    e = (h >> np.uint32(23)) & np.uint32(0xFF)
    return np.where((e == 0) | (e == 0xFF), h ^ np.uint32(1 << 23), h).astype(np.uint32)


def djb2(data: bytes) -> int:
    h = 5381
    for c in data:
        h = (h * 33 + c) & MASK32
    return h


def fix_exponent(h: int) -> int:
    """Flip bit 23 when the float exponent is 0 or 255 (denormal, inf, NaN)."""
    e = (h >> 23) & 0xFF
    if e == 0 or e == 0xFF:
        h ^= 1 << 23
    return h


def hash_name(name: str, kind: str = MURMUR) -> int:
    """The id bits of `name`: MurmurHash3_32 (or DJB2 when kind == "DJB2"), exponent fixed."""
    data = name.encode("utf-8")
    h = djb2(data) if kind == "DJB2" else murmur3_32(data)
    return fix_exponent(h)


def id_hex(name: str, kind: str = MURMUR) -> str:
    """The manifest value of `name`: "%08x" of its id bits."""
    return "%08x" % hash_name(name, kind)


def layer_key(layer: str) -> str:
    """The usual metadata key of a layer: the first 7 hex digits of its name's id."""
    return id_hex(layer)[:7]


def manifest_json(names, kind=MURMUR) -> str:
    return json.dumps({n: id_hex(n, kind) for n in names})


def city_name(index: int) -> str:
    """The `index`-th name of a production-scale scene: /city/block_BBBB/prop_PPP/geo, 1,000
    props per block."""
    return "/city/block_%04d/prop_%03d/geo" % divmod(index, 1000)


def _digits(values, width):
    """ASCII decimal digits of `values` (n,), zero-padded to `width`: uint8 (n, width)."""
    powers = 10 ** np.arange(width - 1, -1, -1)
    return (values[:, None] // powers % 10 + ord("0")).astype(np.uint8)


def city_manifest_json(count: int, extra=()) -> str:
    """The manifest JSON of the first `count` city names (city_name order, ids by
    murmur3_32_fixed) then the names in `extra` (hashed one by one). Built as one byte array: a
    million names take a second, not the ten that a dict and json.dumps take."""
    index = np.arange(count)
    template = np.frombuffer(city_name(0).encode(), np.uint8)
    rows = np.tile(template, (count, 1))
    rows[:, 12:16] = _digits(index // 1000, 4)  # /city/block_BBBB/prop_PPP/geo
    rows[:, 22:25] = _digits(index % 1000, 3)
    ids = fix_exponent_array(murmur3_32_fixed(rows)) if count else np.zeros(0, np.uint32)
    hexdigits = np.frombuffer(b"0123456789abcdef", np.uint8)
    shifts = np.arange(28, -4, -4, dtype=np.uint32)
    hex_rows = hexdigits[(ids[:, None] >> shifts) & np.uint32(15)]
    quote, colon, comma = (np.full((count, 1), ord(c), np.uint8) for c in '":,')
    entries = np.hstack([quote, rows, quote, colon, quote, hex_rows, quote, comma])
    text = entries.tobytes().decode()[:-1]
    tail = ",".join(json.dumps(n) + ":" + json.dumps(id_hex(n)) for n in extra)
    return "{" + text + ("," if text and tail else "") + tail + "}"


def bits_to_float(bits: int) -> float:
    return struct.unpack("<f", struct.pack("<I", bits))[0]


def escape_name(name):
    """The list entry that matches exactly `name` (FORMAT.md): a backslash before each of
    \\ * ? [ ], and before a leading < (which would read as a raw id)."""
    escaped = re.sub(r"([\\*?\[\]])", r"\\\1", name)
    return "\\" + escaped if name.startswith("<") else escaped


def names_tree(names, depth=None, under=None):
    """The names as a tree of nodes {"path", "count", "is_name", "has_children", "entries",
    "children": {part: node}}. Each name is split on '/' and ':' (empty parts skipped); a node's
    path is the name up to it (the smallest in byte order when names spell it differently), its
    count the names at or under it, is_name whether a name ends there, has_children whether
    one goes on below it, entries the list entries that select exactly its names (each name
    that ends there, escaped, and the escaped beginning up to the separator of each that goes
    on, plus "*"). `depth` limits the levels; `under` gives the subtree at that path (its parts
    matched). The root of all names has path "" and no entries."""
    def node():
        return {"path": None, "count": 0, "is_name": False, "has_children": False,
                "entries": set(), "children": {}}

    def add(n, name, end):
        if n["path"] is None or name[:end].encode() < n["path"].encode():
            n["path"] = name[:end]
        n["count"] += 1
        if re.search(r"[^/:]", name[end:]):
            n["has_children"] = True
            n["entries"].add(escape_name(name[:end + 1]) + "*")
        else:
            n["is_name"] = True
            n["entries"].add(escape_name(name))

    def finish(n):
        n["path"] = n["path"] or ""
        n["entries"] = sorted(n["entries"])
        for child in n["children"].values():
            finish(child)
        return n

    want = re.findall(r"[^/:]+", under or "")
    root = node()
    for name in names:
        parts = list(re.finditer(r"[^/:]+", name))
        if [m.group() for m in parts[:len(want)]] != want:
            continue
        if want:
            add(root, name, parts[len(want) - 1].end())
        else:
            root["count"] += 1
            root["has_children"] |= bool(parts)
        n = root
        for level, m in enumerate(parts[len(want):]):
            if depth is not None and level == depth:
                break
            n = n["children"].setdefault(m.group(), node())
            add(n, name, m.end())
    if not want:
        root["entries"] = set()
    return finish(root)


# ----------------------------------------------------------------------------------------------
# Reading raw channels (FORMAT.md "Layers, metadata, manifests", "Channels and ranks")

_COMPONENT = {"r": 0, "red": 0, "g": 1, "green": 1, "b": 2, "blue": 2, "a": 3, "alpha": 3}


def read_image(path, subimage=0):
    """(pixels float32 (h, w, channels), spec) of one subimage, every channel read as float
    (float32 data, id channels included, is copied bit for bit)."""
    inp = oiio.ImageInput.open(str(path))
    assert inp, oiio.geterror()
    assert inp.seek_subimage(subimage, 0), "no subimage %d in %s" % (subimage, path)
    spec = inp.spec()
    # The explicit-subimage form: read_image(chbegin, chend, type) reads subimage 0 whatever
    # seek_subimage chose (OIIO 2.4's Python binding).
    px = inp.read_image(subimage, 0, 0, spec.nchannels, "float")
    inp.close()
    return np.asarray(px, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels), spec


def crypto_attributes(spec):
    """{"cryptomatte/<key>/<field>": value} of a spec, an `exr/` prefix dropped."""
    out = {}
    for p in spec.extra_attribs:
        n = p.name[4:] if p.name.startswith("exr/") else p.name
        if n.startswith("cryptomatte/"):
            out[n] = p.value
    return out


def layer_attributes(spec):
    """{key: {field: value}} of every `cryptomatte/<key>/<field>` attribute of a spec."""
    by_key = {}
    for n, v in crypto_attributes(spec).items():
        parts = n.split("/")
        if len(parts) == 3:
            by_key.setdefault(parts[1], {})[parts[2]] = v
    return by_key


def read_manifest(path, attrs):
    """{name: id bits} with the exponent fix, from a layer's attributes ({field: value}): the
    sidecar (relative to the file's folder) wins over the inline JSON."""
    text = None
    if "manif_file" in attrs:
        with open(os.path.join(os.path.dirname(str(path)), attrs["manif_file"]), "rb") as f:
            text = f.read().decode("utf-8")
    elif "manifest" in attrs:
        text = attrs["manifest"]
    if not text:
        return {}
    return {k: fix_exponent(int(v, 16)) for k, v in json.loads(text).items()}


def rank_channels(channelnames, layer):
    """[(id channel index, coverage channel index)] of `layer` in rank order.

    Channels `<layer>NN.<c>`, c in r g b a / R G B A / red green blue alpha (any case); NN holds
    rank 2NN in (r, g) and rank 2NN+1 in (b, a). Ranks end at the first NN without (r, g) or
    after the first NN without (b, a)."""
    groups = {}
    pat = re.compile(re.escape(layer) + r"(\d\d)\.([A-Za-z]+)$")
    for idx, ch in enumerate(channelnames):
        m = pat.match(ch)
        if not m:
            continue
        comp = _COMPONENT.get(m.group(2).lower())
        if comp is None:
            continue
        groups.setdefault(int(m.group(1)), [None] * 4)[comp] = idx
    ranks = []
    g = 0
    while g in groups and groups[g][0] is not None and groups[g][1] is not None:
        ranks.append((groups[g][0], groups[g][1]))
        if groups[g][2] is None or groups[g][3] is None:
            break
        ranks.append((groups[g][2], groups[g][3]))
        g += 1
    return ranks


def split_ranks(pixels, ranks):
    """(ids (h, w, depth) uint32, coverage (h, w, depth) float32) from read_image's pixels."""
    ids = [np.ascontiguousarray(pixels[:, :, i]).view(np.uint32) for i, _ in ranks]
    cov = [np.ascontiguousarray(pixels[:, :, c]) for _, c in ranks]
    return np.stack(ids, axis=-1), np.stack(cov, axis=-1)


def read_layer_truth(path, layer, subimage=0):
    """Independent decode of a layer's ranks: (ids uint32, coverage float32), (h, w, depth)."""
    pixels, spec = read_image(path, subimage)
    return split_ranks(pixels, rank_channels(list(spec.channelnames), layer))


def matte_of_ids(ids, coverage, id_set):
    """Sum of coverage over the ranks whose id is in id_set, float32 summed in rank order."""
    want = np.array(sorted(id_set), dtype=np.uint32)
    hit = np.isin(ids, want)
    out = np.zeros(ids.shape[:2], dtype=np.float32)
    for k in range(ids.shape[2]):
        out = out + np.where(hit[:, :, k], coverage[:, :, k], np.float32(0)).astype(np.float32)
    return out


class TruthLayer:
    """One layer as the raw file holds it: ids (h, w, depth) uint32, coverage (h, w, depth) f32."""

    def __init__(self, path, subimage, spec, name, attrs):
        self.path = path
        self.subimage = subimage
        self.name = name
        self.attrs = attrs  # field -> value (name, hash, manifest, manif_file, conversion)
        self.data_window = (spec.x, spec.y, spec.width, spec.height)
        self.display_window = (spec.full_x, spec.full_y, spec.full_width, spec.full_height)
        self.rank_channels = rank_channels(list(spec.channelnames), name)
        self.id_formats = [str(spec.channelformat(i)) for i, _ in self.rank_channels]
        self._ids = None
        self._cov = None

    @property
    def depth(self):
        return len(self.rank_channels)

    def _load(self):
        if self._ids is None:
            pixels, _ = read_image(self.path, self.subimage)
            self._ids, self._cov = split_ranks(pixels, self.rank_channels)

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
        return read_manifest(self.path, self.attrs)

    def matte_of_ids(self, id_set):
        return matte_of_ids(self.ids, self.coverage, id_set)


def truth_layers(path):
    """Every crypto layer of every subimage of `path`, found from its metadata."""
    inp = oiio.ImageInput.open(str(path))
    assert inp, oiio.geterror()
    layers = []
    s = 0
    while inp.seek_subimage(s, 0):
        spec = inp.spec()
        for key, attrs in sorted(layer_attributes(spec).items()):
            if "name" in attrs:
                layers.append(TruthLayer(path, s, spec, attrs["name"], attrs))
        s += 1
    inp.close()
    return layers


# ----------------------------------------------------------------------------------------------
# Writing synthetic files (never through idmatte)


class CryptoLayer:
    """One crypto layer to write: ids (uint32, h x w x depth), coverage (float32, same shape)."""

    def __init__(self, name, ids, coverage, metadata=None, hash_kind=MURMUR,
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
        self.id_type = id_type            # pixel type of the id channels: "float" ("half": corrupt)
        self.spelling = spelling          # "RGBA", "rgba" or "long"
        self.key = key or layer_key(name)
        self.extra = metadata or {}

    @property
    def depth(self):
        return self.ids.shape[2]

    def channel_list(self):
        """[(channel name, 'id'|'cov', rank)] in rank order (the last channel RG only for odd
        depth)."""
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


def crypto_part(layers, width, height, origin=(0, 0), display=None, beauty=True, tiled=None,
                compression="zip", extra=None):
    """(spec, pixels) of one part holding `layers` (CryptoLayer), after a half RGBA beauty unless
    beauty=False. display: (x, y, width, height) of the display window (default: data window)."""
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
                types.append(oiio.TypeDesc(L.id_type))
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


def write_parts(path, built):
    """Write [(spec, pixels)] as one file (several parts when more than one)."""
    path = str(path)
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


def write_exr(path, parts, **_):
    """parts: list of dicts with the keywords of crypto_part (layers, width, height, ...)."""
    write_parts(path, [crypto_part(**p) for p in parts])
    return path


def write_noise_layer(path, names=2000, size=(1024, 768), depth=6, seed=11):
    """A layer of random ids over `names` names obj0.. (every rank of every pixel drawn
    uniformly, coverage 1/depth each), uncompressed: a kernel's worst case, for timing."""
    rng = np.random.default_rng(seed)
    labels = [f"obj{i}" for i in range(names)]
    bits = np.array([hash_name(n) for n in labels], dtype=np.uint32)
    w, h = size
    ids = bits[rng.integers(0, len(bits), size=(h, w, depth))]
    cov = np.full((h, w, depth), 1.0 / depth, dtype=np.float32)
    write_crypto_exr(path, ids, cov, manifest={n: f"{b:08x}" for n, b in zip(labels, bits)},
                     extra_attributes={"compression": "none"})
    return path


def write_crypto_exr(path, ids, coverage, *, layer="CryptoObject", manifest=None, sidecar=None,
                     hash_name=MURMUR, id_type="float", origin=(0, 0), display=None,
                     key="0000000", extra_attributes=None):
    """Write a one-layer ranked ID-coverage EXR (no beauty channels).

    ids: (h, w, depth) uint32 id bits; coverage: (h, w, depth) float32. Channels
    `<layer>NN.R/G/B/A` (the last group RG only for odd depth). manifest: {name: "%08x"} stored
    inline; sidecar: a manif_file value to store instead. id_type "half" writes a corrupt file.
    display: (x0, y0, x1, y1), default the data window.
    """
    L = CryptoLayer(layer, ids, coverage, hash_kind=hash_name, id_type=id_type, key=key,
                    manifest=None if manifest is None else json.dumps(manifest), sidecar=sidecar)
    h, w, _ = L.ids.shape
    if display is None:
        display = (origin[0], origin[1], origin[0] + w, origin[1] + h)
    window = (display[0], display[1], display[2] - display[0], display[3] - display[1])
    write_exr(path, [dict(layers=[L], width=w, height=h, origin=origin, display=window,
                          beauty=False, extra=extra_attributes)])
    return Path(path)


def crypto_pixels(h, w, ranks, layer="CryptoObject"):
    """Rank channels for `ranks` = [(id_bits (h, w) uint32, coverage (h, w))]: returns
    (pixels, channel names) of `layer`, for write_channels."""
    cols, names = [], []
    for k, (ids, cov) in enumerate(ranks):
        nn, (ic, cc) = k // 2, (("R", "G") if k % 2 == 0 else ("B", "A"))
        cols += [np.asarray(ids, dtype=np.uint32).view(np.float32), np.asarray(cov, dtype=np.float32)]
        names += [f"{layer}{nn:02d}.{ic}", f"{layer}{nn:02d}.{cc}"]
    return np.stack(cols, axis=-1), names


def write_channels(path, pixels, channels, attrs=None, fmt="float", window=None, full=None):
    """An EXR of arbitrary channels (h, w, c), every channel of pixel type `fmt`. window: data
    window origin (x, y); full: display window (x, y, width, height); attrs: header attributes."""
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
    write_parts(path, [(spec, pixels)])
    return Path(path)
