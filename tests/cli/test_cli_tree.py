# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""--info:tree=1 (name_tree.h): the names of a render with namespaces and paths, and of the Psyop
samples, as a tree with counts, against idmatte_reference.names_tree over the manifest JSON
read from the raw header (never through idmatte)."""

import json
import subprocess

import pytest

import idmatte_reference as ref

NAMES = ["bunny1:body", "bunny1:ears", "bunny2:body", "set:ground", "/city/block_0001/prop_001/geo",
         "/city/block_0001/prop_002/geo", "/city/block_0002/prop_001/geo", "city/loose", "/city",
         "char:/rig/arm"]


@pytest.fixture(scope="module")
def namespaced(tmp_path_factory, idmatte_bin):
    d = tmp_path_factory.mktemp("tree")
    scene = {"version": 1, "width": 64, "height": 32, "samples": 4, "strip_namespaces": False,
             "objects": [{"name": n, "shape": {"type": "rect", "min": [4 * i, 0],
                                               "max": [4 * i + 4, 32]}}
                         for i, n in enumerate(NAMES)]}
    (d / "scene.json").write_text(json.dumps(scene))
    subprocess.run([str(idmatte_bin), "--render", str(d / "scene.json"), "-o", str(d / "ns.exr")],
                   check=True, timeout=60)
    return d / "ns.exr"


def manifest_names(path, layer):
    return list([L for L in ref.truth_layers(path) if L.name == layer][0].manifest())


def info(idmatte_bin, path, *args):
    return subprocess.run([str(idmatte_bin), str(path), *args], capture_output=True, text=True,
                          timeout=60)


def test_cli_tree_json_counts(idmatte_bin, namespaced):
    assert set(manifest_names(namespaced, "CryptoObject")) == set(NAMES)
    r = info(idmatte_bin, namespaced, "--info:tree=1:tree-depth=2:format=json")
    assert r.returncode == 0, r.stderr
    for L in json.loads(r.stdout)["layers"]:
        assert L["manifest"]["tree"] == ref.names_tree(manifest_names(namespaced, L["name"]), 2)


def test_cli_tree_text(idmatte_bin, namespaced):
    r = info(idmatte_bin, namespaced, "--layer", "CryptoObject", "--info:tree=1")
    assert r.returncode == 0, r.stderr
    assert "    tree: 10 names\n" in r.stdout
    assert "      bunny1 (2)\n        body (1)\n        ears (1)\n" in r.stdout
    assert "      city (5)\n        block_0001 (2)\n          prop_001 (1)\n" in r.stdout


@pytest.mark.parametrize("file", ["cornellBox_CryptoWildcard.0001.exr", "sidecar_manifest.exr",
                                  "special_chars.exr", "multichannel.exr"])
def test_cli_tree_of_psyop_samples(idmatte_bin, file):
    import idmatte_paths
    path = idmatte_paths.psyop() / file
    r = info(idmatte_bin, path, "--info:tree=1:format=json")
    assert r.returncode == 0, r.stderr
    for L in json.loads(r.stdout)["layers"]:
        assert L["manifest"]["tree"] == ref.names_tree(manifest_names(path, L["name"])), L["name"]


def test_cli_tree_depth_must_be_positive(idmatte_bin, namespaced):
    r = info(idmatte_bin, namespaced, "--info:tree=1:tree-depth=0")
    assert r.returncode == 2
    assert "tree-depth" in r.stderr and "1 or more" in r.stderr
