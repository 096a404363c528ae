# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The node engine: contexts (frames, regions), the one shared result cache, layouts without
pixels. Mattes are checked against the sampler's ranks decoded independently (numpy), regions
against the whole image cropped, layouts against the evaluated images."""

import json
import threading

import numpy as np
import pytest

import idmatte
from idmatte import nodes
from idmatte_reference import read_image
from test_nodes import SCENE, render, scene_exr, truth_matte  # noqa: F401 (a fixture)


def moved(dx):
    scene = json.loads(json.dumps(SCENE))
    scene["objects"][1]["shape"]["center"][0] += dx
    scene["objects"][0]["color"] = [0.2 + dx / 100.0, 0.5, 0.1]
    return scene


@pytest.fixture
def shot(tmp_path):
    """Frames 1 and 2 of a sequence, bunny1:body in two places."""
    for frame, dx in ((1, 0), (2, 20)):
        render(tmp_path / f"shot.{frame:04d}.exr", moved(dx))
    return tmp_path


@pytest.fixture(autouse=True)
def fresh_cache():
    nodes.clear_cache()
    nodes.set_cache_limit(1 << 30)
    yield
    nodes.set_cache_limit(1 << 30)


def graph_of(folder):
    src = nodes.CryptoSource(file=str(folder / "shot.####.exr"), layer="CryptoObject", name="src")
    key = nodes.Keyer(src, name="key", matte_list="bunny1:body")
    grade = nodes.MatteGrade(src, key, name="grade",
                             transform={"type": "cdl", "slope": [1.5, 1.0, 0.5]})
    return nodes.Graph([src, key, grade], output="grade")


def counts(g):
    return {n: g[n].compute_count for n in g}


def test_two_frames_alternately_are_each_computed_once(shot):
    g = graph_of(shot)
    one, two = nodes.Context(frame=1), nodes.Context(frame=2)
    first = {1: np.array(g.evaluate(one, "key")), 2: np.array(g.evaluate(two, "key"))}
    for frame in (1, 2):
        np.testing.assert_allclose(first[frame][..., 3],
                                   truth_matte(shot / f"shot.{frame:04d}.exr", ["bunny1:body"]),
                                   atol=1e-6)
    assert not np.array_equal(first[1], first[2])
    after_two = counts(g)
    assert after_two["src"] == 2 and after_two["key"] == 2
    for _ in range(3):
        for frame, ctx in ((1, one), (2, two)):
            np.testing.assert_array_equal(g.evaluate(ctx, "key"), first[frame])
    assert counts(g) == after_two  # served from the cache
    assert nodes.cache_stats()["hits"] >= 6
    assert idmatte.cache_stats()["results"]["entries"] == nodes.cache_stats()["entries"]


def test_two_threads_evaluate_two_frames_of_one_graph(shot):
    g = graph_of(shot)
    alone = {}
    for frame in (1, 2):
        alone[frame] = np.array(g.evaluate(nodes.Context(frame=frame)))
    nodes.clear_cache()  # both threads compute
    got, errors = {}, []
    barrier = threading.Barrier(2)

    def run(frame):
        try:
            barrier.wait()
            for _ in range(5):
                got[frame] = np.array(g.evaluate(nodes.Context(frame=frame)))
                nodes.clear_cache()
        except Exception as e:  # reported below
            errors.append(e)

    threads = [threading.Thread(target=run, args=(f,)) for f in (1, 2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for frame in (1, 2):
        np.testing.assert_array_equal(got[frame], alone[frame])


def test_two_threads_asking_for_one_missing_result_compute_it_once(tmp_path):
    # Big enough (1024x1024, a grade over a keyer over a source) that the two requests
    # overlap: the second finds the first's compute in flight and waits for it.
    scene = json.loads(json.dumps(SCENE))
    scene.update(width=1024, height=1024, samples=1)
    for o in scene["objects"]:
        o["shape"] = {k: [c * 10 for c in v] if isinstance(v, list) else v * 10
                      for k, v in o["shape"].items() if k != "type"} | {"type": o["shape"]["type"]}
    path = render(tmp_path / "big.exr", scene)
    src = nodes.CryptoSource(file=str(path), layer="CryptoObject")
    key = nodes.Keyer(src, matte_list="bunny1:*")
    grade = nodes.MatteGrade(src, key, transform={"type": "cdl", "slope": [1.5, 1.0, 0.5]})
    alone = np.array(grade.evaluate())
    for _ in range(3):
        nodes.clear_cache()
        before = [n.compute_count for n in (src, key, grade)]
        barrier = threading.Barrier(2)
        got, errors = [None, None], []

        def run(i):
            try:
                barrier.wait()
                got[i] = np.array(grade.evaluate())
            except Exception as e:  # reported below
                errors.append(e)

        threads = [threading.Thread(target=run, args=(i,)) for i in (0, 1)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert not errors
        assert [n.compute_count - b for n, b in zip((src, key, grade), before)] == [1, 1, 1]
        for image in got:
            np.testing.assert_array_equal(image, alone)
    assert nodes.cache_stats()["waits"] >= 1  # ...at least one request waited for another's


def every_node(path):
    src = nodes.CryptoSource(file=str(path), layer="CryptoObject", name="src")
    key = nodes.Keyer(src, name="key", matte_list="bunny1:*")
    return [
        src, key,
        nodes.Keyer(src, name="only", matte_list="set:ground", output="matte_only"),
        nodes.Keyable(src, name="keyable"),
        nodes.Preview(src, name="preview", mode="edges", highlight=key),
        nodes.Decrypt(src, name="decrypt"),
        nodes.MatteGrade(src, key, name="grade", transform={"type": "cdl", "slope": [2, 1, 1]}),
        nodes.ColorConvert(src, name="convert", src="scene_linear", display="sRGB"),
        nodes.Merge(key, src, nodes.Keyer(src, matte_list="set:*"), name="merge"),
    ]


def test_layout_computes_nothing_and_equals_the_evaluated_spec(scene_exr):
    for node in every_node(scene_exr):
        for ctx in (nodes.Context(), nodes.Context(roi=(10, 5, 60, 40))):
            before = node.compute_count
            lay = node.layout(ctx)
            assert node.compute_count == before, node.name
            buf = node.evaluate_imagebuf(ctx)
            spec = buf.spec()
            assert lay["data_window"] == (spec.x, spec.y, spec.x + spec.width,
                                          spec.y + spec.height), node.name
            assert lay["display_window"] == (spec.full_x, spec.full_y,
                                             spec.full_x + spec.full_width,
                                             spec.full_y + spec.full_height), node.name
            assert lay["channels"] == list(spec.channelnames), node.name
            assert lay["format"] == "float"


def test_layout_of_a_file_reads_no_pixels(scene_exr):
    idmatte.clear_cache()
    key = nodes.Keyer(nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject"),
                      matte_list="bunny1:*")
    key.layout()
    assert idmatte.cache_stats()["bytes"] < 64 * 96 * 4  # headers only, no ranks decoded


def test_a_region_equals_the_whole_image_cropped_for_every_node(scene_exr):
    region = (13, 7, 71, 50)
    x0, y0, x1, y1 = region
    for node in every_node(scene_exr):
        whole = np.array(node.evaluate())
        nodes.clear_cache()  # the region is computed, not cut from the cached whole
        idmatte.clear_cache()
        before = node.compute_count
        part = node.evaluate(nodes.Context(roi=region))
        assert node.compute_count == before + 1, node.name
        np.testing.assert_array_equal(part, whole[y0:y1, x0:x1], err_msg=node.name)


def test_the_cache_limit_holds_and_evicts_least_recently_used(scene_exr):
    src = nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject")
    keys = [nodes.Keyer(src, matte_list=name) for name in ("bunny1:body", "bunny1:nose",
                                                          "set:ground")]
    one = 64 * 96 * 4 * 4  # a Keyer's RGBA float image
    src.evaluate()
    nodes.clear_cache()
    nodes.set_cache_limit(3 * one)  # the source and two Keyers
    first = [np.array(k.evaluate()) for k in keys[:2]]
    assert nodes.cache_stats()["bytes"] == 3 * one
    keys[0].evaluate()                       # key 0 is now more recent than key 1
    keys[2].evaluate()                       # ...so key 1 is evicted for key 2
    stats = nodes.cache_stats()
    assert stats["bytes"] <= 3 * one and stats["evictions"] == 1
    computed = [k.compute_count for k in keys]
    keys[0].evaluate()
    assert keys[0].compute_count == computed[0]      # still cached
    again = np.array(keys[1].evaluate())
    assert keys[1].compute_count == computed[1] + 1  # evicted, computed again...
    np.testing.assert_array_equal(again, first[1])   # ...equal to the original
    np.testing.assert_allclose(again[..., 3], truth_matte(scene_exr, ["bunny1:nose"]), atol=1e-6)


def test_a_file_re_rendered_between_two_evaluations_of_one_context(shot):
    g = graph_of(shot)
    ctx = nodes.Context(frame=2)
    before = np.array(g.evaluate(ctx, "key"))
    render(shot / "shot.0002.exr", moved(-15))
    after = g.evaluate(ctx, "key")
    np.testing.assert_allclose(after[..., 3], truth_matte(shot / "shot.0002.exr",
                                                          ["bunny1:body"]), atol=1e-6)
    beauty, _ = read_image(str(shot / "shot.0002.exr"))
    np.testing.assert_array_equal(after[..., :3], beauty[..., :3])
    assert not np.array_equal(before, after)


def test_missing_input_and_bad_parameter_are_usage_errors(scene_exr):
    key = nodes.Keyer(name="key")
    with pytest.raises(idmatte.UsageError, match=r"^key: input 'source' is not connected"):
        key.evaluate()
    with pytest.raises(idmatte.UsageError, match=r"^key.output: unknown output"):
        key.params["output"] = "sideways"
    with pytest.raises(idmatte.UsageError, match=r"not connected"):
        key.layout()


def test_graph_export_looks_matches_the_cli_record(scene_exr, tmp_path):
    src = nodes.CryptoSource(file=str(scene_exr), layer="CryptoObject", name="src")
    key = nodes.Keyer(src, name="key", matte_list="bunny1:*")
    grade = nodes.MatteGrade(src, key, name="grade",
                             transform={"type": "cdl", "slope": [1.5, 1.0, 0.5]})
    g = nodes.Graph([src, key, grade], output="grade")
    g.export_looks(tmp_path / "looks.ccc")
    looks = json.loads((tmp_path / "looks.json").read_text())
    assert looks == g.looks()
    assert sorted(looks["grade"]["names"]) == ["bunny1:body", "bunny1:nose"]
    assert 'id="grade"' in (tmp_path / "looks.ccc").read_text()
