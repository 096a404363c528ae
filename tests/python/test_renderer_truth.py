# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Truth made outside idmatte: the renderer's own preview channels in the V-Ray sample.

The fixture written by V-Ray (header `vrayInfo/vrayversion`: "V-Ray for Maya 3.60.05") is
cornellBox_CryptoWildcard.{0001,0002}.exr. Beside the ranks `uCryptoWildcard00..02` it carries
V-Ray's preview `uCryptoWildcard.R/G/B/A`. Measured on both frames, V-Ray's preview is

    .R = the id as a float (coverage-weighted), .G = keyable R, .B = keyable G, .A = 0

that is FORMAT.md's keyable image with its channels rotated (id first, where the keyable has it
last in B). It is NOT bit-identical to the keyable idmatte computes from the ranks, and cannot
be: V-Ray accumulated its preview itself, with its own float32 rounding, separately from the
coverage it stored. The evidence (test_vray_preview_carries_its_own_rounding):

- at pixels holding one id with coverage exactly 1.0, V-Ray's .R differs from that very id in
  the rank channel (which equals the manifest's) for 3 of the 7 ids, by +1 ulp;
- the offset in each channel is the same at every such pixel of an id (e.g. id c1fa3f1f: .R and
  .G +1 ulp in all 29301 pixels of frame 1), so it is rounding of a fixed per-sample sum, not
  noise: summing three samples of weight float32(1/3) in float32 reproduces all 21 per-id
  offsets (7 ids x 3 channels) exactly, and that sum of weights is exactly 1.0, the stored
  coverage.

So a keyable that follows FORMAT.md (one product coverage x colour per rank) differs from V-Ray's
by the renderer's rounding: at most 2 ulp per channel, which is what
test_keyable_matches_vray_preview asserts, with the fraction of bit-identical pixels printed.
Arnold's previews in the other fixtures (`crypto_asset.R/G/B`, `special_chars.red/...`) are
Gaussian-filtered colours (half floats in multichannel.exr) and are not used as truth.
"""

import numpy as np
import OpenImageIO as oiio
import pytest

import idmatte_paths
import idmatte_reference as truth

MAX_ULP = 2  # the renderer's own float32 rounding, measured: see the module docstring


def _vray_files():
    out = []
    for path in sorted(idmatte_paths.psyop().glob("*.exr")):
        spec = oiio.ImageInput.open(str(path)).spec()
        if spec.getattribute("vrayInfo/vrayversion"):
            out.append(path)
    return out


VRAY = _vray_files()


def _read(path):
    inp = oiio.ImageInput.open(str(path))
    spec = inp.spec()
    px = inp.read_image(0, 0, 0, spec.nchannels, "float")
    inp.close()
    return spec, px, list(spec.channelnames)


def _bits(a):
    return np.ascontiguousarray(a, dtype=np.float32).view(np.uint32)


def _ulps(a, b):
    """Distance in float32 ulps (ordered integer difference, signs handled)."""
    def ordered(x):
        u = _bits(x).astype(np.int64)
        return np.where(u >= 0x80000000, 0x80000000 - u, u)
    return np.abs(ordered(a) - ordered(b))


def _layer(path):
    ts = list(truth.truth_layers(str(path)))
    assert len(ts) == 1, path
    return ts[0]


def _preview(path, layer):
    spec, px, names = _read(path)
    return {c: px[..., names.index(f"{layer}.{c}")] for c in "RGBA"}


def test_vray_sample_found_by_its_header():
    assert [p.name for p in VRAY] == ["cornellBox_CryptoWildcard.0001.exr",
                                      "cornellBox_CryptoWildcard.0002.exr"]
    for path in VRAY:
        spec = oiio.ImageInput.open(str(path)).spec()
        t = _layer(path)
        for c in "RGBA":
            assert spec.channelindex(f"{t.name}.{c}") >= 0, (path, c)


@pytest.mark.parametrize("path", VRAY, ids=[p.name for p in VRAY])
def test_keyable_matches_vray_preview(path):
    import idmatte

    t = _layer(path)
    k = idmatte.open(str(path)).layer(t.name).keyable()
    v = _preview(path, t.name)
    assert k.shape[:2] == v["R"].shape
    # idmatte's R, G against V-Ray's G, B: equal up to the renderer's rounding.
    for name, mine, theirs in (("R", k[..., 0], v["G"]), ("G", k[..., 1], v["B"])):
        d = _ulps(mine, theirs)
        assert d.max() <= MAX_ULP, f"{path.name}: keyable {name}: {d.max()} ulp"
        print(f"{path.name}: keyable {name}: bit-identical {np.mean(d == 0):.1%}, "
              f"<= 1 ulp {np.mean(d <= 1):.2%}")
    # Where nothing is covered both are exactly 0; V-Ray's alpha is 0 everywhere.
    empty = t.coverage.sum(axis=2) == 0
    assert not (k[..., 0][empty].any() or v["G"][empty].any() or v["B"][empty].any())
    assert not v["A"].any()
    # idmatte's B is the rank-0 id, bit-exact; V-Ray's R is that id weighted by its coverage:
    # where one id covers the pixel fully they agree up to the same rounding.
    full = (t.coverage[..., 0] == 1) & (t.coverage[..., 1:].sum(axis=2) == 0)
    assert full.mean() > 0.5
    assert np.array_equal(_bits(k[..., 2]), t.ids[..., 0])
    assert _ulps(k[..., 2][full], v["R"][full]).max() <= MAX_ULP


def _keyable_colour(u):
    """FORMAT.md "Keyable image": the id colour (c1, c2) of id bits u, as float32."""
    return (np.float32(((u << 8) & 0xFFFFFFFF) / 4294967295.0),
            np.float32(((u << 16) & 0xFFFFFFFF) / 4294967295.0))


def _three_sample_sum(x):
    """x accumulated as three samples of weight float32(1/3) in float32."""
    w = np.float32(1) / np.float32(3)
    s = np.float32(0)
    for _ in range(3):
        s = np.float32(s + np.float32(np.float32(x) * w))
    return s


@pytest.mark.parametrize("path", VRAY, ids=[p.name for p in VRAY])
def test_vray_preview_carries_its_own_rounding(path):
    t = _layer(path)
    v = _preview(path, t.name)
    manifest_ids = set(t.manifest().values())
    full = (t.coverage[..., 0] == 1) & (t.coverage[..., 1:].sum(axis=2) == 0)
    ids = np.unique(t.ids[..., 0][full])
    assert set(ids.tolist()) <= manifest_ids  # the stored ids are the manifest's
    moved_r = 0
    for u in ids:
        at = full & (t.ids[..., 0] == u)
        c1, c2 = _keyable_colour(int(u))
        x = np.array([u], np.uint32).view(np.float32)[0]
        for want, theirs in ((x, v["R"]), (c1, v["G"]), (c2, v["B"])):
            off = (_bits(theirs[at]).astype(np.int64) - int(_bits(np.float32(want))[()]))
            # One offset per id and channel at every fully covered pixel: fixed rounding.
            assert len(np.unique(off)) == 1, (hex(int(u)), np.unique(off))
            # ... and it is that of three float32(1/3)-weighted samples summed in float32.
            model = int(_bits(_three_sample_sum(want))[()]) - int(_bits(np.float32(want))[()])
            assert off[0] == model, (hex(int(u)), off[0], model)
        moved_r += int(_bits(v["R"][at])[0]) != int(u)
    # V-Ray's preview is not a function of the ranks it stored: its R is not the id itself.
    assert moved_r >= 1
    w = np.float32(1) / np.float32(3)
    assert np.float32(np.float32(w + w) + w) == np.float32(1)  # the stored coverage, exactly
