# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The rank decoder against an independent reader (tests/support/idmatte_reference.py, numpy
over OpenImageIO's Python module): whole-window and windowed decodes of scanline, tiled,
multi-part, offset-data-window and odd-depth files, bit for bit; and the shared cache on a file
re-rendered at the same path."""

import numpy as np
import pytest

import idmatte
from idmatte import nodes
import idmatte_reference as truth


def random_layer(name, w, h, depth, seed):
    rng = np.random.default_rng(seed)
    pool = np.array([0] + [truth.hash_name("%s%d" % (name, i)) for i in range(12)], np.uint32)
    ids = pool[rng.integers(0, len(pool), size=(h, w, depth))]
    cov = rng.uniform(-0.2, 1.0, size=(h, w, depth)).astype(np.float32)
    return truth.CryptoLayer(name, ids, cov)


CASES = {
    "scanline_offset_odd": [dict(layers=[random_layer("CryptoObject", 61, 133, 3, 1)],
                                 width=61, height=133, origin=(-5, 9), display=(0, 0, 80, 150))],
    "tiled_offset": [dict(layers=[random_layer("CryptoObject", 70, 45, 6, 2)], width=70,
                          height=45, origin=(4, -3), tiled=(16, 16), display=(0, 0, 80, 50))],
    "piz_depth1": [dict(layers=[random_layer("CryptoObject", 40, 100, 1, 3)], width=40,
                        height=100, compression="piz")],
    "multipart": [dict(layers=[random_layer("CryptoMaterial", 30, 70, 4, 4)], width=30,
                       height=70, display=(0, 0, 40, 80)),
                  dict(layers=[random_layer("CryptoObject", 36, 72, 5, 5)], width=36,
                       height=72, origin=(2, 3), display=(0, 0, 40, 80))],
}

WINDOWS = [lambda x0, y0, w, h: (x0, y0, x0 + 1, y0 + 1),
           lambda x0, y0, w, h: (x0 + w // 3, y0, x0 + w // 3 + 1, y0 + h),
           lambda x0, y0, w, h: (x0, y0 + h // 2, x0 + w, y0 + h // 2 + 7),
           lambda x0, y0, w, h: (x0 + 3, y0 + 60, x0 + w - 2, y0 + 70),
           lambda x0, y0, w, h: (x0 - 20, y0 - 20, x0 + w // 2, y0 + h // 2)]


@pytest.mark.parametrize("case", sorted(CASES))
def test_decode_equals_independent_reader(tmp_path, case):
    path = str(tmp_path / (case + ".exr"))
    truth.write_exr(path, CASES[case])
    f = idmatte.open(path)
    for t in truth.truth_layers(path):
        layer = f.layer(t.name)
        ids, cov = layer.ranks()
        np.testing.assert_array_equal(ids, t.ids)
        assert cov.tobytes() == t.coverage.tobytes()
        x0, y0, w, h = t.data_window
        for make in WINDOWS:
            idmatte.clear_cache()  # the window is decoded, not cropped from the cached whole
            wx0, wy0, wx1, wy1 = make(x0, y0, w, h)
            cx0, cy0 = max(wx0, x0), max(wy0, y0)
            cx1, cy1 = min(wx1, x0 + w), min(wy1, y0 + h)
            if cx1 <= cx0 or cy1 <= cy0:
                continue
            wids, wcov = layer.ranks(window=(wx0, wy0, wx1, wy1))
            assert idmatte.cache_stats()["decodes"] == 1
            want = np.s_[cy0 - y0:cy1 - y0, cx0 - x0:cx1 - x0]
            np.testing.assert_array_equal(wids, t.ids[want])
            assert wcov.tobytes() == np.ascontiguousarray(t.coverage[want]).tobytes()


def scene(x0):
    return {"version": 1, "width": 48, "height": 24, "samples": 4,
            "objects": [{"name": "thing", "shape": {"type": "rect", "min": [x0, 0],
                                                    "max": [x0 + 16, 24]}}]}


def test_re_rendered_file_gives_the_new_matte(tmp_path):
    path = str(tmp_path / "shot.exr")
    mattes = []
    for x0 in (0, 30):
        idmatte.render(scene(x0), path)
        f = idmatte.open(path)
        again = idmatte.open(path)
        assert again is not None
        m = f.layer("CryptoObject").matte("thing")
        t = next(t for t in truth.truth_layers(path) if t.name == "CryptoObject")
        np.testing.assert_array_equal(
            np.asarray(m).reshape(24, 48),
            t.matte_of_ids({truth.hash_name("thing")}))
        mattes.append(np.asarray(m).reshape(24, 48))
    assert not np.array_equal(mattes[0], mattes[1])


def test_cache_stats_and_limit():
    stats = idmatte.cache_stats()
    # The ranks cache's own counters (manifests counted apart), and the node result cache
    # reported beside them.
    assert set(stats) == {"decodes", "hits", "evictions", "manifest_parses", "manifest_hits",
                          "bytes", "max_bytes", "results"}
    assert stats["results"] == nodes.cache_stats()
    saved = stats["max_bytes"]
    try:
        idmatte.set_cache_limit(0)
        assert idmatte.cache_stats()["bytes"] == 0
        assert idmatte.cache_stats()["max_bytes"] == 0
    finally:
        idmatte.set_cache_limit(saved)
