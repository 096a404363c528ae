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


def tree_nodes(node):
    yield node
    for child in node["children"].values():
        yield from tree_nodes(child)


@pytest.mark.parametrize("under", ["city", "/city/block_0001", "city:block_0001/", "bunny1",
                                   "char:/rig", "/city/block_0001/prop_002/geo", "nothing/here"])
@pytest.mark.parametrize("depth", [None, 1])
def test_subtree_under_a_path(namespaced, under, depth):
    names = manifest_names(namespaced, "CryptoObject")
    got = idmatte.open(str(namespaced)).layer("CryptoObject").tree(depth, under=under)
    assert got == ref.names_tree(names, depth, under=under)
    if under == "nothing/here":
        assert got["count"] == 0 and got["children"] == {}


def test_entries_select_exactly_the_names_under_each_node(namespaced, psyop_dir):
    """Each node's entries, given to the core as a list, select the ids of exactly the names
    at or under it (as the reference splits them): what a click on the viewer's tree adds."""
    layers = [(namespaced, "CryptoObject")] + [
        (psyop_dir / f, n) for f in ("special_chars.exr", "cornellBox_CryptoWildcard.0001.exr")
        for n in idmatte.open(str(psyop_dir / f)).layers]
    checked = 0
    for path, name in layers:
        L = idmatte.open(str(path)).layer(name)
        manifest = [t for t in ref.truth_layers(path) if t.name == name][0].manifest()
        for node in tree_nodes(L.tree()):
            if not node["path"]:
                continue
            names = [n for n in manifest
                     if ref.names_tree([n], 0, under=node["path"])["count"]]
            assert len(names) == node["count"]
            selected = set(L.select(idmatte.format_list(node["entries"])).ids)
            assert selected == {"%08x" % manifest[n] for n in names}, (path, node["path"])
            checked += 1
    assert checked > 20


def test_find_names(namespaced):
    L = idmatte.open(str(namespaced)).layer("CryptoObject")
    names = sorted(manifest_names(namespaced, "CryptoObject"))
    # Plain text: anywhere in a name, ignoring ASCII case.
    assert L.find_names("BODY") == {"total": 2, "names": ["bunny1:body", "bunny2:body"]}
    want = sorted(n for n in names if "city" in n)
    assert L.find_names("city") == {"total": len(want), "names": want}
    assert L.find_names("city", limit=2) == {"total": len(want), "names": want[:2]}
    # A pattern: the names it keys as a list entry, whole names, case-sensitive.
    import fnmatch
    for pattern in ("/city/*", "bunny?:*", "*[0-9]", "B*"):
        want = sorted(n for n in names if fnmatch.fnmatchcase(n, pattern))
        assert L.find_names(pattern) == {"total": len(want), "names": want}, pattern
        assert set(L.select(pattern).ids) == {"%08x" % ref.hash_name(n) for n in want}
    assert L.find_names("") == {"total": 0, "names": []}
    assert L.find_names("zebra") == {"total": 0, "names": []}
    with pytest.raises(idmatte.UsageError, match="limit"):
        L.find_names("a", limit=-1)
