# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""idmatte.nodes from Python: the Keyer's eyedropper against the sampler's ranks read back by
the independent reader, graphs (save / reload / refusal), errors and the shared cache."""

import json
import os

import numpy as np
import OpenImageIO as oiio
import pytest

import idmatte
from idmatte import nodes
from idmatte_reference import hash_name, matte_of_ids, read_layer_truth, read_manifest, \
    layer_attributes, read_image

# bunny1 with a nose in front of its body, on the ground, under an empty sky (id 0 only).
SCENE = {
    "version": 1, "width": 96, "height": 64, "samples": 16, "seed": 5, "depth": 6,
    "strip_namespaces": False,
    "objects": [
        {"name": "set:ground", "z": 10, "color": [0.2, 0.5, 0.1],
         "shape": {"type": "rect", "min": [0, 44], "max": [96, 64]}},
        {"name": "bunny1:body", "z": 5, "color": [0.8, 0.7, 0.6],
         "shape": {"type": "disc", "center": [40.5, 38], "radius": 16}},
        {"name": "bunny1:nose", "z": 4, "color": [0.9, 0.3, 0.3],
         "shape": {"type": "disc", "center": [52, 32], "radius": 5}},
    ],
}


def render(path, scene=SCENE):
    idmatte.render(scene, str(path))
    return path


@pytest.fixture
def scene_exr(tmp_path):
    return render(tmp_path / "scene.exr")


def truth(path):
    ids, cov = read_layer_truth(str(path), "CryptoObject")
    return ids, cov


def truth_matte(path, names):
    ids, cov = truth(path)
    return matte_of_ids(ids, cov, {hash_name(n) for n in names})


def assert_matte(key, path, names):
    got = key.evaluate()[:, :, 3]
    np.testing.assert_allclose(got, truth_matte(path, names), rtol=0, atol=1e-6)


# ----------------------------------------------------------------------------------------------
# Keyer


def test_pick_sequence_walks_the_list_and_the_ranks(scene_exr):
    src = nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject", name="src")
    key = nodes.Keyer(src, name="key")
    body, nose = hash_name("bunny1:body"), hash_name("bunny1:nose")
    ids, cov = truth(scene_exr)
    assert ids[38, 30, 0] == body and cov[38, 30, 0] == 1.0  # inside the body only
    assert ids[32, 52, 0] == nose

    r = key.pick(30, 38)
    assert r["found"] and r["name"] == "bunny1:body" and r["rank"] == 0
    assert key.params["matte_list"] == "bunny1:body"
    assert_matte(key, scene_exr, ["bunny1:body"])

    key.pick(52, 32)
    assert idmatte.parse_list(key.params["matte_list"]) == ["bunny1:body", "bunny1:nose"]
    assert_matte(key, scene_exr, ["bunny1:body", "bunny1:nose"])

    key.unpick(30, 38)
    assert key.params["matte_list"] == "bunny1:nose"
    assert_matte(key, scene_exr, ["bunny1:nose"])

    # An edge pixel of the nose over the body: two picks add rank 0, then rank 1.
    ys, xs = np.nonzero((ids[:, :, 0] != 0) & (ids[:, :, 1] != 0) & (cov[:, :, 1] > 0.2)
                        & np.isin(ids[:, :, 0], [body, nose]) & np.isin(ids[:, :, 1], [body, nose]))
    assert len(xs), "the scene has an edge between the nose and the body"
    x, y = int(xs[0]), int(ys[0])
    manifest = {v: k for k, v in src.manifest.items()}
    key.params["matte_list"] = ""
    first = key.pick(x, y)
    assert first["rank"] == 0 and first["id"] == f"{ids[y, x, 0]:08x}"
    second = key.pick(x, y)
    assert second["rank"] == 1 and second["id"] == f"{ids[y, x, 1]:08x}"
    names = [manifest[f"{ids[y, x, k]:08x}"] for k in (0, 1)]
    assert idmatte.parse_list(key.params["matte_list"]) == names
    assert_matte(key, scene_exr, names)
    # A third pick finds nothing new where only these two ids (and the null id) are.
    if not (set(ids[y, x]) - {0, body, nose}):
        assert not key.pick(x, y)["found"]
        assert idmatte.parse_list(key.params["matte_list"]) == names


def test_pick_on_background_changes_nothing(scene_exr):
    src = nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject")
    key = nodes.Keyer(src, matte_list="bunny1:body")
    ids, _ = truth(scene_exr)
    assert (ids[2, 2] == 0).all()  # the sky: only the null id
    fp = key.fingerprint()
    r = key.pick(2, 2)
    assert not r["found"] and r["list"] == "bunny1:body"
    assert key.params["matte_list"] == "bunny1:body" and key.fingerprint() == fp
    with pytest.raises(idmatte.Error, match="outside the image"):
        key.pick(-5, 1000)
    assert key.params["matte_list"] == "bunny1:body"
    assert not key.unpick(2, 2)["found"]


def test_pick_on_zero_coverage_rank_changes_nothing(crypto_exr):
    a, b = hash_name("a"), hash_name("b")
    ids = np.zeros((4, 4, 2), np.uint32)
    cov = np.zeros((4, 4, 2), np.float32)
    ids[..., 0], cov[..., 0] = a, 1.0
    ids[1, 1] = [b, 0]  # b ranked first with coverage 0, then the null id
    cov[1, 1] = [0.0, 1.0]
    path = crypto_exr("zero.exr", ids, cov, manifest={"a": a, "b": b})
    key = nodes.Keyer(nodes.CryptoSource(file=str(path), layer="CryptoObject"), matte_list="a")
    assert not key.pick(1, 1)["found"]
    assert key.params["matte_list"] == "a"


def test_single_selection_replaces(scene_exr):
    key = nodes.Keyer(nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject"), matte_list="bunny1:body, set:ground",
                      single_selection=True)
    key.pick(52, 32)
    assert key.params["matte_list"] == "bunny1:nose"
    key.pick(30, 38)
    assert key.params["matte_list"] == "bunny1:body"
    assert_matte(key, scene_exr, ["bunny1:body"])


def test_unpick_removes_a_raw_id_and_a_name_hashing_to_it(scene_exr):
    body = hash_name("bunny1:body")
    raw = idmatte.raw_id_entry(idmatte.id_from_hex(f"{body:08x}"))
    key = nodes.Keyer(nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject"),
                      matte_list=idmatte.format_list([raw, "bunny1:body", "bunny1:nose", "bunny*"]))
    key.unpick(30, 38)
    # Both spellings of the body go; the wildcard names no single id and stays.
    assert idmatte.parse_list(key.params["matte_list"]) == ["bunny1:nose", "bunny*"]


def test_outputs(scene_exr):
    src = nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject")
    beauty, _ = read_image(str(scene_exr))
    beauty = beauty[:, :, :4]
    m = truth_matte(scene_exr, ["bunny1:body"])
    key = nodes.Keyer(src, matte_list="bunny1:body")
    rgba = key.evaluate()
    assert rgba.shape == (64, 96, 4) and rgba.dtype == np.float32
    np.testing.assert_array_equal(rgba[:, :, :3], beauty[:, :, :3])
    key.params["output"] = "matte_only"
    np.testing.assert_allclose(key.evaluate(), np.repeat(m[:, :, None], 4, 2), atol=1e-6)
    key.params["output"] = "premult"
    out = key.evaluate()
    np.testing.assert_allclose(out[:, :, :3], beauty[:, :, :3] * m[:, :, None], atol=1e-6)
    np.testing.assert_allclose(out[:, :, 3], m, atol=1e-6)
    key.params["unpremult"] = True
    a = beauty[:, :, 3:4]
    straight = np.where(a != 0, beauty[:, :, :3] / np.where(a != 0, a, 1), beauty[:, :, :3])
    np.testing.assert_allclose(key.evaluate()[:, :, :3], straight * m[:, :, None], atol=1e-5)
    # An ROI gives exactly that window.
    assert key.evaluate((10, 20, 30, 25)).shape == (5, 20, 4)
    buf = key.evaluate_imagebuf()
    assert buf.spec().width == 96 and buf.spec().nchannels == 4


def test_reevaluations_that_reuse_the_image_stay_right(scene_exr):
    # Each result is copied and dropped, so the Keyer may reuse its image (and keep R, G, B
    # when only the list changed): every combination must still give the truth.
    src = nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject")
    key = nodes.Keyer(src)
    beauty, _ = read_image(str(scene_exr))
    rgb, a = beauty[:, :, :3], beauty[:, :, 3:4]
    straight = np.where(a != 0, rgb / np.where(a != 0, a, 1), rgb)
    steps = [("bunny1:body", False, "rgba"), ("bunny1:nose", False, "rgba"),
             ("bunny1:*", True, "rgba"), ("set:ground", True, "rgba"),
             ("bunny1:nose", False, "premult"), ("bunny1:body", False, "rgba"),
             ("bunny1:nose", False, "matte_only"), ("set:ground", False, "rgba"),
             ("bunny1:body", False, "rgba")]
    for names, unpremult, output in steps:
        key.params["matte_list"], key.params["unpremult"], key.params["output"] = \
            names, unpremult, output
        out = np.array(key.evaluate())
        m = truth_matte(scene_exr, [n.strip() for n in names.split(",")] if "*" not in names
                        else ["bunny1:body", "bunny1:nose"])
        np.testing.assert_allclose(out[:, :, 3], m, atol=1e-6, err_msg=str((names, output)))
        colour = straight if unpremult else rgb
        want = {"rgba": colour, "premult": colour * m[:, :, None],
                "matte_only": np.repeat(m[:, :, None], 3, 2)}[output]
        np.testing.assert_allclose(out[:, :, :3], want, atol=1e-5, err_msg=str((names, output)))


def test_decrypt_holds_every_name_as_a_channel(scene_exr):
    # Each channel is its name's matte (checked against the independent reader), and the
    # header maps the ASCII channel names back to the real names.
    src = nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject")
    buf = nodes.Decrypt(src).evaluate_imagebuf()
    spec = buf.spec()
    channel_names = json.loads(spec.getattribute("idmatte/channel_names"))
    assert list(channel_names) == list(spec.channelnames)
    attrs = next(a for a in layer_attributes(oiio.ImageInput.open(str(scene_exr)).spec()).values()
                 if a["name"] == "CryptoObject")
    assert sorted(channel_names.values()) == sorted(read_manifest(scene_exr, attrs))
    assert "bunny1_body" in channel_names  # ':' is no channel character
    pixels = buf.get_pixels()
    for c, (channel, name) in enumerate(channel_names.items()):
        np.testing.assert_allclose(pixels[:, :, c], truth_matte(scene_exr, [name]), rtol=0,
                                   atol=1e-6, err_msg=channel)


def test_parameter_errors_name_the_node(scene_exr):
    key = nodes.Keyer(nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject"), name="key")
    with pytest.raises(idmatte.Error, match=r"^key\.output: unknown output 'bogus'"):
        key.params["output"] = "bogus"
    with pytest.raises(idmatte.Error, match=r"^key\.matte_list: expected string"):
        key.params["matte_list"] = 3
    with pytest.raises(idmatte.Error, match=r"key\.matte_list"):
        key.params["matte_list"] = '"unclosed'
    with pytest.raises(KeyError):
        key.params["nope"] = 1
    with pytest.raises(TypeError, match="no input or parameter 'bogus'"):
        nodes.Keyer(bogus=1)
    assert key.params["output"] == "rgba"  # refused values changed nothing


def test_evaluate_errors_name_the_node(tmp_path):
    src = nodes.CryptoSource(file=str(tmp_path / "missing.exr"), name="plate")
    key = nodes.Keyer(src, name="key")
    with pytest.raises(idmatte.Error, match=r"^plate: .*missing\.exr: no such file"):
        key.evaluate()
    with pytest.raises(idmatte.Error, match=r"^key: input 'source' is not connected"):
        nodes.Keyer(name="key").evaluate()
    not_exr = tmp_path / "text.exr"
    not_exr.write_text("hello")
    src.params["file"] = str(not_exr)
    with pytest.raises(idmatte.Error, match=r"^plate: "):
        key.evaluate()


def test_manifest_override_is_read_only_from_a_regular_file(scene_exr, tmp_path):
    # The override names the ids instead of the file's own manifest.
    override = tmp_path / "names.json"
    override.write_text(json.dumps({"renamed": f"{hash_name('bunny1'):08x}"}))
    src = nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject", manifest=str(override),
                             name="plate")
    assert src.manifest == {"renamed": f"{hash_name('bunny1'):08x}"}
    # A FIFO as the override must not block the node: an error naming the node and the path.
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    src.params["manifest"] = str(fifo)
    with pytest.raises(idmatte.InputError, match=r"^plate: .*fifo\.json: manifest is missing or not a regular file"):
        src.manifest


# ----------------------------------------------------------------------------------------------
# Graph


def write_graph(folder, data):
    path = folder / "comp.json"
    path.write_text(json.dumps(data))
    return path


def comp(file="scene.exr"):
    return {
        "version": 1,
        "nodes": [
            {"name": "src", "type": "CryptoSource", "params": {"file": file, "layer": "CryptoObject"}},
            {"name": "key", "type": "Keyer", "inputs": {"source": "src"},
             "params": {"matte_list": "bunny1:*"}},
            {"name": "grade", "type": "MatteGrade", "inputs": {"image": "src", "matte": "key"},
             "params": {"transform": {"type": "exposure_contrast", "exposure": 1.0}}},
        ],
        "output": "grade",
    }


def test_graph_relative_paths_save_and_reload(tmp_path, monkeypatch):
    render(tmp_path / "scene.exr")
    g = nodes.Graph.load(write_graph(tmp_path, comp()))
    monkeypatch.chdir("/")  # relative to the graph file, not the current directory
    first = np.array(g.evaluate())
    assert first.shape == (64, 96, 4)
    g["key"].params["matte_list"] = "bunny1:nose"
    g.save(tmp_path / "saved.json")
    again = nodes.Graph.load(tmp_path / "saved.json")
    assert again.to_dict() == g.to_dict()
    np.testing.assert_array_equal(again.evaluate(), g.evaluate())
    assert not np.array_equal(again.evaluate(), first)
    np.testing.assert_array_equal(again.evaluate("key")[:, :, 3],
                                  g["key"].evaluate()[:, :, 3])
    assert isinstance(again["key"], nodes.Keyer) and again.output == "grade"


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["nodes"][1].update(type="Keyr"), r"node 'key'.*unknown type 'Keyr'"),
    (lambda d: d["nodes"][1].pop("inputs"), r"node 'key'.*input 'source' is not connected"),
    (lambda d: d["nodes"][1].update(inputs={"source": "nothing"}),
     r"node 'key'.*input 'source' names no node 'nothing'"),
    (lambda d: d["nodes"][0].update(type="Keyer", inputs={"source": "grade"}, params={}),
     r"node '(src|key|grade)'.*cycle"),
    (lambda d: d["nodes"][1]["params"].update(matte_list=7), r"key\.matte_list: expected string"),
    (lambda d: d["nodes"][2]["params"].update(transform={"type": "cdl", "slope": 1}),
     r"grade\.transform.*slope: expected 3 numbers"),
    (lambda d: d["nodes"][1]["params"].update(colour=1), r"key.*no parameter 'colour'"),
])
def test_invalid_graphs_are_refused_naming_the_node(tmp_path, edit, message):
    data = comp()
    edit(data)
    path = write_graph(tmp_path, data)
    with pytest.raises(idmatte.Error, match=message) as e:
        nodes.Graph.load(path)
    assert str(path) in str(e.value)


def test_graph_set_and_python_graph(tmp_path):
    render(tmp_path / "scene.exr")
    g = nodes.Graph.load(write_graph(tmp_path, comp()))
    g.set("key.matte_list=bunny1:nose")
    g.set('grade.transform={"type": "cdl", "slope": [1.5, 1, 1]}')
    assert g["key"].params["matte_list"] == "bunny1:nose"
    assert g["grade"].params["transform"]["slope"] == [1.5, 1, 1]
    src = nodes.CryptoSource(file=str(tmp_path / "scene.exr"), layer="CryptoObject", name="s")
    built = nodes.Graph([src, nodes.Keyer(src, name="k", matte_list="bunny1:body")], output="k")
    np.testing.assert_allclose(built.evaluate()[:, :, 3],
                               truth_matte(tmp_path / "scene.exr", ["bunny1:body"]), atol=1e-6)


# ----------------------------------------------------------------------------------------------
# Cache and recomputation


def test_a_failed_region_does_not_fail_the_next_one(scene_exr):
    # A region outside the data window fails; the whole image, asked for next with nothing
    # changed, must be computed, not answered with the cached error.
    keyable = nodes.Keyable(nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject"),
                            name="k")
    with pytest.raises(idmatte.Error, match=r"^k: .*does not overlap"):
        keyable.evaluate((500, 500, 600, 600))
    assert keyable.evaluate().shape == (64, 96, 4)
    with pytest.raises(idmatte.Error, match=r"^k: .*does not overlap"):
        keyable.evaluate((500, 500, 600, 600))  # and that region still fails


def test_two_keyers_on_one_source_decode_once(scene_exr):
    # The ranks come from the core's shared cache: the second Keyer (and a Keyable on the
    # same source) reuse the first one's decode.
    idmatte.clear_cache()
    src = nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject")
    body = nodes.Keyer(src, matte_list="bunny1:body")
    nose = nodes.Keyer(src, matte_list="bunny1:nose")
    before = idmatte.cache_stats()["decodes"]
    body.evaluate()
    after_first = idmatte.cache_stats()["decodes"]
    assert after_first > before  # the file opened and the layer decoded
    nose.evaluate()
    nodes.Keyable(src).evaluate()
    assert idmatte.cache_stats()["decodes"] == after_first
    assert_matte(nose, scene_exr, ["bunny1:nose"])
    # A second CryptoSource on the same file shares them too.
    other = nodes.Keyer(nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject"),
                        matte_list="bunny1:*")
    other.evaluate()
    assert idmatte.cache_stats()["decodes"] == after_first


def test_list_change_recomputes_only_the_keyer(scene_exr):
    src = nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject")
    key = nodes.Keyer(src, matte_list="bunny1:body")
    grade = nodes.MatteGrade(src, key, transform={"type": "cdl", "slope": [1.2, 1.0, 0.8]})
    grade.evaluate()
    counts = (src.compute_count, key.compute_count, grade.compute_count)
    grade.evaluate()
    assert (src.compute_count, key.compute_count, grade.compute_count) == counts
    grade.params["transform"] = {"type": "cdl", "slope": [1.3, 1.0, 0.8]}
    grade.evaluate()
    assert (src.compute_count, key.compute_count) == counts[:2]
    assert grade.compute_count == counts[2] + 1
    key.params["matte_list"] = "bunny1:nose"
    grade.evaluate()
    assert src.compute_count == counts[0] and key.compute_count == counts[1] + 1


def test_changed_file_on_disk_is_read_again(tmp_path):
    path = render(tmp_path / "shot.exr")
    key = nodes.Keyer(nodes.CryptoSource(file=str(path), layer="CryptoObject"), matte_list="bunny1:body")
    before = np.array(key.evaluate())
    np.testing.assert_allclose(before[:, :, 3], truth_matte(path, ["bunny1:body"]), atol=1e-6)
    moved = json.loads(json.dumps(SCENE))
    moved["objects"][1]["shape"]["center"] = [60.5, 30]
    moved["objects"][0]["color"] = [0.9, 0.1, 0.1]
    render(path, moved)
    after = key.evaluate()
    np.testing.assert_allclose(after[:, :, 3], truth_matte(path, ["bunny1:body"]), atol=1e-6)
    beauty, _ = read_image(str(path))
    np.testing.assert_array_equal(after[:, :, :3], beauty[:, :, :3])
    assert not np.array_equal(before, after)


def test_evaluate_releases_the_gil(scene_exr):
    import threading
    key = nodes.Keyer(nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject"), matte_list="bunny1:body")
    results = []
    threads = [threading.Thread(target=lambda: results.append(key.evaluate()[:, :, 3].sum()))
               for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 4 and len(set(results)) == 1


# ----------------------------------------------------------------------------------------------
# Refusals and saving (issue 19: 6, 19)


def test_matte_grade_without_a_matte_is_refused_unless_asked(scene_exr):
    # An unconnected matte used to grade the whole image silently.
    src = nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject", name="src")
    grade = nodes.MatteGrade(src, name="grade", transform={"type": "exposure_contrast",
                                                           "exposure": 1.0})
    with pytest.raises(idmatte.UsageError, match=r"^grade: input 'matte' is not connected"):
        grade.evaluate()
    graph = nodes.Graph([src, grade], output="grade")
    with pytest.raises(idmatte.UsageError, match=r"node 'grade'.*input 'matte' is not connected"):
        graph.check()
    grade.params["whole_image"] = True
    beauty, _ = read_image(str(scene_exr))
    got = grade.evaluate()
    np.testing.assert_allclose(got[..., :3], beauty[..., :3] * 2.0, rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(got[..., 3], beauty[..., 3])


def test_save_elsewhere_rewrites_relative_files(tmp_path, monkeypatch):
    render(tmp_path / "render.exr")
    monkeypatch.chdir(tmp_path)
    src = nodes.CryptoSource(file="render.exr", layer="CryptoObject", name="src")
    key = nodes.Keyer(src, name="key", matte_list="bunny1:body")
    (tmp_path / "sub").mkdir()
    nodes.Graph([src, key], output="key").save("sub/comp.json")
    saved = json.loads((tmp_path / "sub" / "comp.json").read_text())
    assert saved["nodes"][0]["params"]["file"] == "../render.exr"
    monkeypatch.chdir("/")
    again = nodes.Graph.load(tmp_path / "sub" / "comp.json")
    np.testing.assert_allclose(again.evaluate()[..., 3],
                               truth_matte(tmp_path / "render.exr", ["bunny1:body"]), atol=1e-6)
    # Saved beside its files, the path stays as it was.
    again.save(tmp_path / "same.json")
    assert json.loads((tmp_path / "same.json").read_text())["nodes"][0]["params"]["file"] \
        == "render.exr"
