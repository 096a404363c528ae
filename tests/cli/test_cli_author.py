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
