# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The benchmark's own input files, written with numpy and OpenImageIO (never through idmatte).

A frame of `n` overlapping anti-aliased discs on a grid, one crypto layer "CryptoObject" of
depth 6 plus a half RGBA beauty, like a render: most pixels are covered by one disc (one rank
in use, the others 0), edges by two or three. Ids are MurmurHash3 of "obj_NNNN" with the
manifest inline. Generated in bands of rows, so a UHD frame needs a band of scratch memory.

Production-scale manifests (issue 22): with `city=N` the discs are named like a city scene's
props (/city/block_BBBB/prop_PPP/geo, visible disc i is prop i // 250 of block i % 250, so every
block shows a few) and the manifest lists N names; the pixels do not depend on N, so a 1,536-name
and a 250,000-name file differ only in their headers.
"""

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "support"))
import idmatte_reference as ref  # noqa: E402

DEPTH = 6
SIZES = {"1080p": (1920, 1080), "uhd": (3840, 2160)}


def disc_names(n, city=0):
    """The names of the `n` discs: obj_NNNN, or city props when `city` (see the module doc)."""
    if city:
        return [ref.city_name((i % 250) * 1000 + i // 250) for i in range(n)]
    return ["obj_%04d" % i for i in range(n)]


def manifest_text(n, city=0):
    """The manifest of a frame of `n` discs: their names, or `city` city names (the discs' among
    them) when city > n."""
    names = disc_names(n, city)
    if city > n:
        # The discs' names among the first `city` city names are in the manifest already.
        return ref.city_manifest_json(city, extra=[s for s in names if _city_index(s) >= city])
    return ref.manifest_json(names)


def _city_index(name):
    """The index city_name() gave `name` (/city/block_BBBB/prop_PPP/geo)."""
    _, _, block, prop, _ = name.split("/")
    return int(block[6:]) * 1000 + int(prop[5:])


def frame_ranks(width, height, n, y0, y1, names=None):
    """(ids uint32 (rows, width, DEPTH), coverage float32) of rows [y0, y1); `names` are the
    discs' names (default obj_NNNN)."""
    cols = max(1, int(math.ceil(math.sqrt(n * width / height))))
    rows = int(math.ceil(n / cols))
    cw, ch = width / cols, height / rows
    radius = 0.62 * max(cw, ch)
    ids = np.array([ref.hash_name(s) for s in (names or disc_names(n))], np.uint32)
    z = (np.arange(n) * 7919) % 101  # depth order, front = small
    ys, xs = np.mgrid[y0:y1, 0:width].astype(np.float32) + 0.5
    cx, cy = np.floor(xs / cw).astype(np.int64), np.floor(ys / ch).astype(np.int64)
    cand_cov, cand_id, cand_z = [], [], []
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            gx, gy = cx + dx, cy + dy
            valid = (gx >= 0) & (gx < cols) & (gy >= 0) & (gy < rows) & (gy * cols + gx < n)
            k = np.where(valid, gy * cols + gx, 0)
            d = np.hypot(xs - (gx + 0.5) * cw, ys - (gy + 0.5) * ch)
            a = np.clip(radius - d + 0.5, 0.0, 1.0) * valid  # one pixel of anti-aliasing
            a = np.where(k % 5 == 0, 0.6 * a, a)  # some discs are semi-transparent
            cand_cov.append(a.astype(np.float32))
            cand_id.append(ids[k])
            cand_z.append(np.where(valid, z[k], 1000))
    cov = np.stack(cand_cov, -1)
    cid = np.stack(cand_id, -1)
    order = np.argsort(np.stack(cand_z, -1), axis=-1, kind="stable")
    cov = np.take_along_axis(cov, order, -1)
    cid = np.take_along_axis(cid, order, -1)
    # Front to back "over": what each disc contributes once the ones in front took their share.
    front = np.cumprod(1.0 - cov, axis=-1)
    share = cov * np.concatenate([np.ones_like(front[..., :1]), front[..., :-1]], -1)
    rank = np.argsort(-share, axis=-1, kind="stable")[..., :DEPTH]
    share = np.take_along_axis(share, rank, -1)
    cid = np.take_along_axis(cid, rank, -1)
    cid = np.where(share > 0, cid, 0).astype(np.uint32)
    return cid, share.astype(np.float32)


def write_input(path, size="1080p", n=1536, compression="zip", tiled=False, city=0):
    """Write one input file (skipped when it exists); returns its path. `city`: see the module
    doc. `size` is a key of SIZES or (width, height)."""
    path = Path(path)
    if path.exists():
        return path
    width, height = SIZES[size] if isinstance(size, str) else size
    names = disc_names(n, city)
    ids = np.empty((height, width, DEPTH), np.uint32)
    cov = np.empty((height, width, DEPTH), np.float32)
    band = 270
    for y0 in range(0, height, band):
        y1 = min(height, y0 + band)
        ids[y0:y1], cov[y0:y1] = frame_ranks(width, height, n, y0, y1, names)
    manifest = manifest_text(n, city)
    layer = ref.CryptoLayer("CryptoObject", ids, cov, manifest=manifest)
    spec, pixels = ref.crypto_part([layer], width, height, compression=compression,
                                   tiled=(64, 64) if tiled else None)
    del ids, cov
    tmp = path.with_suffix(".tmp.exr")
    ref.write_parts(tmp, [(spec, pixels)])
    tmp.rename(path)
    return path


if __name__ == "__main__":
    import time
    t0 = time.perf_counter()
    # inputs.py OUT.exr [1080p|uhd] [discs] [city names]
    p = write_input(sys.argv[1], *(sys.argv[2:3] or ["1080p"]),
                    n=int(sys.argv[3]) if len(sys.argv) > 3 else 1536,
                    city=int(sys.argv[4]) if len(sys.argv) > 4 else 0)
    print(p, time.perf_counter() - t0)
