# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Guard of the fast paths (issue 11): every one gives what the straightforward path gives.

The straightforward path is tests/support/idmatte_reference.py: OpenImageIO's own read of the
raw channels, and the matte as a numpy sum in rank order. Checked, bit for bit, on every fixture
EXR and on synthetic files of every shape the decoder handles differently: scanline ZIP and PIZ,
tiled, multi-part, a data window off the origin inside a larger display window, odd depths, and on
a scene rendered by the sampler.

The fast paths:
- the rank decoder (Layer.ranks: OpenEXR slices straight into the interleaved ranks, with the
  private libdeflate OpenEXR when built with it), at 1 and 2 threads;
- the matte kernel's id sets (a compare against up to 8 ids, a hash table above), for
  selections of every size around that switch, with and without the null id;
- decrypt's crops and their expansion to full arrays (mattes[name]).
No timing here: bench/run_bench.py measures.
"""

import glob
import json
import os

import numpy as np
import pytest

import idmatte_reference as ref

FIXTURES = os.path.join(os.environ.get("IDMATTE_FIXTURES") or "/work/shared/fixtures", "psyop")
FIXTURE_EXRS = sorted(glob.glob(os.path.join(FIXTURES, "*.exr")))

SELECTION_SIZES = (1, 2, 7, 8, 9, 16, 100)


def _ranks(h, w, depth, n_ids, seed, zero_fraction=0.3):
    """Random ranks: ids from a small pool (so selections hit), some null ranks."""
    rng = np.random.default_rng(seed)
    pool = np.array([ref.hash_name(f"thing{i}") for i in range(n_ids)], np.uint32)
    ids = pool[rng.integers(0, n_ids, (h, w, depth))]
    cov = rng.random((h, w, depth), dtype=np.float32) * np.float32(0.7)
    cov[rng.random((h, w, depth)) < 0.1] *= np.float32(-0.25)  # negative filter lobes
    null = rng.random((h, w, depth)) < zero_fraction
    ids[null] = 0
    cov[null] = 0
    return ids, cov, {f"thing{i}": ref.id_hex(f"thing{i}") for i in range(n_ids)}


def _synthetic(tmp):
    """[(path, description)] of files the fixtures do not cover."""
    out = []

    def layer(name, depth, seed, h=45, w=70, n=150, **kw):
        ids, cov, manifest = _ranks(h, w, depth, n, seed)
        return ref.CryptoLayer(name, ids, cov, manifest=json.dumps(manifest), **kw)

    for comp in ("zip", "piz", "rle", "zips", "none"):
        p = tmp / f"scan_{comp}.exr"
        ref.write_exr(p, [dict(layers=[layer("CryptoObject", 6, 1)], width=70, height=45,
                               compression=comp)])
        out.append(p)
    p = tmp / "tiled.exr"
    ref.write_exr(p, [dict(layers=[layer("CryptoObject", 6, 2), layer("CryptoMaterial", 4, 3)],
                           width=70, height=45, tiled=(16, 16))])
    out.append(p)
    p = tmp / "multipart.exr"
    ref.write_exr(p, [dict(layers=[layer("A.CryptoObject", 2, 4)], width=70, height=45),
                      dict(layers=[layer("B.CryptoObject", 8, 5)], width=70, height=45,
                           compression="piz")])
    out.append(p)
    p = tmp / "window.exr"
    ref.write_exr(p, [dict(layers=[layer("CryptoObject", 6, 6)], width=70, height=45,
                           origin=(-13, 21), display=(0, 0, 100, 80))])
    out.append(p)
    for depth in (1, 3, 5, 7, 11):  # 11: past the kernels' unrolled depths
        p = tmp / f"odd{depth}.exr"
        ref.write_exr(p, [dict(layers=[layer("CryptoObject", depth, 10 + depth)], width=70,
                               height=45, origin=(5, 3))])
        out.append(p)
    # Written channel by channel with write_channels (no beauty, every channel float).
    ids, cov, manifest = _ranks(45, 70, 4, 30, 20)
    pixels, names = ref.crypto_pixels(45, 70, [(ids[..., k], cov[..., k]) for k in range(4)])
    spec_attrs = {"cryptomatte/0000000/name": "CryptoObject",
                  "cryptomatte/0000000/hash": ref.MURMUR,
                  "cryptomatte/0000000/conversion": "uint32_to_float32",
                  "cryptomatte/0000000/manifest": json.dumps(manifest)}
    p = tmp / "channels.exr"
    ref.write_channels(p, pixels, names, attrs=spec_attrs)
    out.append(p)
    return out


@pytest.fixture(scope="module")
def idmatte():
    import idmatte as module  # built into $IDMATTE_BUILD/python (conftest puts it on the path)

    return module


@pytest.fixture(scope="module")
def files(tmp_path_factory, demo_render):
    tmp = tmp_path_factory.mktemp("fast_paths")
    paths = [str(p) for p in _synthetic(tmp)] + FIXTURE_EXRS + [str(demo_render)]
    return paths


def _truth_layers(paths):
    out = []
    for p in paths:
        out.extend(ref.truth_layers(p))
    assert out, "no layers found"
    return out


def _open(idmatte, t):
    return idmatte.open(str(t.path)).layer(t.name)


def test_rank_decoder_is_bit_exact(idmatte, files):
    for t in _truth_layers(files):
        for nthreads in (1, 2):
            ids, cov = _open(idmatte, t).ranks(nthreads=nthreads)
            assert ids.shape == t.ids.shape, (t.path, t.name)
            assert np.array_equal(ids, t.ids), (t.path, t.name, nthreads)
            assert np.array_equal(cov.view(np.uint32), t.coverage.view(np.uint32)), \
                (t.path, t.name, nthreads)


def _selections(t):
    """Id sets of every size around the kernel's switch, drawn from the ids the layer holds."""
    present = np.unique(t.ids)
    present = present[present != 0]
    rng = np.random.default_rng(len(present))
    sets = []
    for n in SELECTION_SIZES:
        if n <= len(present):
            sets.append(set(int(i) for i in rng.choice(present, n, replace=False)))
    sets.append(set(int(i) for i in present))                # everything
    sets.append(set(int(i) for i in present[:3]) | {0})       # with the null id (a raw <0> entry)
    sets.append({0x12345678})                                 # nothing on screen
    return sets


def test_matte_kernels_match_reference(idmatte, files):
    for t in _truth_layers(files):
        L = _open(idmatte, t)
        for ids in _selections(t):
            entries = [idmatte.raw_id_entry(float(np.array([i], np.uint32).view(np.float32)[0]))
                       for i in ids]
            sel = L.select(entries)
            want = ref.matte_of_ids(t.ids, t.coverage, ids)
            for nthreads in (1, 2):
                got = L.matte(sel, nthreads=nthreads)
                assert np.array_equal(got.view(np.uint32), want.view(np.uint32)), \
                    (t.path, t.name, len(ids), nthreads)


def test_decrypt_crops_and_dense_match_reference(idmatte, files):
    """A layer's first decrypt is streamed from the file (nothing cached), the second decodes
    the ranks into the cache and decrypts them: both are the reference's mattes, bit for bit,
    each crop exactly its matte's covered part."""
    for t in _truth_layers(files):
        idmatte.clear_cache()
        L = _open(idmatte, t)
        decodes = idmatte.cache_stats()["decodes"]
        _check_decrypt(t, L.decrypt())
        assert idmatte.cache_stats()["decodes"] == decodes, (t.path, t.name, "streaming cached")
        _check_decrypt(t, L.decrypt())
        assert idmatte.cache_stats()["decodes"] == decodes + 1, (t.path, t.name, "not cached")


def _check_decrypt(t, mattes):
    manifest = t.manifest()
    for name in mattes:
        want = ref.matte_of_ids(t.ids, t.coverage, {manifest[name]})
        dense = mattes[name]
        assert dense.dtype == np.float32 and dense.shape == want.shape
        assert np.array_equal(dense, want), (t.path, t.name, name)
        crop, bbox = mattes.crop(name)
        if bbox is None:
            assert not want.any(), (t.path, t.name, name)
            continue
        x0, y0, _, _ = mattes.data_window
        bx0, by0, bx1, by1 = bbox
        inside = want[by0 - y0:by1 - y0, bx0 - x0:bx1 - x0]
        assert np.array_equal(crop, inside), (t.path, t.name, name)
        outside = want.copy()
        outside[by0 - y0:by1 - y0, bx0 - x0:bx1 - x0] = 0
        assert not outside.any(), (t.path, t.name, name)


def test_streamed_matte_matches_reference_then_caches(idmatte, files):
    """A layer's first matte is streamed from the file band by band (nothing cached); the
    second decodes the ranks into the cache; later ones re-extract. All three are the
    reference's matte, bit for bit."""
    for t in _truth_layers(files):
        idmatte.clear_cache()
        L = _open(idmatte, t)
        present = np.unique(t.ids)
        ids = {int(present[-1])}
        entry = idmatte.raw_id_entry(float(np.array(list(ids), np.uint32).view(np.float32)[0]))
        want = ref.matte_of_ids(t.ids, t.coverage, ids).view(np.uint32)
        decodes = [idmatte.cache_stats()["decodes"]]
        for _ in range(3):
            got = L.matte([entry])
            assert np.array_equal(got.view(np.uint32), want), (t.path, t.name)
            decodes.append(idmatte.cache_stats()["decodes"])
        assert decodes[1] == decodes[0], (t.path, t.name, "the first matte cached the ranks")
        assert decodes[2] == decodes[1] + 1, (t.path, t.name, "the second matte did not cache")
        assert decodes[3] == decodes[2], (t.path, t.name, "the third matte decoded again")
