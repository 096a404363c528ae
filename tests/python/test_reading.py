# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""A typo in a list is never silent (idmatte.UnmatchedWarning, strict=True), and a pick is one
record wherever it is asked for: Layer.pick, Keyer.pick, the CLI's --pick:format=json and the
viewer's hover give the same fields. Truth comes from the raw channels (idmatte_reference)."""

import json
import os
import subprocess
import warnings

import numpy as np
import pytest

import idmatte
from idmatte import nodes
from idmatte_reference import hash_name, matte_of_ids, read_layer_truth


# ---------------------------------------------------------------------------------------------
# 12. A typo in Python

def test_a_typo_warns_with_the_closest_name(demo_render):
    L = idmatte.open(demo_render).layer("CryptoObject")
    with pytest.warns(idmatte.UnmatchedWarning) as caught:
        m = L.matte("bunny1:bdy")
    assert len(caught) == 1
    text = str(caught[0].message)
    assert "'bunny1:bdy' is not in the manifest" in text
    assert "did you mean 'bunny1:body'?" in text
    assert str(demo_render) in text and "CryptoObject" in text
    # The matte is still the name's by hash: black here, as the truth says.
    ids, cov = read_layer_truth(str(demo_render), "CryptoObject")
    np.testing.assert_array_equal(m, matte_of_ids(ids, cov, {hash_name("bunny1:bdy")}))
    with pytest.warns(idmatte.UnmatchedWarning, match="pattern 'bunny3:\\*' matches no name"):
        L.matte(["bunny3:*"])
    assert issubclass(idmatte.UnmatchedWarning, UserWarning)


def test_save_matte_warns_and_strict_writes_nothing(demo_render, tmp_path):
    # The farm's path (jobs.extract_sequence saves with save_matte) warns as matte() does.
    L = idmatte.open(demo_render).layer("CryptoObject")
    with pytest.warns(idmatte.UnmatchedWarning, match="did you mean 'bunny1:body'"):
        L.save_matte("bunny1:bdy", tmp_path / "typo.exr")
    assert (tmp_path / "typo.exr").exists()
    with pytest.raises(idmatte.UsageError, match="did you mean 'bunny1:body'"):
        L.save_matte("bunny1:bdy", tmp_path / "strict.exr", strict=True)
    assert not (tmp_path / "strict.exr").exists()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        L.save_matte("bunny1:body", tmp_path / "good.exr")


def test_a_good_list_does_not_warn(demo_render):
    L = idmatte.open(demo_render).layer("CryptoObject")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = L.matte('bunny1:body, "comma, inside"')
    ids, cov = read_layer_truth(str(demo_render), "CryptoObject")
    want = matte_of_ids(ids, cov, {hash_name("bunny1:body"), hash_name("comma, inside")})
    assert want.max() > 0
    np.testing.assert_array_equal(m, want)


def test_strict_raises_a_usage_error(demo_render):
    L = idmatte.open(demo_render).layer("CryptoObject")
    with pytest.raises(idmatte.UsageError, match="did you mean 'bunny1:body'"):
        L.matte("bunny1:bdy", strict=True)
    with pytest.raises(idmatte.UsageError, match="the list is empty"):
        L.matte("", strict=True)


def test_dash_w_error_turns_the_warning_into_an_error(demo_render, tmp_path):
    script = tmp_path / "typo.py"
    script.write_text(
        "import sys, idmatte\n"
        f"L = idmatte.open({str(demo_render)!r}).layer('CryptoObject')\n"
        "L.matte('bunny1:bdy')\n"
        "print('not reached')\n")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (os.path.dirname(os.path.dirname(
        idmatte.__file__)), env.get("PYTHONPATH", "")) if p)
    # -W error (not error::idmatte.UnmatchedWarning: Python resolves a -W category at startup,
    # before site-packages, so a category from a package that imports numpy is dropped).
    p = subprocess.run(["/usr/bin/python3", "-W", "error", str(script)],
                       capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode != 0 and "not reached" not in p.stdout
    assert "UnmatchedWarning" in p.stderr and "bunny1:body" in p.stderr


def test_a_filter_on_the_class_turns_only_it_into_an_error(demo_render):
    L = idmatte.open(demo_render).layer("CryptoObject")
    with warnings.catch_warnings():
        warnings.simplefilter("error", idmatte.UnmatchedWarning)
        with pytest.raises(idmatte.UnmatchedWarning, match="did you mean 'bunny1:body'"):
            L.matte("bunny1:bdy")


def test_selection_carries_the_diagnostics(demo_render):
    L = idmatte.open(demo_render).layer("CryptoObject")
    s = L.select(["bunny1:bdy", "set:ground"])
    assert s.unmatched == ["bunny1:bdy"]
    assert len(s.diagnostics) == 1 and "did you mean 'bunny1:body'?" in s.diagnostics[0]


# ---------------------------------------------------------------------------------------------
# The pick record: one assembly in the core

PICK_FIELDS = ["x", "y", "origin", "mode", "found", "id", "name", "coverage", "rank", "entry",
               "entries", "list", "ranks"]


def truth_ranks(path, x, y):
    ids, cov = read_layer_truth(str(path), "CryptoObject")
    out = []
    for k in range(ids.shape[2]):
        if ids[y, x, k] or cov[y, x, k]:
            out.append((k, f"{int(ids[y, x, k]):08x}", float(cov[y, x, k])))
    return out


def test_layer_keyer_and_cli_give_one_record(demo_render, build_dir):
    L = idmatte.open(demo_render).layer("CryptoObject")
    x, y = 50, 65  # bunny2 (half transparent) over bunny1's body
    layer_pick = L.pick(x, y)
    key = nodes.Keyer(nodes.CryptoSource(file=str(demo_render), layer="CryptoObject"))
    keyer_pick = key.pick(x, y)
    cli = subprocess.run([str(build_dir / "bin" / "idmatte"), str(demo_render), "--layer",
                          "CryptoObject", "--pick", f"{x},{y}:format=json"],
                         capture_output=True, text=True, timeout=120)
    assert cli.returncode == 0, cli.stderr
    cli_pick = json.loads(cli.stdout)
    for rec in (layer_pick, keyer_pick, cli_pick):
        assert list(rec) == PICK_FIELDS
    assert layer_pick == keyer_pick == cli_pick
    # Against the raw channels: the rank walk takes the first rank with an id and coverage.
    want = truth_ranks(demo_render, x, y)
    assert [(r["rank"], r["id"], r["coverage"]) for r in layer_pick["ranks"]] == \
        [(k, i, pytest.approx(c, abs=0)) for k, i, c in want]
    first = next((k, i) for k, i, c in want if i != "00000000" and c > 0)
    assert (layer_pick["rank"], layer_pick["id"]) == first
    manifest = L.manifest
    names = {v: k for k, v in manifest.items()}
    assert layer_pick["name"] == names[first[1]]
    assert layer_pick["entries"] == [idmatte.escape_name(names[first[1]])]
    # A second pick with that list walks down to the next rank.
    second = L.pick(x, y, current=layer_pick["list"])
    nxt = [(k, i) for k, i, c in want if i != "00000000" and c > 0][1]
    assert (second["rank"], second["id"]) == nxt
    assert [r["selected"] for r in second["ranks"]] == [r["id"] == first[1] for r in second["ranks"]]


def test_bottom_origin_flip_is_the_cores(demo_render, build_dir):
    x, y = 40, 70
    h = 120
    cli = subprocess.run([str(build_dir / "bin" / "idmatte"), str(demo_render), "--layer",
                          "CryptoObject", "--pick", f"{x},{h - 1 - y}:format=json:origin=bottom"],
                         capture_output=True, text=True, timeout=120)
    assert cli.returncode == 0, cli.stderr
    rec = json.loads(cli.stdout)
    top = idmatte.open(demo_render).layer("CryptoObject").pick(x, y)
    assert rec["origin"] == "bottom" and rec["y"] == h - 1 - y
    for k in ("id", "name", "coverage", "rank", "entry", "ranks"):
        assert rec[k] == top[k], k


def test_nothing_found_is_null(demo_render):
    L = idmatte.open(demo_render).layer("CryptoObject")
    rec = L.pick(5, 5, "remove", "bunny1:body")  # not on the bunny
    assert rec["found"] is False
    assert rec["id"] is None and rec["coverage"] is None and rec["rank"] is None
    assert rec["entries"] == ["bunny1:body"]
