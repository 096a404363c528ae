#!/usr/bin/python3
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Generate the seed corpora of the fuzz targets into a build folder (never the repository).

    make_seeds.py OUT_DIR [--fixtures DIR]

OUT_DIR/<target>/ gets small seeds: for fuzz_header, crops of the fixtures (metadata and channel
types kept, other attributes dropped, so each seed is a few KB) plus synthetic files covering
every layout in FORMAT.md (exr/ prefix, sidecars, half ids, odd depth, multipart, tiled, ...);
for the text targets, lists, patterns, manifests and scenes from FORMAT.md and INTERFACE.md.
"""
import argparse
import json
import os
import shutil
import sys

import numpy as np
import OpenImageIO as oiio

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "reliability"))
import exrgen as g  # noqa: E402


def crop_fixture(src, dst, w=12, h=8):
    inp = oiio.ImageInput.open(src)
    if inp is None:
        return False
    parts = []
    sub = 0
    while inp.seek_subimage(sub, 0):
        spec = inp.spec()
        x0 = spec.x + max(0, spec.width // 2 - w // 2)
        y0 = spec.y + max(0, spec.height // 2 - h // 2)
        cw, ch = min(w, spec.width), min(h, spec.height)
        data = inp.read_image(sub, 0, 0, spec.nchannels, oiio.FLOAT)
        data = data[y0 - spec.y:y0 - spec.y + ch, x0 - spec.x:x0 - spec.x + cw, :]
        out = oiio.ImageSpec(cw, ch, spec.nchannels, oiio.FLOAT)
        out.channelnames = spec.channelnames
        out.channelformats = spec.channelformats or tuple([spec.format] * spec.nchannels)
        out.x, out.y = x0, y0
        out.full_x, out.full_y, out.full_width, out.full_height = (
            spec.full_x, spec.full_y, spec.full_width, spec.full_height)
        for p in spec.extra_attribs:
            if "cryptomatte/" in p.name:
                out.attribute(p.name, p.value)
        out.attribute("compression", "zip")
        parts.append((out, np.ascontiguousarray(data)))
        sub += 1
    inp.close()
    o = oiio.ImageOutput.create(dst)
    ok = o.open(dst, parts[0][0]) if len(parts) == 1 else o.open(dst, [p[0] for p in parts])
    for i, (s, d) in enumerate(parts):
        if i:
            o.open(dst, s, "AppendSubimage")
        o.write_image(d)
    o.close()
    return ok


def header_seeds(out, fixtures):
    names = ["bunny", "cube", "set", 'we"ird', "tab\there", "ns:obj", "равнина"]
    psyop = os.path.join(fixtures, "psyop")
    if not os.path.isdir(psyop):
        sys.exit(f"make_seeds.py: fixtures not found at {psyop}")
    for f in sorted(os.listdir(psyop)):
        if not f.endswith(".exr"):
            continue
        src = os.path.join(psyop, f)
        if os.path.getsize(src) < 20000:
            shutil.copyfile(src, os.path.join(out, f))  # the two debug images, whole
        crop_fixture(src, os.path.join(out, "crop_" + f))
    W, H = 6, 4
    g.write_simple(os.path.join(out, "inline.exr"), names=names, width=W, height=H)
    g.write_simple(os.path.join(out, "djb2.exr"), names=names, width=W, height=H, hash_kind="DJB2")
    g.write_simple(os.path.join(out, "depth1.exr"), depth=1, width=W, height=H)
    g.write_simple(os.path.join(out, "depth3.exr"), depth=3, width=W, height=H)
    g.write_simple(os.path.join(out, "depth20.exr"), depth=20, names=names, width=3, height=2)
    g.write_simple(os.path.join(out, "half_ids.exr"), id_type="half", width=W, height=H)
    g.write_simple(os.path.join(out, "lower.exr"), spelling="rgba", width=W, height=H)
    g.write_simple(os.path.join(out, "long.exr"), spelling="long", width=W, height=H)
    g.write_simple(os.path.join(out, "no_manifest.exr"), manifest=None, width=W, height=H)
    g.write_simple(os.path.join(out, "blender_manifest.exr"), width=W, height=H,
                   manifest='{"we"ird":"%s","tab\there":"%s"}' % (g.id_hex('we"ird'), g.id_hex("tab\there")))
    for n, side in (("sidecar", "manifest.json"), ("sidecar_blender", "blender.json"),
                    ("sidecar_empty", "empty.json"), ("sidecar_link", "link.json"),
                    ("sidecar_dotdot", "../outside.json"), ("sidecar_abs", "/etc/passwd.json"),
                    ("sidecar_missing", "nope.json"), ("sidecar_backslash", "a\\b.json")):
        g.write_simple(os.path.join(out, n + ".exr"), manifest=None, sidecar=side, width=W, height=H)
    g.write_simple(os.path.join(out, "data_window.exr"), width=W, height=H,
                   part_kw=dict(origin=(-3, 5), display=(0, 0, 4, 4)))
    g.write_simple(os.path.join(out, "tiled.exr"), width=W, height=H, part_kw=dict(tiled=(4, 4)))
    g.write_simple(os.path.join(out, "none.exr"), width=W, height=H, part_kw=dict(compression="none"))
    L = g.simple_layer("CryptoObject", names, W, H, depth=4)
    L.ids[0, 0, 0] = 0x7FC00000  # NaN id
    L.ids[0, 1, 0] = 0x7F800000  # inf id
    g.write_exr(os.path.join(out, "nan_ids.exr"), [dict(layers=[L], width=W, height=H)])
    A = g.simple_layer("CryptoObject", names, W, H, manifest=g.manifest_json(names))
    B = g.simple_layer("CryptoMaterial", ["fur", "metal"], W, H, manifest=g.manifest_json(["fur", "metal"]))
    g.write_exr(os.path.join(out, "two_layers.exr"), [dict(layers=[A, B], width=W, height=H)])
    g.write_exr(os.path.join(out, "multipart.exr"),
                [dict(layers=[A], width=W, height=H, extra={"name": "objects"}),
                 dict(layers=[B], width=W, height=H, extra={"name": "materials"})])
    P = g.simple_layer("ViewLayer.CryptoObject", names, W, H, manifest=g.manifest_json(names))
    P.extra = {}
    g.write_exr(os.path.join(out, "prefixed.exr"), [dict(layers=[P], width=W, height=H)])
    # exr/ prefixed attribute names, as some writers store them.
    Q = g.simple_layer("CryptoAsset", names, W, H)
    attrs = {"exr/" + k: v for k, v in g.Layer("CryptoAsset", Q.ids, Q.coverage,
                                                  manifest=g.manifest_json(names)).attributes().items()}
    Q.declare = False
    g.write_exr(os.path.join(out, "exr_prefix.exr"), [dict(layers=[Q], width=W, height=H, extra=attrs)])
    undeclared = g.simple_layer("CryptoObject", names, W, H, declare=False)
    g.write_exr(os.path.join(out, "no_metadata.exr"), [dict(layers=[undeclared], width=W, height=H)])
    nochan = g.simple_layer("CryptoObject", names, W, H, channels=False, manifest=g.manifest_json(names))
    g.write_exr(os.path.join(out, "no_channels.exr"), [dict(layers=[nochan], width=W, height=H)])


TEXT_SEEDS = {
    "fuzz_matte_list": [
        'str, "str with space", "with comma, and \\"quotes\\"", <123.45>',
        "*ster\\\\*sk", '"\\\\\\\\brack\\\\*\\\\[et\\\\]"', "bunny*, \"comma, inside\", <0.25>",
        "a,,b, ,c", '"a"b, "', "<6.0705627102e-17>", "bunny1:*, [ab]?c, \\[x\\]",
        "a\0b c\0\0\"q\"\0\\", "равнина, mädchen",
    ],
    "fuzz_match_entry": [
        "bunny*\0bunny1:body", "*\0", "?\0é", "[a-c]x\0bx", "[!a]*\0zz", "[]]\0]", "\\*\0*",
        "*a*a*a*a*a*b\0" + "a" * 64, "[\0[", "?[é-ü]*\0xö!", "a\\\0a\\", "[^\\]]\0x",
    ],
    "fuzz_manifest": [
        '{"bunny":"13851a76","cube":"d9682f08"}', '{}', '', '[]', '{"a":1,"b":null,"c":[1],"d":{}}',
        '{"a":"13851a76","a":"d9682f08"}', '{"x":"1234567"}', '{"x":"zzzzzzzz"}',
        '{"we"ird":"13851a76","tab\there":"d9682f08"}', '{"a":"13851a76", "b":"000586a5"}',
        '{"\\u00e9\\ud83d\\ude00":"13851a76"}', '{"\\ud800":"13851a76", "x"y":"00000000"}',
        '{"caf\udce9":"13851a76"}',
    ],
    "fuzz_scene": [
        json.dumps({"width": 8, "height": 6, "objects": []}),
        json.dumps({"version": 1, "width": 320, "height": 240, "samples": 64, "seed": 7,
                    "filter": {"type": "gaussian", "width": 2.0}, "depth": 6,
                    "shutter": [0.0, 1.0], "strip_namespaces": True, "hash": "murmur3",
                    "manifest": "embedded", "split": False,
                    "objects": [{"name": "bunny1:body", "material": "fur", "z": 1.0,
                                 "color": [0.8, 0.7, 0.6], "opacity": 1.0, "motion": [0, 0],
                                 "defocus": 0.0,
                                 "shape": {"type": "disc", "center": [100.5, 80], "radius": 30}},
                                {"name": "r", "shape": {"type": "rect", "min": [0, 0], "max": [4, 4]}},
                                {"name": "p", "shape": {"type": "polygon",
                                                        "points": [[0, 0], [4, 0], [2, 3]]}}]}),
        json.dumps({"width": 100000, "height": 100000, "samples": 6400000, "objects": []}),
        json.dumps({"width": 4, "height": 4, "filter": {"type": "sinc"}, "objects": []}),
        json.dumps({"width": 4, "height": 4, "objects": [
            {"name": "a", "shape": {"type": "disc", "center": [1, 1], "radius": -1}}]}),
        '{"width": 4, "height": 4, "seed": -1, "objects": [], "extra": 1}',
    ],
}


SCENES = {
    "render_embedded": {"width": 8, "height": 6, "samples": 4, "depth": 4, "objects": [
        {"name": "bunny1:body", "material": "fur", "shape": {"type": "disc", "center": [3, 3], "radius": 2}},
        {"name": "set", "z": 1, "opacity": 0.5,
         "shape": {"type": "rect", "min": [0, 0], "max": [8, 3]}}]},
    "render_sidecar_djb2": {"width": 6, "height": 4, "samples": 4, "depth": 3, "hash": "djb2",
                            "manifest": "sidecar", "objects": [
        {"name": "ns:tri", "shape": {"type": "polygon", "points": [[0, 0], [6, 0], [3, 4]]}}]},
}


def render_seeds(out, cli):
    """Seeds rendered by the reference sampler (when a built CLI is there)."""
    import subprocess
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        for name, scene in SCENES.items():
            sp = os.path.join(tmp, name + ".json")
            with open(sp, "w") as f:
                json.dump(scene, f)
            exr = os.path.join(tmp, name + ".exr")
            r = subprocess.run([cli, "--render", sp, "-o", exr], capture_output=True, timeout=60)
            if r.returncode != 0 or not os.path.exists(exr):
                print("render seed %s skipped: %s" % (name, r.stderr.decode().strip()))
                continue
            shutil.copyfile(exr, os.path.join(out, name + ".exr"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--fixtures", default=os.environ.get("IDMATTE_FIXTURES") or os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..", "data"))
    ap.add_argument("--cli", default=os.environ.get("IDMATTE_CLI", ""),
                    help="a built idmatte command, to add seeds rendered by the sampler")
    a = ap.parse_args()
    for target, seeds in TEXT_SEEDS.items():
        d = os.path.join(a.out, target)
        os.makedirs(d, exist_ok=True)
        for i, s in enumerate(seeds):
            with open(os.path.join(d, "seed%02d" % i), "wb") as f:
                f.write(s.encode("utf-8", "surrogateescape") if isinstance(s, str) else s)
    d = os.path.join(a.out, "fuzz_header")
    os.makedirs(d, exist_ok=True)
    header_seeds(d, a.fixtures)
    if a.cli and os.access(a.cli, os.X_OK):
        render_seeds(d, a.cli)
    for target in sorted(os.listdir(a.out)):
        print("%s: %d seeds" % (target, len(os.listdir(os.path.join(a.out, target)))))


if __name__ == "__main__":
    main()
