# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Layer.from_imagebuf: a Python host keys the OpenImageIO ImageBuf it holds, with no temporary
file. Truth is the independent reader (idmatte_reference) over the same pixels, and ids must
come through as the same 32-bit patterns."""

from fnmatch import fnmatchcase

import numpy as np
import OpenImageIO as oiio
import pytest
from idmatte_reference import crypto_pixels, hash_name, layer_attributes, layer_key, \
    matte_of_ids, read_image, read_layer_truth, read_manifest

import idmatte

NAMES = ["bunny1:body", "bunny2:body", "set:ground"]


def test_a_buffer_read_from_a_file_keys_as_the_file_does(demo_render):
    buf = oiio.ImageBuf(str(demo_render))
    L = idmatte.Layer.from_imagebuf(buf, "CryptoObject")
    ids, cov = read_layer_truth(str(demo_render), "CryptoObject")
    got_ids, got_cov = L.ranks()
    np.testing.assert_array_equal(got_ids, ids)          # bit for bit
    np.testing.assert_array_equal(got_cov.view(np.uint32), cov.view(np.uint32))
    _, spec = read_image(str(demo_render))
    (attrs,) = [a for a in layer_attributes(spec).values() if a["name"] == "CryptoObject"]
    manifest = read_manifest(str(demo_render), attrs)
    for names in (["bunny1:body"], ["bunny*"], NAMES):
        wanted = {bits for name, bits in manifest.items()
                  if any(fnmatchcase(name, p) for p in names)}
        assert wanted
        np.testing.assert_allclose(L.matte(names), matte_of_ids(ids, cov, wanted), rtol=0,
                                   atol=1e-6)
    assert L.manifest == idmatte.open(demo_render).layer("CryptoObject").manifest
    assert L.path == str(demo_render)
    # The ranks were copied: the buffer may change or go.
    before = L.matte("bunny1:body").copy()
    buf.reset(oiio.ImageSpec(2, 2, 1, oiio.FLOAT))
    del buf
    np.testing.assert_array_equal(L.matte("bunny1:body"), before)


def pixels_buffer(manifest=True, window=(3, 2), fmt=oiio.FLOAT):
    """A buffer a host made in memory: two ranks of analytic ids over a 7x5 data window."""
    h, w = 5, 7
    a, b = hash_name("left"), hash_name("right")
    id0 = np.where(np.arange(w)[None, :] < 3, a, b).repeat(h, 0).astype(np.uint32)
    cov0 = np.full((h, w), 0.75, np.float32)
    id1 = np.where(id0 == a, b, a).astype(np.uint32)
    cov1 = np.full((h, w), 0.25, np.float32)
    pixels, names = crypto_pixels(h, w, [(id0, cov0), (id1, cov1)], layer="mem.CryptoObject")
    spec = oiio.ImageSpec(w, h, len(names), oiio.FLOAT)
    spec.channelnames = tuple(names)
    spec.x, spec.y = window
    key = layer_key("mem.CryptoObject")
    spec.attribute(f"cryptomatte/{key}/name", "mem.CryptoObject")
    spec.attribute(f"cryptomatte/{key}/hash", "MurmurHash3_32")
    spec.attribute(f"cryptomatte/{key}/conversion", "uint32_to_float32")
    if manifest:
        spec.attribute(f"cryptomatte/{key}/manifest",
                       f'{{"left": "{a:08x}", "right": "{b:08x}"}}')
    buf = oiio.ImageBuf(spec)
    buf.set_pixels(oiio.ROI(window[0], window[0] + w, window[1], window[1] + h, 0, 1, 0,
                            len(names)), pixels)
    if fmt != oiio.FLOAT:
        converted = oiio.ImageBuf()
        converted.copy(buf, fmt)
        buf = converted
    return buf, (id0, cov0, id1, cov1)


def test_pixels_made_in_memory():
    buf, (id0, cov0, id1, cov1) = pixels_buffer()
    L = idmatte.Layer.from_imagebuf(buf, "CryptoObject")  # a suffix, as for files
    assert L.name == "mem.CryptoObject" and L.data_window == (3, 2, 10, 7)
    assert L.manifest == {"left": idmatte.id_hex("left"), "right": idmatte.id_hex("right")}
    left = np.where(id0 == hash_name("left"), cov0, 0) + np.where(id1 == hash_name("left"), cov1, 0)
    np.testing.assert_array_equal(L.matte("left"), left.astype(np.float32))
    np.testing.assert_array_equal(L.matte("l*"), left.astype(np.float32))
    assert L.pick(3, 2)["name"] == "left" and L.pick(9, 6)["name"] == "right"
    only = idmatte.Layer.from_imagebuf(buf)  # the only layer
    np.testing.assert_array_equal(only.matte("right"), L.matte("right"))


def test_a_manifest_given_replaces_the_buffers():
    buf, _ = pixels_buffer(manifest=False)
    bare = idmatte.Layer.from_imagebuf(buf, "CryptoObject")
    assert bare.manifest == {}
    assert not bare.matte("l*").any()  # a wildcard needs names
    named = idmatte.Layer.from_imagebuf(buf, "CryptoObject",
                                        manifest={"left": idmatte.id_hex("left")})
    assert named.manifest == {"left": idmatte.id_hex("left")}
    np.testing.assert_array_equal(named.matte("l*"), named.matte("left"))
    assert named.matte("left").max() == 0.75
    with pytest.raises(TypeError, match="manifest: expected a dict"):
        idmatte.Layer.from_imagebuf(buf, "CryptoObject", manifest="left")


def test_refusals_say_what_is_wrong(tmp_path, demo_render):
    with pytest.raises(idmatte.UsageError, match=r"^ImageBuf: the ImageBuf holds no image$"):
        idmatte.Layer.from_imagebuf(oiio.ImageBuf())
    with pytest.raises(TypeError, match=r"expected an OpenImageIO\.ImageBuf, got str.*idmatte\.open"):
        idmatte.Layer.from_imagebuf(str(demo_render))
    with pytest.raises(idmatte.InputError, match="missing.exr"):
        idmatte.Layer.from_imagebuf(oiio.ImageBuf(str(tmp_path / "missing.exr")))
    buf, _ = pixels_buffer()
    with pytest.raises(idmatte.UsageError, match="no layer 'CryptoAsset'"):
        idmatte.Layer.from_imagebuf(buf, "CryptoAsset")
    L = idmatte.Layer.from_imagebuf(buf)
    with pytest.raises(idmatte.UsageError, match="made in memory has no beauty"):
        L.premult("left")


@pytest.mark.parametrize("fmt", ["half", "uint16"])
def test_a_buffer_held_in_another_type_is_refused_for_what_it_is(demo_render, fmt):
    """Ids converted by value are other ids: the buffer is at fault, not the file."""
    buf = oiio.ImageBuf(str(demo_render))
    assert buf.read(force=True, convert=oiio.TypeDesc(fmt))
    L = idmatte.Layer.from_imagebuf(buf, "CryptoObject")
    with pytest.raises(idmatte.FormatError) as e:
        L.matte("bunny1:body")
    message = str(e.value)
    assert f"the ImageBuf holds its pixels as {fmt}" in message and "read the image as float" \
        in message, message
    assert "corrupt" not in message
    # Built in memory and converted: the same.
    held, _ = pixels_buffer(fmt=oiio.TypeDesc(fmt))
    with pytest.raises(idmatte.FormatError, match=f"holds its pixels as {fmt}"):
        idmatte.Layer.from_imagebuf(held).matte("left")


def test_ids_stored_as_half_in_the_file_are_the_files_fault(tmp_path):
    from idmatte_reference import write_crypto_exr

    ids = np.full((3, 4, 2), hash_name("a"), np.uint32)
    cov = np.ones((3, 4, 2), np.float32)
    path = write_crypto_exr(tmp_path / "half.exr", ids, cov, id_type="half")
    buf = oiio.ImageBuf(str(path))
    assert buf.read(force=True, convert=oiio.FLOAT)  # float in memory, half in the file
    with pytest.raises(idmatte.FormatError, match="half.*corrupt"):
        idmatte.Layer.from_imagebuf(buf).matte("a")
