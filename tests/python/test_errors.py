# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Every Python exception of idmatte, by kind: the class comes from the C++ ErrorKind, never
from the message. Each is an idmatte.Error (a ValueError) whose text is the CLI's message, with
``kind`` and ``context`` set."""

import os
import subprocess

import numpy as np
import pytest
from bad_files import claim_huge_window
from idmatte_reference import hash_name, write_crypto_exr

import idmatte

KINDS = {
    idmatte.UsageError: "usage",
    idmatte.InputError: "input",
    idmatte.FormatError: "format",
    idmatte.OutputError: "output",
    idmatte.ResourceError: "resource",
}


def small(path, id_type="float"):
    ids = np.zeros((4, 6, 2), np.uint32)
    ids[..., 0] = hash_name("a")
    cov = np.zeros((4, 6, 2), np.float32)
    cov[..., 0] = 1
    return write_crypto_exr(path, ids, cov, manifest={"a": f"{hash_name('a'):08x}"},
                            id_type=id_type)


def huge_window(path):
    """A small file whose header claims a 60000 x 60000 data window."""
    small(path)
    return claim_huge_window(path, 60000)


def raised(call, cls):
    with pytest.raises(cls) as e:
        call()
    err = e.value
    assert type(err) is cls, type(err)
    assert isinstance(err, idmatte.Error) and isinstance(err, ValueError)
    assert err.kind == KINDS[cls]
    assert err.context == "" or str(err).startswith(err.context + ": "), (str(err), err.context)
    assert "\n" not in str(err)
    return err


def test_hierarchy():
    for cls, kind in KINDS.items():
        assert issubclass(cls, idmatte.Error) and cls.kind == kind
        assert cls.__module__ == "idmatte"
    assert issubclass(idmatte.Error, ValueError) and idmatte.Error.kind is None
    # except idmatte.Error catches every kind.
    for call in (lambda: idmatte.parse_list('"a'), lambda: idmatte.open("/nonexistent.exr")):
        try:
            call()
        except idmatte.Error:
            pass
        else:
            pytest.fail("no error")


def test_usage(tmp_path):
    e = raised(lambda: idmatte.parse_list('a, "b'), idmatte.UsageError)
    assert e.context == "matte list" and "unclosed quote" in str(e)
    raised(lambda: idmatte.parse_frame_list("5-1"), idmatte.UsageError)
    raised(lambda: idmatte.PathPattern("a.#.%d.exr"), idmatte.UsageError)
    raised(lambda: idmatte.hash_name("a", "sha1"), idmatte.UsageError)
    f = idmatte.open(small(tmp_path / "in.exr"))
    e = raised(lambda: f.layer("Nope"), idmatte.UsageError)
    assert e.context == str(tmp_path / "in.exr")
    L = f.layer("CryptoObject")
    raised(lambda: L.pick(0, 0, mode="toggle"), idmatte.UsageError)
    raised(lambda: idmatte.render({"version": 1, "width": -1}, str(tmp_path / "r.exr")),
           idmatte.UsageError)


def test_input(tmp_path):
    e = raised(lambda: idmatte.open(tmp_path / "missing.exr"), idmatte.InputError)
    assert str(e) == f"{tmp_path / 'missing.exr'}: no such file"
    raised(lambda: idmatte.open(tmp_path), idmatte.InputError)
    raised(lambda: idmatte.render(str(tmp_path / "missing.json"), str(tmp_path / "r.exr")),
           idmatte.InputError)


def test_format(tmp_path):
    (tmp_path / "text.exr").write_text("not an image")
    raised(lambda: idmatte.open(tmp_path / "text.exr"), idmatte.FormatError)
    L = idmatte.open(small(tmp_path / "half.exr", id_type="half")).layer("CryptoObject")
    e = raised(lambda: L.matte("a"), idmatte.FormatError)
    assert e.context == L.path + ": layer 'CryptoObject'" and "half" in str(e)


def test_output(tmp_path):
    L = idmatte.open(small(tmp_path / "in.exr")).layer("CryptoObject")
    e = raised(lambda: L.save_matte("a", str(tmp_path / "no" / "such" / "m.exr")),
               idmatte.OutputError)
    assert e.context == str(tmp_path / "no" / "such" / "m.exr")
    (tmp_path / "alias.exr").symlink_to(tmp_path / "in.exr")
    raised(lambda: L.save_matte("a", str(tmp_path / "alias.exr")), idmatte.OutputError)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["alias.exr", "in.exr"]


def test_resource(tmp_path):
    L = idmatte.open(huge_window(tmp_path / "huge.exr")).layer("CryptoObject")
    e = raised(lambda: L.keyable(), idmatte.ResourceError)  # needs the ranks (a matte streams)
    assert e.context == L.path + ": layer 'CryptoObject'" and "too large to decode" in str(e)


def test_message_is_the_clis(tmp_path, build_dir):
    """The same failure gives the same text in Python and on the command line."""
    binary = build_dir / "bin" / "idmatte"
    assert binary.exists(), binary
    half = small(tmp_path / "half.exr", id_type="half")
    cases = [
        (lambda: idmatte.open(tmp_path / "missing.exr"), [tmp_path / "missing.exr"]),
        (lambda: idmatte.open(half).layer("CryptoObject").matte("a"), [half]),
        (lambda: idmatte.open(half).layer("Nope"), [half, "--layer", "Nope"]),
        (lambda: idmatte.parse_frame_list("3-1"), None),
    ]
    for call, args in cases:
        with pytest.raises(idmatte.Error) as e:
            call()
        if args is None:
            args = [tmp_path / "in.####.exr", "--frames", "3-1"]
            expected = "--frames 3-1: " + str(e.value)[len(e.value.context) + 2:]
        else:
            expected = str(e.value)
        p = subprocess.run([str(binary)] + [str(a) for a in args]
                           + ["--matte", "a", "-o", str(tmp_path / "m.exr")],
                           capture_output=True, text=True, timeout=60,
                           env={k: v for k, v in os.environ.items() if k != "OCIO"})
        assert p.returncode == 2
        assert p.stderr == f"idmatte: error: {expected}\n"


# ----------------------------------------------------------------------------------------------
# The same kinds through the nodes and the writers: the class says what went wrong, whichever
# front end raised it.


def key_graph(path, **key_params):
    from idmatte import nodes

    src = nodes.CryptoSource(file=str(path), layer="CryptoObject", name="src")
    return src, nodes.Keyer(src, name="key", **key_params)


def test_node_usage_errors_are_usage(tmp_path):
    from idmatte import nodes

    src, key = key_graph(small(tmp_path / "in.exr"))
    e = raised(lambda: key.params.__setitem__("matte_list", '"unclosed'), idmatte.UsageError)
    assert e.context == "key.matte_list"
    # The same bad list text is a usage error from Layer.matte too.
    raised(lambda: idmatte.open(src.params["file"]).layer().matte('"unclosed'), idmatte.UsageError)
    raised(lambda: key.params.__setitem__("output", "bogus"), idmatte.UsageError)
    raised(lambda: key.params.__setitem__("matte_list", 3), idmatte.UsageError)
    raised(lambda: nodes.Preview(src, mode="sparkles"), idmatte.UsageError)
    e = raised(lambda: nodes.Keyer(name="lonely").evaluate(), idmatte.UsageError)
    assert str(e) == "lonely: input 'source' is not connected"
    data = {"version": 1, "nodes": [
        {"name": "a", "type": "Keyer", "inputs": {"source": "b"}},
        {"name": "b", "type": "Keyer", "inputs": {"source": "a"}}]}
    e = raised(lambda: nodes.Graph.from_dict(data), idmatte.UsageError)
    assert "cycle" in str(e)
    e = raised(lambda: nodes.Graph.from_dict({"version": 1, "nodes": [
        {"name": "k", "type": "Keyer"}]}), idmatte.UsageError)
    assert "input 'source' is not connected" in str(e)
    raised(lambda: nodes.Graph.from_dict({"version": 1, "nodes": [
        {"name": "k", "type": "Keyr"}]}), idmatte.UsageError)
    raised(lambda: nodes.ColorConvert(src, name="cc").evaluate(), idmatte.UsageError)


def test_node_file_errors_keep_their_kind(tmp_path):
    src, key = key_graph(tmp_path / "missing.exr")
    e = raised(key.evaluate, idmatte.InputError)
    assert str(e).startswith("src: ") and "no such file" in str(e)
    (tmp_path / "text.exr").write_text("not an image")
    src.params["file"] = str(tmp_path / "text.exr")
    raised(key.evaluate, idmatte.FormatError)  # as idmatte.open says of that file
    src.params["file"] = str(small(tmp_path / "half.exr", id_type="half"))
    raised(key.evaluate, idmatte.FormatError)
    graph = tmp_path / "comp.json"
    from idmatte import nodes

    raised(lambda: nodes.Graph.load(graph), idmatte.InputError)
    raised(lambda: nodes.Graph().save(tmp_path / "no" / "such" / "comp.json"), idmatte.OutputError)


def test_writing_another_format_is_an_output_error(tmp_path):
    L = idmatte.open(small(tmp_path / "in.exr")).layer("CryptoObject")
    e = raised(lambda: L.save_matte("a", str(tmp_path / "x.png")), idmatte.OutputError)
    assert e.context == str(tmp_path / "x.png")
    raised(lambda: idmatte.write_exr(str(tmp_path / "wp.png"), L.matte("a")), idmatte.OutputError)
    raised(lambda: L.decrypt().save(str(tmp_path / "d.png")), idmatte.OutputError)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.exr"]


def test_pick_outside_the_image_is_the_same_error_everywhere(tmp_path):
    path = small(tmp_path / "in.exr")
    L = idmatte.open(path).layer("CryptoObject")
    _, key = key_graph(path)
    classes = set()
    for pick in (lambda: L.pick(50, 50), lambda: L.pick(-1, 0), lambda: key.pick(50, 50),
                 lambda: key.unpick(0, -1)):
        with pytest.raises(idmatte.Error) as e:
            pick()
        classes.add(type(e.value))
        assert "outside" in str(e.value), str(e.value)
    assert classes == {idmatte.UsageError}


def test_messages_name_what_was_passed_and_what_is_accepted(tmp_path):
    """No internals (OCIO's, pybind11's, JSON's) in front of the user."""
    from idmatte import nodes

    src, key = key_graph(small(tmp_path / "in.exr"))
    cc = nodes.ColorConvert(src, display="Rec9999", name="cc")
    e = raised(cc.evaluate, idmatte.UsageError)
    assert "no display 'Rec9999'" in str(e) and "(displays: sRGB" in str(e), str(e)
    assert "empty view name" not in str(e)
    cc.params["display"], cc.params["view"] = "sRGB", "Nope"
    e = raised(cc.evaluate, idmatte.UsageError)
    assert "no view 'Nope' for display 'sRGB' (views: " in str(e), str(e)

    e = raised(lambda: nodes.CryptoSource(file=None, name="plate"), idmatte.UsageError)
    assert str(e).startswith("plate.file: expected string (the EXR"), str(e)
    assert str(e).endswith("got null (None in Python)") and "null null" not in str(e)

    with pytest.raises(TypeError) as t:
        key.evaluate(roi=("a", "b", "c", "d"))
    assert str(t.value) == ("roi: expected (xbegin, ybegin, xend, yend), four integers, got "
                            "('a', 'b', 'c', 'd')")
    with pytest.raises(TypeError, match=r"got \(0, 0, 2\)"):
        key.evaluate(roi=(0, 0, 2))
    assert key.evaluate(roi=np.array([0, 0, 2, 2])).shape == (2, 2, 4)  # numpy ints are ints

    e = raised(lambda: nodes.Graph().evaluate(), idmatte.UsageError)
    assert str(e) == ("graph: no output node: set the graph's output or name the node to "
                      "evaluate (nodes: none)")
