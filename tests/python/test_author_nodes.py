# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The authoring nodes CryptoMerge and Encrypt: CryptoNodes whose layer equals the core's
merge() / Layer.encrypt() (every name's matte, bit for bit), so that Keyer, Keyable, Preview
and Decrypt downstream see it; regions, frames and bad inputs. The truth of merge and encrypt
themselves (against the sampler and numpy over raw channels) is in test_author.py: here the
nodes are checked against those tested functions and against an independent read of what
they write."""

import json

import numpy as np
import pytest

import holdout_scene
import idmatte
from idmatte import nodes
from idmatte_reference import hash_name, matte_of_ids, read_image, read_layer_truth


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    folder = tmp_path_factory.mktemp("author_nodes")
    paths = {}
    for key, scene in (("full", holdout_scene.SCENE), ("no_fg", holdout_scene.with_holdouts("fg")),
                       ("no_bg", holdout_scene.with_holdouts("bg")),
                       ("held", holdout_scene.with_holdouts("fg3"))):
        paths[key] = folder / f"{key}.exr"
        idmatte.render(scene, str(paths[key]))
    return paths


def layer(path, name="CryptoObject"):
    return idmatte.open(str(path)).layer(name)


def source(path, name="CryptoObject"):
    return nodes.CryptoSource(file=str(path), layer=name)


def every_entry(L):
    return [idmatte.escape_name(n) for n in L.manifest] + ["<0>"]


@pytest.mark.parametrize("params", [
    {"mode": "plus"},
    {"mode": "over", "depth": 12, "drop_a": "fg*, bg0", "drop_b": "bg2"},
])
def test_crypto_merge_layer_equals_merge_bit_for_bit(renders, params):
    a, b = renders["full"], renders["no_fg"]
    node = nodes.CryptoMerge(source(a), source(b), **params)
    core = idmatte.merge(layer(a), layer(b), mode=params["mode"], depth=params.get("depth"),
                         drop_a=params.get("drop_a"), drop_b=params.get("drop_b"))
    mine = node.crypto_layer()
    assert mine.manifest == core.manifest and mine.depth == core.depth
    for entry in every_entry(core):
        assert np.array_equal(mine.matte(entry).view(np.uint32), core.matte(entry).view(np.uint32)), entry
        # A Keyer downstream keys the merged layer.
        key = nodes.Keyer(node, matte_list=entry, output="matte_only").evaluate()
        assert np.array_equal(key[:, :, 3], core.matte(entry)), entry


def test_crypto_merge_beauty_and_the_kernels_downstream(renders):
    node = nodes.CryptoMerge(source(renders["no_fg"]), source(renders["no_bg"]), mode="plus")
    a, _ = read_image(renders["no_fg"])
    b, _ = read_image(renders["no_bg"])
    assert np.abs(node.evaluate() - (a[:, :, :4] + b[:, :, :4])).max() <= 1e-6
    merged = idmatte.merge(layer(renders["no_fg"]), layer(renders["no_bg"]), mode="plus")
    assert np.array_equal(nodes.Keyable(node).evaluate()[:, :, :3], merged.keyable())
    assert np.array_equal(nodes.Preview(node, mode="edges").evaluate()[:, :, :3],
                          merged.preview("edges"))
    dec = nodes.Decrypt(node).evaluate_imagebuf()
    names = json.loads(dec.spec().getattribute("idmatte/channel_names"))
    core = merged.decrypt()
    pixels = dec.get_pixels()
    for c, channel in enumerate(dec.spec().channelnames):
        assert np.array_equal(pixels[:, :, c], core[names[channel]]), channel


def test_a_region_is_the_crop_of_the_whole(renders):
    node = nodes.CryptoMerge(source(renders["no_fg"]), source(renders["no_bg"]), mode="plus")
    key = nodes.Keyer(node, matte_list="fg*, bg2")
    whole = key.evaluate()
    roi = (10, 5, 40, 30)
    part = key.evaluate(nodes.Context(roi=roi))
    assert np.array_equal(part, whole[5:30, 10:40])
    assert key.layout(nodes.Context(roi=roi))["data_window"] == roi
    assert node.layout()["data_window"] == (0, 0, 64, 48)
    assert np.array_equal(node.evaluate(nodes.Context(roi=roi)), node.evaluate()[5:30, 10:40])


def test_encrypt_then_keyer_equals_layer_encrypt(renders):
    full = source(renders["full"])
    matte = nodes.Keyer(full, matte_list="fg3", output="matte_only", name="fg3")
    enc = nodes.Encrypt(source(renders["held"]), matte, mode="plus")  # name: the matte node's
    core = layer(renders["held"]).encrypt("fg3", layer(renders["full"]).matte("fg3"), mode="plus")
    assert enc.crypto_layer().manifest == core.manifest
    for entry in every_entry(core):
        key = nodes.Keyer(enc, matte_list=entry).evaluate()
        assert np.array_equal(key[:, :, 3], core.matte(entry)), entry
    # The full render's mattes again, as the sampler's truth says.
    ids, cov = read_layer_truth(renders["full"], "CryptoObject")
    for name in holdout_scene.NAMES:
        got = nodes.Keyer(enc, matte_list=name).evaluate()[:, :, 3]
        assert np.abs(got - matte_of_ids(ids, cov, {hash_name(name)})).max() <= 1e-6, name
    # The image is the source's beauty.
    assert np.array_equal(enc.evaluate(), source(renders["held"]).evaluate())


@pytest.mark.parametrize("mode", ["over", "under"])
def test_encrypt_modes_and_channel(renders, mode):
    full = source(renders["full"])
    matte = nodes.Keyer(full, matte_list="bg*", output="matte_only")
    enc = nodes.Encrypt(full, matte, name="roto", mode=mode, channel="R")
    core = layer(renders["full"]).encrypt("roto", layer(renders["full"]).matte("bg*"), mode=mode)
    for entry in ("roto", "fg1", "bg2", "<0>"):
        assert np.array_equal(nodes.Keyer(enc, matte_list=entry).evaluate()[:, :, 3],
                              core.matte(entry)), entry


def test_frames_are_contexts(renders, tmp_path):
    # Frame 1 and 2 of a sequence are two layers; the node holds no frame of its own.
    for frame, key in ((1, "no_fg"), (2, "full")):
        (tmp_path / f"a.{frame:04d}.exr").write_bytes(renders[key].read_bytes())
    node = nodes.CryptoMerge(source(tmp_path / "a.####.exr"), source(renders["no_bg"]),
                             mode="plus")
    key = nodes.Keyer(node, matte_list="fg1")
    for frame, name in ((1, "no_fg"), (2, "full"), (1, "no_fg")):
        core = idmatte.merge(layer(renders[name]), layer(renders["no_bg"]), mode="plus")
        got = key.evaluate(nodes.Context(frame=frame))[:, :, 3]
        assert np.array_equal(got, core.matte("fg1")), frame


def test_graph_json_round_trip(renders, tmp_path):
    g = nodes.Graph.from_dict({
        "version": 1,
        "nodes": [
            {"name": "fg", "type": "CryptoSource", "params": {"file": str(renders["no_fg"]),
                                                              "layer": "CryptoObject"}},
            {"name": "bg", "type": "CryptoSource", "params": {"file": str(renders["no_bg"]),
                                                              "layer": "CryptoObject"}},
            {"name": "merge", "type": "CryptoMerge", "inputs": {"a": "fg", "b": "bg"},
             "params": {"mode": "plus", "depth": 8}},
            {"name": "roto", "type": "Keyer", "inputs": {"source": "fg"},
             "params": {"matte_list": "bg0", "output": "matte_only"}},
            {"name": "enc", "type": "Encrypt", "inputs": {"source": "merge", "matte": "roto"},
             "params": {"name": "roto_bg0", "mode": "over"}},
            {"name": "key", "type": "Keyer", "inputs": {"source": "enc"},
             "params": {"matte_list": "roto_bg0"}},
        ],
        "output": "key"})
    assert isinstance(g["merge"], nodes.CryptoMerge) and isinstance(g["enc"], nodes.Encrypt)
    path = tmp_path / "g.json"
    g.save(path)
    again = nodes.Graph.load(path)
    assert again.to_dict() == g.to_dict()
    assert again["merge"].params["depth"] == 8
    roto = layer(renders["no_fg"]).matte("bg0")
    assert np.array_equal(again.evaluate()[:, :, 3], roto)


def test_bad_inputs_are_usage_errors_naming_the_node(renders):
    with pytest.raises(idmatte.UsageError, match="merge: input 'b' is not connected"):
        nodes.CryptoMerge(source(renders["full"]), name="merge").evaluate()
    with pytest.raises(idmatte.UsageError, match="merge.mode: unknown merge mode 'sideways'"):
        nodes.CryptoMerge(name="merge", mode="sideways")
    with pytest.raises(idmatte.UsageError, match="enc.mode: unknown encrypt mode 'beside'"):
        nodes.Encrypt(node_name="enc", mode="beside")
    with pytest.raises(idmatte.UsageError, match="merge.depth: depth -1 must be >= 1"):
        nodes.CryptoMerge(name="merge", depth=-1)
    with pytest.raises(idmatte.UsageError, match="merge.drop_a"):
        nodes.CryptoMerge(name="merge", drop_a='"unclosed')
    full = source(renders["full"])
    keyable = nodes.Keyable(full)
    with pytest.raises(idmatte.UsageError, match="merge: input 'a' must be a crypto node .* not a Keyable"):
        nodes.CryptoMerge(keyable, full, name="merge").evaluate()
    unnamed = nodes.Encrypt(full, nodes.Keyer(full, matte_list="fg1"), mode="plus")
    with pytest.raises(idmatte.UsageError, match="name: is empty and the matte node has no name"):
        unnamed.evaluate()


def test_name_collision_names_the_node_and_both_names(renders, crypto_exr):
    ids = np.zeros((48, 64, 2), np.uint32)
    cov = np.zeros((48, 64, 2), np.float32)
    taken = crypto_exr("taken.exr", ids, cov, manifest={"not_fg1": f"{hash_name('fg1'):08x}"})
    src = source(taken)
    enc = nodes.Encrypt(src, nodes.Keyer(src, output="matte_only"), name="fg1", mode="plus",
                        node_name="enc")
    with pytest.raises(idmatte.UsageError, match="^enc: .*name collision: 'fg1' .* 'not_fg1'"):
        enc.evaluate()
    with pytest.raises(idmatte.UsageError, match="^enc: .*name collision"):
        nodes.Keyer(enc, matte_list="fg1").evaluate()


def test_graph_output_written_with_o_reads_back_as_the_node_layer(renders, tmp_path, build_dir):
    import subprocess
    graph = {
        "version": 1,
        "nodes": [
            {"name": "fg", "type": "CryptoSource", "params": {"file": str(renders["full"]),
                                                              "layer": "CryptoMaterial"}},
            {"name": "bg", "type": "CryptoSource", "params": {"file": str(renders["no_fg"]),
                                                              "layer": "CryptoMaterial"}},
            {"name": "merge", "type": "CryptoMerge", "inputs": {"a": "fg", "b": "bg"},
             "params": {"drop_a": "m1", "depth": 4}},
            {"name": "roto", "type": "Keyer", "inputs": {"source": "fg"},
             "params": {"matte_list": "m2", "output": "matte_only"}},
            {"name": "enc", "type": "Encrypt", "inputs": {"source": "merge", "matte": "roto"},
             "params": {"name": "roto_m2", "mode": "under"}},
        ],
        "output": "enc"}
    path = tmp_path / "g.json"
    path.write_text(json.dumps(graph))
    out = tmp_path / "enc.exr"
    p = subprocess.run([str(build_dir / "bin" / "idmatte"), "--graph", str(path), "-o", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    mine = nodes.Graph.load(path)["enc"].crypto_layer()
    ids, cov = read_layer_truth(out, "CryptoMaterial")  # the written file, read independently
    mids, mcov = mine.ranks()
    assert np.array_equal(ids, mids) and np.array_equal(cov.view(np.uint32), mcov.view(np.uint32))
    assert idmatte.open(str(out)).layer("CryptoMaterial").manifest == mine.manifest
    pixels, spec = read_image(out)
    truth = nodes.Graph.load(path)["enc"].evaluate()
    assert np.array_equal(pixels[:, :, :4], truth)
    assert spec.getattribute("idmatte/merge/max_dropped_coverage") is not None


def test_graph_sequence_writes_an_authoring_output_as_a_crypto_exr(renders, tmp_path):
    from idmatte import jobs
    for frame, key in ((1, "no_fg"), (2, "full")):
        (tmp_path / f"a.{frame:04d}.exr").write_bytes(renders[key].read_bytes())
    g = nodes.Graph([
        nodes.CryptoSource(file=str(tmp_path / "a.####.exr"), layer="CryptoObject", name="a"),
        nodes.CryptoSource(file=str(renders["no_bg"]), layer="CryptoObject", name="b")])
    merge = g.add(nodes.CryptoMerge(g["a"], g["b"], mode="plus", name="merge"))
    g.output = "merge"
    report = jobs.graph_sequence(g, [1, 2], str(tmp_path / "m.####.exr"))
    assert [r.status for r in report] == ["written", "written"], list(report)
    for frame in (1, 2):
        ids, cov = read_layer_truth(tmp_path / f"m.{frame:04d}.exr", "CryptoObject")
        mids, mcov = merge.crypto_layer(nodes.Context(frame=frame)).ranks()
        assert np.array_equal(ids, mids) and np.array_equal(cov.view(np.uint32), mcov.view(np.uint32))
