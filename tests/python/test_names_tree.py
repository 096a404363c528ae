# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The names tree (name_tree.h) through Python's Layer.tree(), on the Psyop samples and on a
render with namespaces and paths (tests/cli/test_cli_tree.py: the same through --info:tree=1).
The expected tree is idmatte_reference.names_tree over the manifest JSON as Python's json
module reads it from the raw header attribute or the sidecar, never through idmatte."""


import pytest

import idmatte
import idmatte_reference as ref


def manifest_names(path, layer):
    t = [L for L in ref.truth_layers(path) if L.name == layer][0]
    return list(t.manifest())


SCENE = {
    "version": 1, "width": 64, "height": 32, "samples": 4, "strip_namespaces": False,
    "objects": [
        {"name": n, "shape": {"type": "rect", "min": [4 * i, 0], "max": [4 * i + 4, 32]}}
        for i, n in enumerate(["bunny1:body", "bunny1:ears", "bunny2:body", "set:ground",
                               "/city/block_0001/prop_001/geo", "/city/block_0001/prop_002/geo",
                               "/city/block_0002/prop_001/geo", "city/loose", "/city",
                               "char:/rig/arm"])
    ],
}


@pytest.fixture(scope="module")
def namespaced(tmp_path_factory):
    out = tmp_path_factory.mktemp("tree") / "ns.exr"
    idmatte.render(SCENE, str(out))
    return out


@pytest.mark.parametrize("depth", [None, 1, 2])
def test_tree_of_a_namespaced_render(namespaced, depth):
    names = manifest_names(namespaced, "CryptoObject")
    assert set(names) == {o["name"] for o in SCENE["objects"]}
    got = idmatte.open(str(namespaced)).layer("CryptoObject").tree(depth)
    assert got == ref.names_tree(names, depth)
    assert got["children"]["bunny1"]["count"] == 2
    assert got["children"]["city"]["count"] == 5  # "/city" itself, 3 props, "city/loose"


@pytest.mark.parametrize("file,layer", [
    ("cornellBox_CryptoWildcard.0001.exr", None),
    ("sidecar_manifest.exr", None),
    ("special_chars.exr", None),
])
def test_tree_of_psyop_samples(psyop_dir, file, layer):
    path = psyop_dir / file
    f = idmatte.open(str(path))
    for name in f.layers:
        got = f.layer(name).tree()
        want = ref.names_tree(manifest_names(path, name))
        assert got == want, (file, name)


def test_tree_depth_must_be_positive(namespaced):
    with pytest.raises(idmatte.UsageError, match="depth"):
        idmatte.open(str(namespaced)).layer("CryptoObject").tree(0)
