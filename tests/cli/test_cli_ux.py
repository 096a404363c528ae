# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The command line as a first-time user meets it (issue 12): typos get a "did you mean",
doubtful lists a warning (an error with --strict), results nobody writes an error, and the
output options behave as oiiotool's. Each test checks the exit code, the one message line and
which files exist afterwards; pixel checks use the independent numpy truth (cli_truth.py)."""

import json

import numpy as np
import OpenImageIO as oiio
import pytest

from cli_truth import Layer

CORNELL = "cornellBox_CryptoWildcard.0001.exr"


def one_line(text, *words):
    lines = text.strip().splitlines()
    assert len(lines) == 1, text
    for w in words:
        assert str(w) in lines[0], (w, lines[0])
    return lines[0]


def error(p, *words):
    """Exit 2, nothing on stdout, one line on stderr holding `words`."""
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    assert p.stdout == ""
    line = one_line(p.stderr, *words)
    assert line.startswith("idmatte: error: ")
    return line


def warning(p, *words):
    """Exit 0 and exactly one warning line holding `words`."""
    assert p.returncode == 0, (p.returncode, p.stdout, p.stderr)
    line = one_line(p.stderr, *words)
    assert line.startswith("idmatte: warning: ")
    return line


def read_matte(path):
    buf = oiio.ImageBuf(str(path))
    return buf.get_pixels(oiio.FLOAT)[:, :, 0], buf.spec()


# ---------------------------------------------------------------------------------------------
# Grammar: modifiers combine, typos get suggestions

def test_modifiers_combine(run, psyop):
    f = psyop / CORNELL
    j = json.loads(run(f, "--info:format=json:check=1", check=0).stdout)
    assert j["problems"] == [] and j["layers"][0]["name"] == "uCryptoWildcard"
    # A misspelt second modifier is named, not swallowed into the first one's value.
    p = run(f, "--info:format=json:chek=1")
    error(p, "unknown modifier 'chek'", "did you mean 'check'?")


def test_modifiers_combine_on_output(run, render_file, tmp_path):
    out = tmp_path / "m.exr"
    run(render_file, "--layer", "CryptoObject", "--matte", "ground", "-o:type=half:compression=piz",
        out, check=0)
    spec = oiio.ImageInput.open(str(out)).spec()
    assert spec.format == oiio.HALF and spec.getattribute("compression") == "piz"


def test_unknown_option_did_you_mean(run, render_file):
    error(run(render_file, "--lyer", "CryptoObject"), "--lyer", "unknown option",
          "did you mean '--layer'?")
    # Nothing close: no guess, just the pointer to --help.
    line = error(run(render_file, "--frobnicate"), "--frobnicate", "unknown option", "--help")
    assert "did you mean" not in line


def test_unknown_layer_did_you_mean(run, render_file, tmp_path):
    out = tmp_path / "m.exr"
    p = run(render_file, "--layer", "CryptoObjekt", "--matte", "ground", "-o", out)
    error(p, "no layer 'CryptoObjekt'", "did you mean 'CryptoObject'?")
    assert not out.exists()


# ---------------------------------------------------------------------------------------------
# Lists: nothing silent

@pytest.mark.parametrize("entry", ["<zzz>", "<>", "<0.25", "<inf>", "<1e50>"])
def test_malformed_raw_id_is_an_error(run, render_file, tmp_path, entry):
    out = tmp_path / "m.exr"
    p = run(render_file, "--layer", "CryptoObject", "--matte", f"ground, {entry}", "-o", out)
    error(p, f"'{entry}'", "raw id")
    assert not out.exists()


def test_malformed_raw_id_in_names_file(run, render_file, tmp_path):
    names = tmp_path / "names.txt"
    names.write_text("ground\n<zzz>\n")
    out = tmp_path / "m.exr"
    error(run(render_file, "--layer", "CryptoObject", "--matte-file", names, "-o", out),
          "'<zzz>'", "names.txt")
    assert not out.exists()


def test_empty_list_warns_and_strict_refuses(run, render_file, tmp_path):
    out = tmp_path / "m.exr"
    p = run(render_file, "--layer", "CryptoObject", "--matte", "", "-o", out)
    warning(p, "--matte ''", "empty")
    m, _ = read_matte(out)
    assert m.shape == (64, 96) and not m.any()
    out.unlink()
    p = run(render_file, "--strict", "--layer", "CryptoObject", "--matte", "", "-o", out)
    error(p, "empty", "--strict")
    assert not out.exists()


def test_name_missing_from_manifest_warns(run, render_file, tmp_path):
    truth = Layer(render_file, "CryptoObject")
    assert "ground" in truth.manifest and "grund" not in truth.manifest
    out = tmp_path / "m.exr"
    p = run(render_file, "--layer", "CryptoObject", "--matte", "body, grund", "-o", out)
    warning(p, "'grund' is not in the manifest", "did you mean 'ground'?", "CryptoObject")
    # Still written, with the name matched by its hash (as Nuke does): here that is body alone.
    m, _ = read_matte(out)
    np.testing.assert_array_equal(m, truth.matte_of_names(["body", "grund"]))
    np.testing.assert_array_equal(m, truth.matte_of_names(["body"]))
    out.unlink()
    p = run(render_file, "--strict", "--layer", "CryptoObject", "--matte", "body, grund",
            "-o", out)
    line = error(p, "'grund' is not in the manifest", "--strict")
    assert line.count(str(render_file)) == 1, line  # the file named once, as in the warning
    assert not out.exists()


def test_list_that_selects_no_pixel_warns(run, render_file, tmp_path):
    out = tmp_path / "m.exr"
    p = run(render_file, "--layer", "CryptoObject", "--matte", "<0.5>", "-o", out)
    warning(p, "'<0.5>' selects no pixel")
    assert out.exists() and not read_matte(out)[0].any()
    out.unlink()
    p = run(render_file, "--strict", "--layer", "CryptoObject", "--matte", "nothing*",
            "-o", out)
    assert p.returncode == 2 and "matches no name" in p.stderr and not out.exists()


def test_clean_list_prints_nothing(run, render_file, tmp_path):
    out = tmp_path / "m.exr"
    p = run(render_file, "--strict", "--layer", "CryptoObject", "--matte", "ground", "-o", out)
    assert p.returncode == 0 and p.stderr == "" and p.stdout == ""
    assert read_matte(out)[0].any()


# ---------------------------------------------------------------------------------------------
# Results that are never written; an input alone

def test_result_never_written_is_an_error(run, render_file, tmp_path):
    error(run(render_file, "--layer", "CryptoObject", "--matte", "ground"),
          "--matte 'ground'", "never written", "add -o PATH")
    # A result replaced before any -o wrote it is lost just the same.
    out = tmp_path / "k.exr"
    p = run(render_file, "--layer", "CryptoObject", "--matte", "ground", "--keyable", "-o", out)
    error(p, "--matte 'ground'", "add -o PATH")
    assert not out.exists()
    # A pick prints its list: that is its output.
    p = run(render_file, "--layer", "CryptoObject", "--matte", "ground", "--pick", "30,30",
            check=0)
    assert p.stdout.strip() == "ground, body"


def test_input_alone_prints_its_info(run, psyop):
    f = psyop / CORNELL
    alone = run(f, check=0)
    assert alone.stdout == run(f, "--info", check=0).stdout
    assert "layer 'uCryptoWildcard'" in alone.stdout


# ---------------------------------------------------------------------------------------------
# --pick coordinates

def test_pick_outside_the_image_names_its_size(run, render_file):
    p = run(render_file, "--layer", "CryptoObject", "--pick", "5000,10")
    error(p, "--pick 5000,10", "outside the image", "96x64", "from the top", str(render_file))
    p = run(render_file, "--layer", "CryptoObject", "--pick", "10,64:origin=bottom")
    error(p, "outside the image", "96x64", "bottom")


def test_pick_origin_bottom_is_nukes_y(run, render_file):
    truth = Layer(render_file, "CryptoObject")
    names = {v: k for k, v in truth.manifest.items()}
    h = truth.ids.shape[1]
    # Ground covers the bottom rows, the top rows are empty: y=5 from the bottom is ground.
    x, y_bottom = 5, 5
    rank0 = int(truth.ids[0, h - 1 - y_bottom, x])
    assert names[rank0] == "ground" and truth.ids[0, y_bottom, x] == 0
    p = run(render_file, "--layer", "CryptoObject", "--pick", f"{x},{y_bottom}:origin=bottom",
            check=0)
    assert p.stdout.strip() == "ground"
    top = run(render_file, "--layer", "CryptoObject", "--pick", f"{x},{h - 1 - y_bottom}",
              check=0)
    assert top.stdout == p.stdout


# ---------------------------------------------------------------------------------------------
# Outputs

def test_uint8_exr_is_refused(run, render_file, tmp_path):
    out = tmp_path / "m.exr"
    error(run(render_file, "--layer", "CryptoObject", "--matte", "ground", "-o:type=uint8", out),
          "EXR holds no uint8", str(out))
    error(run(render_file, "-d", "uint8", "--layer", "CryptoObject", "--matte", "ground",
              "-o", out), "EXR holds no uint8")
    assert not out.exists()


def test_modifier_on_the_path_says_where_it_goes(run, render_file, tmp_path):
    out = tmp_path / "m.exr"
    p = run(render_file, "--layer", "CryptoObject", "--matte", "ground", "-o", f"{out}:type=half")
    error(p, "modifiers go on the option", f"-o:type=half {out}")
    assert not any(tmp_path.iterdir())


def test_d_sets_the_type_of_following_outputs(run, render_file, tmp_path):
    a, b, c = tmp_path / "a.exr", tmp_path / "b.exr", tmp_path / "c.png"
    run(render_file, "--layer", "CryptoObject", "--matte", "ground", "-o", a, "-d", "half",
        "-o", b, "-o:type=uint8", c, check=0)
    assert oiio.ImageInput.open(str(a)).spec().format == oiio.FLOAT
    assert oiio.ImageInput.open(str(b)).spec().format == oiio.HALF
    assert oiio.ImageInput.open(str(c)).spec().format == oiio.UINT8
    np.testing.assert_allclose(read_matte(b)[0], read_matte(a)[0], atol=1e-3)
    error(run(render_file, "-d", "hlf"), "-d hlf", "did you mean 'half'?")


def test_compression(run, render_file, tmp_path):
    base = [render_file, "--layer", "CryptoObject"]
    for codec in ("zips", "piz", "none"):
        out = tmp_path / f"m_{codec}.exr"
        run(*base, "--matte", "ground", f"-o:compression={codec}", out, check=0)
        assert oiio.ImageInput.open(str(out)).spec().getattribute("compression") == codec
    # Lossy is for colour images only, never ids or coverage.
    for cmd in (["--matte", "ground"], ["--keyable"], ["--decrypt"]):
        out = tmp_path / "lossy.exr"
        error(run(*base, *cmd, "-o:compression=dwaa", out), "lossy", "zip")
        assert not out.exists()
    out = tmp_path / "p.exr"
    run(*base, "--preview", "-o:compression=dwaa:45", out, check=0)
    assert oiio.ImageInput.open(str(out)).spec().getattribute("compression").startswith("dwaa")
    error(run(*base, "--preview", "-o:compression=pizz", out), "did you mean 'piz'?")
    # A zlib level changes the bytes, never the matte; a level nothing takes is refused.
    want = read_matte(tmp_path / "m_piz.exr")[0]
    sizes = {}
    for level in (1, 9):
        out = tmp_path / f"m_zip{level}.exr"
        run(*base, "--matte", "ground", f"-o:compression=zip:{level}", out, check=0)
        assert oiio.ImageInput.open(str(out)).spec().getattribute("compression") == "zip"
        assert np.array_equal(read_matte(out)[0], want)
        sizes[level] = out.stat().st_size
    assert sizes[1] > sizes[9], sizes  # the level reached the writer
    for bad, words in (("zip:0", "1 to 9"), ("zip:10", "1 to 9"), ("zips:fast", "1 to 9"),
                       ("piz:3", "'piz' takes no level"), ("dwaa:-5", "positive")):
        out = tmp_path / "bad.exr"
        cmd = ["--preview"] if bad.startswith("dwa") else ["--matte", "ground"]
        error(run(*base, *cmd, f"-o:compression={bad}", out), f"-o:compression={bad}", words)
        assert not out.exists()


def test_keyable_to_a_picture_is_refused(run, render_file, tmp_path):
    for ext in ("png", "tif", "jpg"):
        out = tmp_path / f"k.{ext}"
        error(run(render_file, "--layer", "CryptoObject", "--keyable", "-o", out),
              "channel B", ".exr", "preview")
        assert not out.exists()
    out = tmp_path / "k.exr"
    error(run(render_file, "--layer", "CryptoObject", "--keyable", "-o:type=half", out),
          "half")


def test_dry_run_touches_nothing(run, render_file, tmp_path):
    out, kept = tmp_path / "m.exr", tmp_path / "k.exr"
    kept.write_bytes(b"old")
    p = run("-n", render_file, "--layer", "CryptoObject", "--matte", "ground", "-o", out,
            "--keyable", "-o", kept, check=0)
    lines = p.stdout.splitlines()
    assert lines[0].startswith("idmatte: dry run")
    assert f"read   {render_file}" in lines
    assert f"write  {out}" in lines
    assert f"write  {kept}   (exists: overwritten)" in lines
    assert p.stderr == ""
    assert not out.exists() and kept.read_bytes() == b"old"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["k.exr"]


def test_no_clobber_keeps_existing_outputs(run, render_file, tmp_path):
    old, new = tmp_path / "old.exr", tmp_path / "new.exr"
    old.write_bytes(b"keep me")
    p = run("--no-clobber", render_file, "--layer", "CryptoObject", "--matte", "ground",
            "-o", old, "-o", new)
    warning(p, str(old), "not overwritten", "--no-clobber")
    assert old.read_bytes() == b"keep me" and read_matte(new)[0].any()
    # The same files again: both exist now, both are left alone.
    before = new.read_bytes()
    p = run("--no-clobber", render_file, "--layer", "CryptoObject", "--matte", "body",
            "-o", old, "-o", new, check=0)
    assert p.stderr.count("not overwritten") == 2 and new.read_bytes() == before


# ---------------------------------------------------------------------------------------------
# Help

def test_help_states_the_conventions(run):
    h = run("--help", check=0).stdout
    assert "y counts DOWN from the top" in h and ":origin=" in h and "as Nuke does" in h
    assert "# is ONE digit" in h
    assert "Exit codes: 0 ok" in h and "; 1 " in h and "; 2 bad usage" in h
    for o in ("-n, --dry-run", "--no-clobber", "-d TYPE", ":compression="):
        assert o in h, o


# ---------------------------------------------------------------------------------------------
# Decrypt file names

def test_split_decrypt_keeps_utf8_file_names(run, psyop, tmp_path):
    f = psyop / "special_chars.exr"
    truth = Layer(f, "special_chars")
    out = tmp_path / "mattes"
    out.mkdir()
    p = run(f, "--decrypt:split=1", "-o", out / "{name}.exr", check=0)
    assert p.stderr == ""
    names = sorted(x.name for x in out.iterdir())
    # Only the slash is replaced and the trailing spaces dropped; Cyrillic, quotes, commas and
    # inner spaces stay.
    assert names == sorted(["равнина.exr", "name_containing_slash.exr",
                            'name containing a "quote".exr', "name, with, comma.exr"])
    m, spec = read_matte(out / "равнина.exr")
    assert spec.getattribute("idmatte/matte_list") == "равнина"
    np.testing.assert_array_equal(m, truth.matte([truth.manifest["равнина"]]))
    # One EXR: channel names stay ASCII for Nuke, the real names in the header.
    one = tmp_path / "all.exr"
    run(f, "--decrypt", "-o", one, check=0)
    spec = oiio.ImageInput.open(str(one)).spec()
    assert all(c.isascii() for n in spec.channelnames for c in n)
    assert "равнина" in json.loads(spec.getattribute("idmatte/channel_names")).values()


# ---------------------------------------------------------------------------------------------
# Finding names

def test_info_names_lists_every_name_with_its_id(run, psyop):
    f = psyop / "multichannel.exr"
    layers = ("crypto_asset", "crypto_material", "crypto_object")
    truths = {n: Layer(f, n) for n in layers}
    j = json.loads(run(f, "--info:format=json:names=1", check=0).stdout)
    assert [L["name"] for L in j["layers"]] == list(layers)
    for L in j["layers"]:
        want = {name: f"{i:08x}" for name, i in truths[L["name"]].manifest.items()}
        assert L["manifest"]["entries"] == want and L["manifest"]["names"] == len(want)
    # Without names=1 there is no entries field (the summary stays small).
    j = json.loads(run(f, "--info:format=json", check=0).stdout)
    assert all("entries" not in L["manifest"] for L in j["layers"])


def test_info_names_text_and_verbose(run, psyop):
    f = psyop / CORNELL
    truth = Layer(f, "uCryptoWildcard")
    text = run(f, "--info:names=1", check=0).stdout
    lines = text.splitlines()
    for name, i in truth.manifest.items():
        assert f"      {i:08x}  {name}" in lines, name
    plain = run(f, "--info", check=0).stdout
    assert len(text.splitlines()) == len(plain.splitlines()) + len(truth.manifest)
    # -v adds the same detail, with --info and for an input alone.
    assert run(f, "--info", "-v", check=0).stdout == text
    assert run("-v", f, check=0).stdout == text


# ---------------------------------------------------------------------------------------------
# --premult metadata

def test_premult_copies_only_metadata_of_its_channels(run, psyop, tmp_path):
    f = psyop / "multichannel.exr"  # three crypto layers besides the beauty
    out, kept = tmp_path / "rgba.exr", tmp_path / "rgba_kept.exr"
    run(f, "--layer", "crypto_object", "--matte", "*", "--premult", "-o", out, check=0)
    spec = oiio.ImageInput.open(str(out)).spec()
    assert list(spec.channelnames) == ["R", "G", "B", "A"]
    assert not [a.name for a in spec.extra_attribs if a.name.startswith("cryptomatte/")]
    assert spec.getattribute("idmatte/layer") == "crypto_object"
    run(f, "--layer", "crypto_object", "--matte", "*", "--premult", "-o:keep-metadata=1", kept,
        check=0)
    spec = oiio.ImageInput.open(str(kept)).spec()
    names = {a.name: a.value for a in spec.extra_attribs if a.name.startswith("cryptomatte/")}
    assert "crypto_object" in names.values() and len(names) >= 2


def test_verbose_timing_line_does_not_call_a_failure_done(run, tmp_path):
    p = run(tmp_path / "none.exr", "--info", "-v")
    assert p.returncode == 2, p.stderr
    assert "no such file" in p.stderr
    assert "done in" not in p.stderr and "idmatte: failed after" in p.stderr
