# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The CLI and the Python API are two front ends over one operations layer: the same request
gives the same file, byte for byte (so the same header text), the same --info model, the same
beauty. And colour written for display treats premultiplied colour as premultiplied. Truth is
computed independently (cli_truth.py, tests/support/idmatte_reference.py)."""

import json

import numpy as np
import OpenImageIO as oiio
import pytest

import idmatte
from cli_truth import Layer, expand_to_display, read_image, srgb_encode


def attrs(path):
    spec = oiio.ImageInput.open(str(path)).spec()
    return {a.name: a.value for a in spec.extra_attribs}


def test_matte_same_file_from_cli_and_python(run, psyop, tmp_path):
    f = psyop / "multichannel.exr"
    truth = Layer(f, "crypto_object")
    names = sorted(truth.manifest)[:3]
    entries = [idmatte.escape_name(n) for n in names] + ["*wild*"]
    text = idmatte.format_list(entries)
    cli, py = tmp_path / "cli.exr", tmp_path / "py.exr"
    run(f, "--layer", "crypto_object", "--matte", text, "-o", cli, check=0)
    idmatte.open(str(f)).layer("crypto_object").save_matte(entries, py)
    assert cli.read_bytes() == py.read_bytes()
    a = attrs(py)
    assert a["idmatte/matte_list"] == text
    assert a["idmatte/layer"] == "crypto_object"
    assert a["idmatte/source"] == str(f)
    assert a["Software"] == f"idmatte {idmatte.__version__}"
    assert not any(k.startswith("cryptomatte/") for k in a)


def test_decrypt_same_file_from_cli_and_python(run, psyop, tmp_path):
    f = psyop / "special_chars.exr"
    truth = Layer(f, "special_chars")
    cli, py = tmp_path / "cli.exr", tmp_path / "py.exr"
    run(f, "--decrypt", "-o", cli, check=0)
    L = idmatte.open(str(f)).layer()
    assert L.decrypt().save(py) == [str(py)]
    assert cli.read_bytes() == py.read_bytes()
    a = attrs(py)
    # The manifest of the decrypted names, as the reference serialises it (sorted, compact).
    want = "{" + ",".join(json.dumps(n, ensure_ascii=False) + ":" + json.dumps(f"{v:08x}")
                          for n, v in sorted(truth.manifest.items())) + "}"
    assert a["idmatte/manifest"] == want
    channels = json.loads(a["idmatte/channel_names"])
    assert sorted(channels.values()) == sorted(truth.manifest)
    px, spec = read_image(py)
    order = list(spec.channelnames)  # EXR keeps channels sorted by name
    assert sorted(order) == sorted(channels)
    for ch, name in channels.items():
        np.testing.assert_array_equal(px[:, :, order.index(ch)],
                                      truth.matte([truth.manifest[name]]))


def test_split_decrypt_same_files_from_cli_and_python(run, psyop, tmp_path):
    f = psyop / "special_chars.exr"
    truth = Layer(f, "special_chars")
    (tmp_path / "cli").mkdir()
    (tmp_path / "py").mkdir()
    run(f, "--decrypt:split=1", "-o", tmp_path / "cli" / "{name}.exr", check=0)
    written = idmatte.open(str(f)).layer().decrypt().save(tmp_path / "py" / "{name}.exr",
                                                          split=True)
    cli_files = sorted(p.name for p in (tmp_path / "cli").iterdir())
    assert sorted(p.rsplit("/", 1)[1] for p in written) == cli_files
    assert len(cli_files) == len(truth.manifest)
    seen = set()
    for name in cli_files:
        b = (tmp_path / "py" / name).read_bytes()
        assert (tmp_path / "cli" / name).read_bytes() == b
        a = attrs(tmp_path / "py" / name)
        entry = a["idmatte/matte_list"]
        (real,) = [n for n in truth.manifest if idmatte.format_list([idmatte.escape_name(n)]) == entry]
        seen.add(real)
        np.testing.assert_array_equal(read_image(tmp_path / "py" / name)[0][:, :, 0],
                                      truth.matte([truth.manifest[real]]))
    assert seen == set(truth.manifest)


@pytest.mark.parametrize("check", [False, True])
def test_info_same_model(run, psyop, check):
    for name in ("multichannel.exr", "sidecar_manifest.exr"):
        f = psyop / name
        args = [f, f"--info:format=json:check={int(check)}"]
        p = run(*args)
        assert p.returncode in (0, 1)
        assert json.loads(p.stdout) == idmatte.open(str(f)).info(check)


def test_beauty_and_premult(psyop):
    f = psyop / "multichannel.exr"
    truth = Layer(f, "crypto_object")
    file = idmatte.open(str(f))
    np.testing.assert_array_equal(file.beauty(), truth.beauty())
    names = sorted(truth.manifest)[:5]
    want = truth.beauty() * truth.matte([truth.manifest[n] for n in names])[:, :, None]
    np.testing.assert_allclose(file.layer("crypto_object").premult(names), want, rtol=1e-6,
                               atol=1e-7)


def test_beauty_missing_is_an_error(psyop):
    with pytest.raises(idmatte.Error, match="no beauty channels R, G, B"):
        idmatte.open(str(psyop / "sidecar_manifest.exr")).beauty()


def test_premult_png_unpremultiplies_around_the_view(run, psyop, tmp_path):
    """The display colour of premultiplied RGBA is the view transform of the straight colour,
    premultiplied again: sRGB(rgb / a) * a, not sRGB(rgb)."""
    f = psyop / "multichannel.exr"
    truth = Layer(f, "crypto_object")
    names = sorted(truth.manifest)[:5]
    out = tmp_path / "pm.png"
    run(f, "--layer", "crypto_object", "--matte", ", ".join(idmatte.escape_name(n) for n in names),
        "--premult", "-o", out, check=0)
    px, spec = read_image(out)
    assert spec.format == oiio.UINT16 and spec.nchannels == 4
    rgba = truth.beauty() * truth.matte([truth.manifest[n] for n in names])[:, :, None]
    rgba = expand_to_display(rgba, truth.data_window, truth.display_window)
    a = rgba[:, :, 3:4]
    straight = np.divide(rgba[:, :, :3], a, out=np.zeros_like(rgba[:, :, :3]), where=a > 0)
    want = np.clip(srgb_encode(straight), 0, 1) * a
    half = (a[:, :, 0] > 0.05) & (a[:, :, 0] < 0.95)
    assert half.sum() > 20  # there are half-transparent pixels to judge by
    np.testing.assert_allclose(px[:, :, :3][half], np.clip(want, 0, 1)[half], atol=3 / 65535)
    np.testing.assert_allclose(px[:, :, 3], np.clip(a[:, :, 0], 0, 1), atol=1 / 65535)
    # The old behaviour, sRGB of the premultiplied colour, is far from it.
    wrong = np.clip(srgb_encode(rgba[:, :, :3]), 0, 1)
    assert np.abs(px[:, :, :3][half] - wrong[half]).max() > 0.05
