# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Authoring from Python: merge, Layer.encrypt, write_layers, pack.

Truth: the sampler renders the full scene and its holdout-split halves (the same samples
whichever objects are held out), and the formulas are evaluated here in numpy over the inputs'
ranks as an independent reader decodes them (idmatte_reference: OpenImageIO's Python module
over the raw channels). That reader is also the outside reader of the written files: the
cryptomatte-api package is installed by the benchmark into its own venv, not in the tests."""

import numpy as np
import pytest

import holdout_scene
import idmatte
from idmatte_reference import hash_name, matte_of_ids, read_image, read_layer_truth


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    """Paths of the full render and the two holdout-split ones."""
    folder = tmp_path_factory.mktemp("author")
    paths = {}
    for key, scene in (("full", holdout_scene.SCENE), ("no_fg", holdout_scene.with_holdouts("fg")),
                       ("no_bg", holdout_scene.with_holdouts("bg"))):
        paths[key] = folder / f"{key}.exr"
        idmatte.render(scene, str(paths[key]))
    return paths


def layer(path, name="CryptoObject"):
    return idmatte.open(str(path)).layer(name)


def pairs(ids, cov):
    """Per pixel {id: coverage} without the null id, as dense arrays per id."""
    out = {}
    for i in np.unique(ids):
        if i != 0:
            out[int(i)] = matte_of_ids(ids, cov, {int(i)}).astype(np.float64)
    return out


def test_plus_of_holdout_renders_is_the_full_render(renders, tmp_path):
    for name in ("CryptoObject", "CryptoMaterial", "CryptoAsset"):
        merged = idmatte.merge(layer(renders["no_fg"], name), layer(renders["no_bg"], name),
                               mode="plus")
        full = layer(renders["full"], name)
        ids, cov = read_layer_truth(renders["full"], name)
        for entry in full.manifest:
            truth = matte_of_ids(ids, cov, {hash_name(entry)})
            assert np.abs(merged.matte(idmatte.escape_name(entry)) - truth).max() <= 1e-6, entry
    # The beauty adds up too (premultiplied): what the CLI's merge writes with the layers.
    a, _ = read_image(renders["no_fg"])
    b, _ = read_image(renders["no_bg"])
    f, _ = read_image(renders["full"])
    assert np.abs(a[:, :, :4] + b[:, :, :4] - f[:, :, :4]).max() <= 1e-6


def test_over_is_its_formula_over_the_raw_ranks(renders, tmp_path):
    # Over of the two halves the other way round: the bg-only render over the fg-only one.
    a_path, b_path = renders["no_fg"], renders["no_bg"]
    merged = idmatte.merge(layer(a_path), layer(b_path), depth=12)
    out = tmp_path / "over.exr"
    idmatte.write_layers(out, [merged])
    ia, ca = read_layer_truth(a_path, "CryptoObject")
    ib, cb = read_layer_truth(b_path, "CryptoObject")
    im, cm = read_layer_truth(out, "CryptoObject")  # the written file, read independently
    pa, pb, pm = pairs(ia, ca), pairs(ib, cb), pairs(im, cm)
    alpha = np.clip(sum(pa.values()), 0, 1)
    zero = np.zeros(ia.shape[:2])
    for i in set(pa) | set(pb):
        expected = pa.get(i, zero) + (1 - alpha) * pb.get(i, zero)
        assert np.abs(pm.get(i, zero) - expected).max() <= 1e-6, hex(i)
    assert set(pm) <= set(pa) | set(pb)


def test_drop_removes_exactly_the_listed_ids(renders):
    a, b = layer(renders["full"]), layer(renders["no_fg"])
    merged = idmatte.merge(a, b, drop_a="fg*, bg0", drop_b=["bg0"], mode="plus")
    dropped = {hash_name(n) for n in holdout_scene.NAMES if n.startswith("fg") or n == "bg0"}
    ids, cov = merged.ranks()
    assert not np.isin(ids, np.array(sorted(dropped), dtype=np.uint32)).any()
    for name in ("bg2", "bg4", "bg6"):  # the others: A's and B's coverage summed
        assert np.abs(merged.matte(name) - a.matte(name) - b.matte(name)).max() <= 1e-6
    assert not merged.matte("bg0").any()
    with pytest.warns(UserWarning, match="drop_a entry 'nothing\\*' names nothing"):
        idmatte.merge(a, b, drop_a="nothing*")


def test_encrypt_plus_of_the_held_out_matte_is_the_full_render(renders, tmp_path):
    scene = holdout_scene.with_holdouts("fg3")
    held_path = tmp_path / "held.exr"
    idmatte.render(scene, str(held_path))
    full = layer(renders["full"])
    encrypted = layer(held_path).encrypt("fg3", full.matte("fg3"), mode="plus")
    ids, cov = read_layer_truth(renders["full"], "CryptoObject")
    for name in holdout_scene.NAMES:
        truth = matte_of_ids(ids, cov, {hash_name(name)})
        assert np.abs(encrypted.matte(name) - truth).max() <= 1e-6, name
    assert encrypted.manifest["fg3"] == full.manifest["fg3"]
    # Written and read back by the outside reader, the matte of the new name is there.
    out = tmp_path / "encrypted.exr"
    idmatte.write_layers(out, [encrypted])
    ids2, cov2 = read_layer_truth(out, "CryptoObject")
    assert np.abs(matte_of_ids(ids2, cov2, {hash_name("fg3")}) - full.matte("fg3")).max() <= 1e-6


@pytest.mark.parametrize("mode", ["over", "under"])
def test_encrypt_over_and_under_are_their_formulas(renders, mode):
    base = layer(renders["full"])
    h, w = base.ranks()[0].shape[:2]
    yy, xx = np.mgrid[0:h, 0:w]
    roto = np.clip((xx - 10) / 40.0, 0, 1).astype(np.float32) * (yy < 30)
    e = base.encrypt("roto_car", roto, mode=mode, depth=11)
    ids, cov = read_layer_truth(renders["full"], "CryptoObject")
    existing = pairs(ids, cov)
    total = sum(existing.values())
    mine = roto if mode == "over" else np.maximum(0, roto * (1 - total))
    assert np.abs(e.matte("roto_car") - mine).max() <= 1e-6
    scale = 1 - roto if mode == "over" else 1
    for i, c in existing.items():
        assert np.abs(e.matte(idmatte.raw_id_entry(np.uint32(i).view(np.float32))) - scale * c).max() <= 1e-6


def test_write_layers_and_pack_read_back_independently(renders, tmp_path):
    a = layer(renders["no_fg"], "CryptoObject")
    m = layer(renders["no_bg"], "CryptoMaterial")
    beauty = idmatte.open(str(renders["full"])).beauty()
    out = tmp_path / "two.exr"
    idmatte.write_layers(out, [a, m], beauty=beauty)
    for path, name in ((renders["no_fg"], "CryptoObject"), (renders["no_bg"], "CryptoMaterial")):
        ids, cov = read_layer_truth(path, name)
        ids2, cov2 = read_layer_truth(out, name)
        assert (ids == ids2).all() and (cov.view(np.uint32) == cov2.view(np.uint32)).all()
    pixels, spec = read_image(out)
    assert np.array_equal(pixels[:, :, :4], beauty)
    assert all(spec.channelformat(i) == "float" for i in range(spec.nchannels))
    # pack: every crypto layer of the files, the first one's beauty.
    packed = tmp_path / "packed.exr"
    with pytest.raises(idmatte.UsageError, match="two layers are named 'CryptoMaterial': in .*no_fg.exr and in .*two.exr"):
        idmatte.pack([renders["no_fg"], out], packed)
    assert not packed.exists()
    idmatte.write_layers(tmp_path / "asset.exr", [layer(renders["no_fg"], "CryptoAsset")])
    idmatte.pack([out, tmp_path / "asset.exr"], packed)
    assert sorted(idmatte.open(str(packed)).layers) == ["CryptoAsset", "CryptoMaterial",
                                                        "CryptoObject"]


def test_bad_inputs_raise_one_clear_error(renders, tmp_path, crypto_exr):
    a = layer(renders["full"])
    with pytest.raises(idmatte.UsageError, match="the matte is 3x2"):
        a.encrypt("roto", np.zeros((2, 3), np.float32))
    with pytest.raises(idmatte.UsageError, match="depth 0 must be >= 1"):
        idmatte.merge(a, a, depth=0)
    with pytest.raises(idmatte.UsageError, match="unknown merge mode 'sideways'"):
        idmatte.merge(a, a, mode="sideways")
    ids = np.zeros((48, 64, 2), np.uint32)
    cov = np.zeros((48, 64, 2), np.float32)
    # A manifest that gives fg1's id to another name: encrypting "fg1" collides with it.
    taken = crypto_exr("taken.exr", ids, cov, manifest={"not_fg1": f"{hash_name('fg1'):08x}"})
    with pytest.raises(idmatte.UsageError, match="name collision: 'fg1' .* 'not_fg1'"):
        layer(taken).encrypt("fg1", np.zeros((48, 64), np.float32))
    wide = crypto_exr("wide.exr", ids, cov, display=(0, 0, 70, 48))
    with pytest.raises(idmatte.InputError, match="the display windows differ"):
        idmatte.merge(a, layer(wide))
    half = crypto_exr("half.exr", ids, cov, id_type="half")
    with pytest.raises(idmatte.FormatError, match="half"):
        idmatte.merge(a, layer(half))
    with pytest.raises(idmatte.UsageError, match="two layers are named"):
        idmatte.write_layers(tmp_path / "x.exr", [a, a])
    assert not (tmp_path / "x.exr").exists()
    with pytest.raises(idmatte.OutputError, match="refusing to overwrite the input file"):
        idmatte.write_layers(renders["full"], [layer(renders["full"], "CryptoAsset")])


@pytest.mark.parametrize("mode", ["over", "plus"])
def test_merge_beauty_is_its_formula(renders, mode):
    fg, bg = idmatte.open(str(renders["no_bg"])), idmatte.open(str(renders["no_fg"]))
    a, _ = read_image(renders["no_bg"])
    b, _ = read_image(renders["no_fg"])
    a, b = a[:, :, :4].astype(np.float64), b[:, :, :4].astype(np.float64)
    truth = a + b if mode == "plus" else a + (1 - a[:, :, 3:4]) * b
    got = idmatte.merge_beauty(fg, bg, mode=mode)
    assert got.shape == truth.shape and np.abs(got - truth).max() <= 1e-6
    # arrays work too, and a missing beauty gives the other one
    assert np.abs(idmatte.merge_beauty(fg.beauty(), bg.beauty(), mode=mode) - truth).max() <= 1e-6
    assert np.array_equal(idmatte.merge_beauty(None, bg, mode=mode), bg.beauty())
    if mode == "plus":  # the holdout halves add up to the full render's beauty
        f, _ = read_image(renders["full"])
        assert np.abs(got - f[:, :, :4]).max() <= 1e-6
    with pytest.raises(idmatte.UsageError, match="unknown merge mode 'x'"):
        idmatte.merge_beauty(fg, bg, mode="x")


def test_pack_without_a_rename_names_both_files(renders, tmp_path):
    with pytest.raises(idmatte.UsageError, match="two layers are named 'CryptoAsset': in .*full.exr and in .*no_fg.exr .rename one."):
        idmatte.pack([renders["full"], renders["no_fg"]], tmp_path / "x.exr")
    with pytest.raises(idmatte.Error, match="Nothing"):
        idmatte.pack([renders["full"], (renders["no_fg"], {"Nothing": "X"})], tmp_path / "x.exr")
    assert not (tmp_path / "x.exr").exists()


def test_pack_renames_layers_read_back_independently(renders, tmp_path):
    from idmatte_reference import layer_key
    out = tmp_path / "renamed.exr"
    renames = {"CryptoObject": "ObjectNoFg", "CryptoMaterial": "MaterialNoFg",
               "CryptoAsset": "AssetNoFg"}
    idmatte.pack([renders["full"], (renders["no_fg"], renames)], out)
    _, spec = read_image(out)
    for old, new in renames.items():
        ids, cov = read_layer_truth(renders["no_fg"], old)
        ids2, cov2 = read_layer_truth(out, new)
        assert (ids == ids2).all() and (cov.view(np.uint32) == cov2.view(np.uint32)).all()
        assert spec.getattribute(f"cryptomatte/{layer_key(new)}/name") == new
        assert idmatte.open(str(out)).layer(new).manifest == layer(renders["no_fg"], old).manifest
        ids3, _ = read_layer_truth(out, old)  # the first file's layer, under its own name
        assert (ids3 == read_layer_truth(renders["full"], old)[0]).all()
