# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Small builders of ranked ID-coverage (Cryptomatte) EXRs for the reliability corpus and the
fuzz seeds (make_corpus.py, tests/fuzz/make_seeds.py). Independent of idmatte: the hash, the
layout and the writer are the shared reference (tests/support/idmatte_reference.py, written
from FORMAT.md), re-exported here for the generators.
"""
import os
import sys

import numpy as np

# The generators also run as plain scripts, without tests/conftest.py.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from idmatte_reference import CryptoLayer as Layer  # noqa: E402
from idmatte_reference import hash_name, id_hex, manifest_json, write_exr  # noqa: E402,F401


def simple_layer(name, names, width, height, depth=6, seed=0, **kw):
    """A layer whose pixels hold the given names' ids with random coverages summing to 1, ranks
    sorted by coverage (except where the caller shuffles)."""
    rng = np.random.default_rng(seed)
    bits = np.array([hash_name(n, kw.get("hash_kind", "MurmurHash3_32")) for n in names], np.uint32)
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
