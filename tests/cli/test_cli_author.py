# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""--render:holdout, --cryptomerge, --encrypt and --crypto-pack against truth computed here:
the full render of the scene (the sampler's samples do not depend on holdouts) decoded with
numpy over the raw channels (cli_truth / idmatte_reference, never idmatte)."""

import json

import numpy as np
import pytest

import holdout_scene
from cli_truth import Layer
from idmatte_reference import hash_name, read_image

LAYERS = ("CryptoObject", "CryptoMaterial", "CryptoAsset")


@pytest.fixture(scope="module")
def split(run, tmp_path_factory):
    d = tmp_path_factory.mktemp("author")
    scene = d / "scene.json"
    scene.write_text(json.dumps(holdout_scene.SCENE))
    run("--render", scene, "-o", d / "full.exr", check=0)
    run("--render:holdout=fg*", scene, "-o", d / "no_fg.exr", check=0)
    run("--render:holdout=bg*", scene, "-o", d / "no_bg.exr", check=0)
    return d


def test_plus_merge_of_holdout_renders_is_the_full_render(run, split):
    out = split / "merged.exr"
    run(split / "no_fg.exr", split / "no_bg.exr", "--cryptomerge:mode=plus", "-o", out, check=0)
    for name in LAYERS:
        full, merged = Layer(split / "full.exr", name), Layer(out, name)
        assert merged.manifest == full.manifest
        for entry in full.manifest:
            i = [hash_name(entry)]
            assert np.abs(merged.matte(i) - full.matte(i)).max() <= 1e-6, (name, entry)
    beauty, _ = read_image(out)
    truth, _ = read_image(split / "full.exr")
    assert np.abs(beauty[:, :, :4] - truth[:, :, :4]).max() <= 1e-6


def test_over_merge_with_drop_and_layer(run, split):
    out = split / "over.exr"
    run(split / "full.exr", split / "no_fg.exr", "--cryptomerge:drop-a=fg*,bg0:depth=12",
        "--layer", "CryptoObject", "-o", out, check=0)
    a, b, m = (Layer(split / f, "CryptoObject") for f in ("full.exr", "no_fg.exr", "over.exr"))
    dropped = {hash_name(n) for n in holdout_scene.NAMES if n.startswith("fg") or n == "bg0"}
    ids = lambda L: {int(i) for i in np.unique(L.ids) if i}
    alpha = np.clip(sum(a.matte([i]) for i in ids(a) - dropped), 0, 1)
    for i in ids(a) | ids(b):
        ca = 0 if i in dropped else a.matte([i])
        assert np.abs(m.matte([i]) - (ca + (1 - alpha) * b.matte([i]))).max() <= 1e-6, hex(i)
    pixels, spec = read_image(out)
    assert [c for c in spec.channelnames if "Crypto" in c and not c.startswith("CryptoObject")] == []
    assert spec.getattribute("idmatte/merge/max_dropped_coverage") is not None


def test_encrypt_plus_of_the_held_out_matte_is_the_full_render(run, split):
    scene = split / "scene.json"
    run("--render:holdout=fg3", scene, "-o", split / "held.exr", check=0)
    run(split / "full.exr", "--layer", "CryptoObject", "--matte", "fg3", "-o", split / "fg3.exr",
        check=0)
    out = split / "enc.exr"
    run(split / "held.exr", split / "fg3.exr", "--encrypt:name=fg3:mode=plus", "--layer",
        "CryptoObject", "-o", out, check=0)
    full, enc = Layer(split / "full.exr", "CryptoObject"), Layer(out, "CryptoObject")
    for name in holdout_scene.NAMES:
        assert np.abs(enc.matte([hash_name(name)]) - full.matte([hash_name(name)])).max() <= 1e-6
    assert enc.manifest == full.manifest
    # the other layers and the beauty come through unchanged
    held = Layer(split / "held.exr", "CryptoMaterial")
    assert np.array_equal(Layer(out, "CryptoMaterial").ids, held.ids)


def test_pack_puts_every_layer_in_one_file(run, split, tmp_path):
    # One layer per file (merges limited by --layer), packed back into one.
    parts = []
    for name in LAYERS:
        parts.append(tmp_path / f"{name}.exr")
        run(split / "no_fg.exr", split / "no_bg.exr", "--cryptomerge:mode=plus", "--layer", name,
            "-o", parts[-1], check=0)
    out = tmp_path / "packed.exr"
    run(*parts, "--crypto-pack", "-o", out, check=0)
    for name in LAYERS:
        assert np.array_equal(Layer(out, name).ids, Layer(tmp_path / f"{name}.exr", name).ids)
    run(split / "no_fg.exr", "--cryptomerge", "-o", tmp_path / "x.exr", check=2)  # needs two


@pytest.mark.parametrize("args, message", [
    (["{d}/full.exr", "{d}/full.exr", "--cryptomerge:depth=0"], "depth '0' must be a whole number >= 1"),
    (["{d}/full.exr", "{d}/no_fg.exr", "--crypto-pack"], "two layers are named"),
    (["{d}/held.exr", "{d}/fg3.exr", "--encrypt:name=fg3"], "several layers"),
    (["{d}/full.exr", "{d}/small.exr", "--encrypt:name=roto", "--layer", "CryptoObject"],
     "the matte is 5x4"),
    (["{d}/full.exr", "{d}/wide.exr", "--cryptomerge"], "the display windows differ"),
    (["{d}/full.exr", "{d}/half.exr", "--cryptomerge"], "half"),
    (["{d}/taken.exr", "{d}/roto.exr", "--encrypt:name=roto"], "name collision: 'roto'"),
])
def test_bad_inputs_are_one_line_exit_2_and_nothing_written(run, split, tmp_path, args, message):
    from idmatte_reference import write_channels, write_crypto_exr
    write_channels(split / "small.exr", np.ones((4, 5, 1), np.float32), ["A"])
    ids = np.zeros((48, 64, 2), np.uint32)
    cov = np.zeros((48, 64, 2), np.float32)
    write_crypto_exr(split / "wide.exr", ids, cov, display=(0, 0, 70, 48))
    write_crypto_exr(split / "half.exr", ids, cov, id_type="half")
    write_channels(split / "roto.exr", np.ones((48, 64, 1), np.float32), ["A"])
    write_crypto_exr(split / "taken.exr", ids, cov, manifest={"other": f"{hash_name('roto'):08x}"})
    out = tmp_path / "out.exr"
    p = run(*[a.format(d=split) for a in args], "-o", out)
    assert p.returncode == 2, (p.stdout, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], p.stderr
    assert not out.exists()


def test_pack_renames_a_layer_channels_and_metadata_key(run, split, tmp_path):
    from idmatte_reference import layer_key
    out = tmp_path / "renamed.exr"
    run(split / "full.exr", split / "no_fg.exr",
        "--crypto-pack:rename=2/CryptoObject=CryptoObject2,2/CryptoMaterial=Material2,2/CryptoAsset=A2",
        "-o", out, check=0)
    pixels, spec = read_image(out)
    for old, new in (("CryptoObject", "CryptoObject2"), ("CryptoMaterial", "Material2"),
                     ("CryptoAsset", "A2")):
        src, got = Layer(split / "no_fg.exr", old), Layer(out, new)
        assert np.array_equal(got.ids, src.ids) and np.array_equal(got.cov.view(np.uint32),
                                                                   src.cov.view(np.uint32))
        assert got.manifest == src.manifest
        key = layer_key(new)
        assert spec.getattribute(f"cryptomatte/{key}/name") == new
        assert f"{new}00.R" in spec.channelnames
        # the first file's layer keeps its name, channels and key
        assert np.array_equal(Layer(out, old).ids, Layer(split / "full.exr", old).ids)
        assert spec.getattribute(f"cryptomatte/{layer_key(old)}/name") == old
    full, _ = read_image(split / "full.exr")
    assert np.array_equal(pixels[:, :, :4], full[:, :, :4])


@pytest.mark.parametrize("rename, message", [
    ("2CryptoObject=X", "is not K/LAYER=NAME"),
    ("3/CryptoObject=X", "there is no input 3"),
    ("2/CryptoObject=", "is not K/LAYER=NAME"),
    ("2/Nothing=X", "Nothing"),
    ("1/CryptoObject=Object1", "two layers are named 'CryptoAsset'"),
])
def test_bad_pack_renames_are_one_line_exit_2(run, split, tmp_path, rename, message):
    out = tmp_path / "out.exr"
    p = run(split / "full.exr", split / "no_fg.exr", f"--crypto-pack:rename={rename}", "-o", out)
    assert p.returncode == 2, (p.stdout, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], p.stderr
    assert not out.exists()


@pytest.fixture(scope="module")
def sequences(run, split, tmp_path_factory):
    """Frames 1-2: fg.#### alternates the fg-only and the full render, bg.#### is the bg-only
    render, roto.#### the matte of fg3 in frame 1's and frame 2's own fg render."""
    d = tmp_path_factory.mktemp("author_seq")
    for frame, fg in ((1, "no_fg"), (2, "full")):
        (d / f"fg.{frame:04d}.exr").write_bytes((split / f"{fg}.exr").read_bytes())
        (d / f"bg.{frame:04d}.exr").write_bytes((split / "no_bg.exr").read_bytes())
        run(split / "full.exr", "--layer", "CryptoObject", "--matte", "fg1" if frame == 1 else "fg3",
            "-o", d / f"roto.{frame:04d}.exr", check=0)
    return d


def test_frames_for_cryptomerge_encrypt_and_pack(run, split, sequences, tmp_path):
    d = sequences
    run(d / "fg.####.exr", d / "bg.####.exr", "--frames", "1-2", "--cryptomerge:mode=plus",
        "--layer", "CryptoObject", "-o", tmp_path / "m.####.exr", check=0)
    run(d / "bg.####.exr", d / "roto.####.exr", "--frames", "1-2", "--encrypt:name=roto:mode=plus",
        "--layer", "CryptoObject", "-o", tmp_path / "e.####.exr", check=0)
    run(d / "fg.####.exr", d / "bg.####.exr", "--frames", "1-2",
        "--crypto-pack:rename=2/CryptoObject=BgObject,2/CryptoMaterial=BgMaterial,"
        "2/CryptoAsset=BgAsset", "-o", tmp_path / "p.####.exr", check=0)
    bg = Layer(split / "no_bg.exr", "CryptoObject")
    for frame, fg_name, roto_name in ((1, "no_fg", "fg1"), (2, "full", "fg3")):
        fg = Layer(split / f"{fg_name}.exr", "CryptoObject")
        m = Layer(tmp_path / f"m.{frame:04d}.exr", "CryptoObject")
        for name in holdout_scene.NAMES:
            i = [hash_name(name)]
            assert np.abs(m.matte(i) - (fg.matte(i) + bg.matte(i))).max() <= 1e-6, (frame, name)
        e = Layer(tmp_path / f"e.{frame:04d}.exr", "CryptoObject")
        roto, _ = read_image(d / f"roto.{frame:04d}.exr")
        assert np.abs(e.matte([hash_name("roto")]) - roto[:, :, 0]).max() <= 1e-6, frame
        p = Layer(tmp_path / f"p.{frame:04d}.exr", "CryptoObject")
        assert np.array_equal(p.ids, fg.ids), frame
        assert np.array_equal(Layer(tmp_path / f"p.{frame:04d}.exr", "BgObject").ids, bg.ids)


def test_a_graph_whose_output_is_a_crypto_merge_writes_the_layer(run, split, tmp_path):
    graph = {
        "version": 1,
        "nodes": [
            {"name": "fg", "type": "CryptoSource", "params": {"file": str(split / "no_fg.exr"),
                                                              "layer": "CryptoObject"}},
            {"name": "bg", "type": "CryptoSource", "params": {"file": str(split / "no_bg.exr"),
                                                              "layer": "CryptoObject"}},
            {"name": "merge", "type": "CryptoMerge", "inputs": {"a": "fg", "b": "bg"},
             "params": {"mode": "plus"}},
        ],
        "output": "merge"}
    g = tmp_path / "g.json"
    g.write_text(json.dumps(graph))
    out = tmp_path / "graph_merge.exr"
    run("--graph", g, "-o", out, check=0)
    full, merged = Layer(split / "full.exr", "CryptoObject"), Layer(out, "CryptoObject")
    assert merged.manifest == full.manifest
    for name in holdout_scene.NAMES:
        i = [hash_name(name)]
        assert np.abs(merged.matte(i) - full.matte(i)).max() <= 1e-6, name
    pixels, spec = read_image(out)
    truth, _ = read_image(split / "full.exr")
    assert np.abs(pixels[:, :, :4] - truth[:, :, :4]).max() <= 1e-6
    assert json.loads(spec.getattribute("idmatte/graph"))["graph"]["output"] == "merge"
    # The same graph with the beauty written as PNG is refused: ids need an EXR.
    p = run("--graph", g, "-o", tmp_path / "m.png")
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr
    # An unconnected input: one line naming the node, exit 2.
    del graph["nodes"][2]["inputs"]["b"]
    g.write_text(json.dumps(graph))
    p = run("--graph", g, "-o", tmp_path / "none.exr")
    assert p.returncode == 2, p.stderr
    assert "node 'merge'" in p.stderr and "input 'b'" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "none.exr").exists()
