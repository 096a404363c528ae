# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The README's Python examples, run as written (on a scene rendered here), so they never rot.

Each EXAMPLE is a self-contained snippet; `render.exr` is the demo scene in the working folder.
Keep the README's "Python" section in step with these strings."""

import os
import textwrap

import pytest

EXAMPLE_MATTE = '''
import idmatte
f = idmatte.open("render.exr")          # lazy: reads header and manifest only
print(f.layers)                         # ['CryptoAsset', 'CryptoMaterial', 'CryptoObject']
L = f.layer("CryptoObject")
print(L.depth, L.data_window, L.display_window)   # windows: (xbegin, ybegin, xend, yend)
m = L.matte(["bunny1:*", "set:ground"]) # numpy float32 (height, width) over the data window
m2 = L.matte('bunny*, "comma, inside"') # a Nuke-style list string works too
star = L.matte([idmatte.escape_name("star*name")])  # a name with wildcard characters, literally
print(m.shape, m.dtype, float(star.max()))
'''

EXAMPLE_LISTS = '''
import idmatte
assert idmatte.parse_list('a, "b c"') == ['a', 'b c']
assert idmatte.format_list(['a', 'b c']) == 'a, "b c"'
assert idmatte.escape_name('a*b') == 'a\\\\*b'
assert idmatte.id_hex("bunny") == "13851a76"
print(idmatte.name_to_id("bunny"))       # the float32 id, as files store it
'''

EXAMPLE_PICK = '''
import idmatte
L = idmatte.open("render.exr").layer("CryptoObject")
p = L.pick(40, 70)                      # {'id': ..., 'name': ..., 'coverage': ..., 'list': ...}
print(p["name"], p["coverage"])
p = L.pick(60, 60, current=p["list"])   # add the next id under the cursor to that list
print(p["list"])
keyable = L.keyable()                   # (h, w, 3): R, G id colours, B the rank-0 id
preview = L.preview("colors", highlight=p["entries"])
print(idmatte.id_hex(keyable[70, 40, 2]))
'''

EXAMPLE_DECRYPT = '''
import idmatte
L = idmatte.open("render.exr").layer("CryptoObject")
mattes = L.decrypt()                    # {name: matte}, cropped inside
for name in mattes:
    crop, bbox = mattes.crop(name)      # the cropped matte and its (xbegin, ybegin, xend, yend)
    print(name, bbox, float(crop.sum()))
full = mattes["bunny1:body"]            # expanded to (height, width) on access
idmatte.write_exr("bunny1_body.exr", full, like=L)
'''

EXAMPLE_RENDER_AND_JOBS = '''
import idmatte
from idmatte import jobs
scene = {"width": 64, "height": 48, "objects": [
    {"name": "bunny1:body", "shape": {"type": "disc", "center": [32, 24], "radius": 10}}]}
for frame in (1, 2, 3):
    scene["objects"][0]["shape"]["center"][0] = 20 + 5 * frame
    idmatte.render(scene, f"shot.{frame:04d}.exr")
report = jobs.extract_sequence("shot.####.exr", "1-3", "CryptoObject", ["bunny1:*"],
                               "matte.####.exr")    # client=dask.distributed.Client(...) for a cluster
print(report.summary())                 # "3 written, 0 failed"
'''

EXAMPLE_OIIO = '''
import OpenImageIO as oiio
import idmatte
L = idmatte.open("render.exr").layer("CryptoObject")
buf = idmatte.to_imagebuf(L.matte("bunny*"), like=L)   # an oiio.ImageBuf, windows kept
buf = oiio.ImageBufAlgo.mul(buf, 0.5)
half = idmatte.from_imagebuf(buf)                       # back to numpy (h, w)
'''

EXAMPLES = {
    "matte": EXAMPLE_MATTE, "lists": EXAMPLE_LISTS, "pick": EXAMPLE_PICK,
    "decrypt": EXAMPLE_DECRYPT, "render_and_jobs": EXAMPLE_RENDER_AND_JOBS, "oiio": EXAMPLE_OIIO,
}


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_example_runs(name, demo_render, tmp_path, capsys):
    os.symlink(demo_render, tmp_path / "render.exr")
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        exec(compile(textwrap.dedent(EXAMPLES[name]), f"<example {name}>", "exec"), {})
    finally:
        os.chdir(cwd)
    out = capsys.readouterr().out
    if name == "matte":
        assert "['CryptoAsset', 'CryptoMaterial', 'CryptoObject']" in out
        assert "(120, 160) float32" in out
    if name == "render_and_jobs":
        assert "3 written, 0 failed" in out
        assert sorted(p.name for p in tmp_path.glob("matte.*.exr")) == [
            "matte.0001.exr", "matte.0002.exr", "matte.0003.exr"]
    if name == "pick":
        assert "bunny1:body" in out
