# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""First contact, second round (issue 19): outputs checked by the core's one rule
(check_output), and the command-line mistakes that were silent or misleading. Each test checks
the exit code, the one message line and which files exist afterwards; mattes are compared with
the independent numpy truth (cli_truth.py)."""

import json
import os

import numpy as np
import OpenImageIO as oiio
import pytest

from cli_truth import Layer

LAYER = "CryptoObject"


def error(p, *words, code=2):
    """Exit `code`, nothing on stdout, one error line on stderr holding `words`."""
    assert p.returncode == code, (p.returncode, p.stdout, p.stderr)
    assert p.stdout == ""
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith("idmatte: error: "), lines[0]
    for w in words:
        assert str(w) in lines[0], (w, lines[0])
    return lines[0]


def read_matte(path):
    return oiio.ImageBuf(str(path)).get_pixels(oiio.FLOAT)[:, :, 0]


@pytest.fixture
def render_copy(render_file, tmp_path):
    """A copy of the render in a folder of its own, as the user's working folder."""
    f = tmp_path / "render.exr"
    f.write_bytes(render_file.read_bytes())
    return f


# ---------------------------------------------------------------------------------------------
# 3. An output that names an input: one check by file identity, one message, exit 2

@pytest.mark.parametrize("spelling", ["plain", "dot", "absolute", "symlink", "hardlink"])
def test_output_that_is_an_input_is_one_usage_error(run, render_copy, spelling):
    folder = render_copy.parent
    out = {"plain": "render.exr", "dot": "./render.exr", "absolute": str(render_copy),
           "symlink": "alias.exr", "hardlink": "hard.exr"}[spelling]
    if spelling == "symlink":
        (folder / "alias.exr").symlink_to(render_copy)
    if spelling == "hardlink":
        os.link(render_copy, folder / "hard.exr")
    before = render_copy.read_bytes()
    listing = sorted(os.listdir(folder))
    # An output before it in the chain is not written either: found while planning.
    p = run("render.exr", "--layer", LAYER, "--matte", "ground", "-o", "first.exr",
            "-o", out, cwd=folder)
    error(p, out, "is also an input", "refusing to overwrite the input file")
    assert render_copy.read_bytes() == before
    assert sorted(os.listdir(folder)) == listing


def test_sequence_output_that_is_its_input_is_refused_while_planning(run, render_file, tmp_path):
    for f in (1, 2):
        (tmp_path / f"shot.{f:04d}.exr").write_bytes(render_file.read_bytes())
    p = run("shot.####.exr", "--layer", LAYER, "--matte", "ground", "-o", "./shot.####.exr",
            cwd=tmp_path)
    error(p, "./shot.####.exr", "is also an input")


# ---------------------------------------------------------------------------------------------
# 9. A directory as the output

def test_output_directory_says_it_is_a_directory(run, render_copy, tmp_path):
    (tmp_path / "adir").mkdir()
    p = run(render_copy, "--layer", LAYER, "--matte", "ground", "-o", tmp_path / "adir")
    error(p, tmp_path / "adir", "is a directory")
    assert os.listdir(tmp_path / "adir") == []
    p = run(render_copy, "--layer", LAYER, "--matte", "ground", "-o", tmp_path / "noext")
    error(p, "has no extension", ".exr")


# ---------------------------------------------------------------------------------------------
# 5, 7. Graphs: a graph nobody writes, and --layer, which a graph does not take

def write_graph(folder, render):
    graph = {"version": 1, "nodes": [
        {"name": "src", "type": "CryptoSource", "params": {"file": str(render), "layer": LAYER}},
        {"name": "key", "type": "Keyer", "inputs": {"source": "src"},
         "params": {"matte_list": "ground"}}], "output": "key"}
    g = folder / "comp.json"
    g.write_text(json.dumps(graph))
    return g


def test_graph_without_output_is_an_error(run, render_copy, tmp_path):
    g = write_graph(tmp_path, render_copy)
    listing = sorted(os.listdir(tmp_path))
    error(run("--graph", g), "--graph", "never written", "-o PATH")
    error(run("--graph", g, "--set", "key.matte_list=bunny1:*"), "never written")
    assert sorted(os.listdir(tmp_path)) == listing
    out = tmp_path / "out.exr"
    p = run("--graph", g, "-o", out)
    assert p.returncode == 0, p.stderr
    assert out.exists()


def test_layer_with_graph_names_the_way(run, render_copy, tmp_path):
    g = write_graph(tmp_path, render_copy)
    out = tmp_path / "out.exr"
    for args in (["--graph", g, "--layer", "CryptoMaterial", "-o", out],
                 ["--layer", "CryptoMaterial", "--graph", g, "-o", out]):
        error(run(*args), "--layer", "--set src.layer=NAME")
    assert not out.exists()


# ---------------------------------------------------------------------------------------------
# 8, 14. Arguments that were read as something else, and options that contradict

def test_matte_followed_by_an_option_needs_a_list(run, render_copy, tmp_path):
    p = run(render_copy, "--matte", "-o", tmp_path / "e.exr")
    error(p, "--matte", "needs a LIST", "'-o'")
    assert not (tmp_path / "e.exr").exists()
    error(run(render_copy, "--layer", "--matte", "a"), "--layer", "needs a NAME")


@pytest.mark.parametrize("order", [["-q", "-v"], ["-v", "-q"], ["--quiet", "--verbose"]])
def test_quiet_and_verbose_together_is_an_error(run, render_copy, tmp_path, order):
    out = tmp_path / "m.exr"
    error(run(*order, render_copy, "--layer", LAYER, "--matte", "ground", "-o", out),
          "-q", "-v", "not both")
    assert not out.exists()
    assert run("-q", "-q", render_copy, "--layer", LAYER, "--matte", "ground", "-o", out,
               check=0).stderr == ""


# ---------------------------------------------------------------------------------------------
# 17. --info before the input, in oiiotool's order

def test_info_before_the_input_as_oiiotool(run, render_copy, psyop):
    after = run(render_copy, "--info", check=0).stdout
    assert after and run("--info", render_copy, check=0).stdout == after
    other = psyop / "cornellBox_CryptoWildcard.0001.exr"
    text = run("--info:format=json", render_copy, other, check=0).stdout
    first, end = json.JSONDecoder().raw_decode(text)
    second = json.loads(text[end:])
    assert [first["file"], second["file"]] == [str(render_copy), str(other)]
    assert second == json.loads(run(other, "--info:format=json", check=0).stdout)


# ---------------------------------------------------------------------------------------------
# 20. --matte-file: comments and blank lines

def test_matte_file_skips_comments_and_blank_lines(run, render_copy, tmp_path):
    names = tmp_path / "names.txt"
    # One entry per line: "comma, inside" is one name, no quoting needed.
    names.write_text("# the floor and the card\n\nground\n   \n\t\n#body\ncomma, inside\r\n"
                     "# body\n")
    out = tmp_path / "m.exr"
    p = run(render_copy, "--layer", LAYER, "--matte-file", names, "-o", out)
    assert p.returncode == 0 and p.stderr == "", p.stderr  # no "not in the manifest" warning
    truth = Layer(render_copy, LAYER).matte_of_names(["ground", "comma, inside"])
    assert truth.max() > 0.99
    np.testing.assert_array_equal(read_matte(out), truth)
    assert oiio.ImageBuf(str(out)).spec().get_string_attribute("idmatte/matte_list") == \
        'ground, "comma, inside"'
    # A file of comments only is an empty list (a warning), not a list of comments.
    names.write_text("# nothing yet\n\n")
    p = run(render_copy, "--layer", LAYER, "--matte-file", names, "-o", out)
    assert p.returncode == 0 and "no entries" in p.stderr


def test_help_documents_the_rules(run):
    text = run("--help", check=0).stdout
    assert "lines starting with # are skipped" in text
    assert "idmatte --info a.exr b.exr" in text
    assert "(not with -v)" in text


# ---------------------------------------------------------------------------------------------
# 16. A # pattern that matches no file says what # means here

def test_hash_pattern_matching_nothing_gets_the_hint(run, render_file, tmp_path):
    for f in (1, 2):
        (tmp_path / f"shot.{f:04d}.exr").write_bytes(render_file.read_bytes())
    hint = "(# is one digit here: #### is four)"
    p = run(tmp_path / "shot.#.exr", "--layer", LAYER, "--matte", "ground",
            "-o", tmp_path / "m.#.exr")
    error(p, "shot.#.exr", "no files match this sequence", hint)
    p = run(tmp_path / "shot.#.exr", "--frames", "1-2", "--layer", LAYER, "--matte", "ground",
            "-o", tmp_path / "m.#.exr")
    assert p.returncode == 1
    assert "missing frames 1-2 (2 frames) " + hint in p.stderr, p.stderr
    # Some frames there: the frames are missing, the width is not the question.
    p = run(tmp_path / "shot.####.exr", "--frames", "1-3", "--layer", LAYER, "--matte", "ground",
            "-o", tmp_path / "m.####.exr")
    assert p.returncode == 1 and "missing frame 3" in p.stderr and hint not in p.stderr
    assert (tmp_path / "m.0001.exr").exists() and (tmp_path / "m.0002.exr").exists()
