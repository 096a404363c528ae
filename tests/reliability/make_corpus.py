#!/usr/bin/python3
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The bad-input corpus of issue 6, generated into a folder (never stored in the repository).

    make_corpus.py OUT_DIR        writes the files and OUT_DIR/cases.json

Each case is one input (plus the files it needs) and one command, with its exact expectation:
  "ok":    exit 0 and a matte EXR equal to an independent numpy decode of the input
           (truth: layer, subimage, the set of id bits the list selects);
  "error": exit 2, one stderr line that names the file and contains every word of `problem`,
           and no output file.
test_corpus.py runs them; the generator is importable (build(out_dir) -> cases).
"""
import json
import os
import shutil
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import exrgen as g  # noqa: E402  (puts tests/support on sys.path)
from bad_files import claim_huge_window, exr_header_end  # noqa: E402

NAMES = ["bunny", "cube", "set", "ground", "ns:obj"]
SECRET = "NAME_FROM_OUTSIDE_THE_FOLDER"  # the one name of the manifest sidecars must not reach
W, H = 8, 6


class Corpus:
    def __init__(self, out):
        self.out = out
        self.cases = []
        os.makedirs(out, exist_ok=True)

    def path(self, name):
        return os.path.join(self.out, name)

    def ok(self, name, file, layer, select, matte_list, subimage=0, extra_args=(), note="",
           timeout=None, output_flag="-o"):
        """`select`: names (hashed) or ints (id bits) the list must select."""
        bits = sorted({s if isinstance(s, int) else g.hash_name(s) for s in select})
        self.cases.append(dict(name=name, input=file, layer=layer, list=matte_list,
                               expect="ok", subimage=subimage, ids=bits, output_flag=output_flag,
                               args=list(extra_args), note=note, timeout=timeout))

    def error(self, name, file, problem, layer="CryptoObject", matte_list="bunny", args=None,
              note="", timeout=None):
        self.cases.append(dict(name=name, input=file, layer=layer, list=matte_list,
                               expect="error", problem=problem, args=args, note=note,
                               timeout=timeout))

    def info(self, name, file, expect_exit, mentions=(), note=""):
        self.cases.append(dict(name=name, input=file, expect="info", exit=expect_exit,
                               mentions=list(mentions), note=note))


def build(out):
    c = Corpus(out)
    P = c.path

    # A sound reference file, and truncations of it at several offsets.
    g.write_simple(P("good.exr"), names=NAMES, width=W, height=H)
    c.ok("good", "good.exr", "CryptoObject", ["bunny"], "bunny")
    good = open(P("good.exr"), "rb").read()
    hdr = exr_header_end(P("good.exr"))
    for label, off in (("magic", 3), ("in_header", hdr // 2), ("header_end", hdr),
                       ("offsets", hdr + 4), ("half", (hdr + len(good)) // 2),
                       ("last_byte", len(good) - 1)):
        f = "truncated_%s.exr" % label
        open(P(f), "wb").write(good[:off])
        c.error("truncated_" + label, f, ["cannot"] if off > hdr else [])

    # Metadata without channels; channels without metadata.
    L = g.simple_layer("CryptoObject", NAMES, W, H, channels=False, manifest=g.manifest_json(NAMES))
    g.write_exr(P("no_channels.exr"), [dict(layers=[L], width=W, height=H)])
    c.error("no_channels", "no_channels.exr", ["no channels"])
    c.info("no_channels_info", "no_channels.exr", 0, ["CryptoObject"])
    L = g.simple_layer("CryptoObject", NAMES, W, H, declare=False)
    g.write_exr(P("no_metadata.exr"), [dict(layers=[L], width=W, height=H)])
    c.error("no_metadata", "no_metadata.exr", ["metadata"])
    c.info("no_metadata_info", "no_metadata.exr", 2, [])

    # Id channels stored as half: refused, never silent garbage.
    g.write_simple(P("half_ids.exr"), names=NAMES, width=W, height=H, id_type="half")
    c.error("half_ids", "half_ids.exr", ["half"])

    # NaN and inf ids in pixels: they never equal a name's id; mattes stay correct.
    L = g.simple_layer("CryptoObject", NAMES, W, H, depth=4, manifest=g.manifest_json(NAMES))
    L.ids[0, 0, 0] = 0x7FC00000
    L.ids[0, 1, 0] = 0x7F800000
    L.ids[1, 0, 1] = 0xFF800000
    L.ids[1, 1, 0] = 0x00000001  # a denormal
    g.write_exr(P("nan_ids.exr"), [dict(layers=[L], width=W, height=H)])
    c.ok("nan_ids", "nan_ids.exr", "CryptoObject", NAMES, ", ".join(NAMES))

    # Depths.
    for depth in (1, 3, 20):
        f = "depth%d.exr" % depth
        g.write_simple(P(f), names=NAMES + ["extra%d" % i for i in range(20)], width=W, height=H,
                       depth=depth, seed=depth)
        c.ok("depth%d" % depth, f, "CryptoObject", ["bunny", "cube", "extra7"],
             "bunny, cube, extra7")
    # Unsorted ranks (as V-Ray writes them): reverse each pixel's ranks.
    L = g.simple_layer("CryptoObject", NAMES, W, H, depth=4, manifest=g.manifest_json(NAMES))
    L.ids, L.coverage = L.ids[:, :, ::-1].copy(), L.coverage[:, :, ::-1].copy()
    g.write_exr(P("unsorted.exr"), [dict(layers=[L], width=W, height=H)])
    c.ok("unsorted", "unsorted.exr", "CryptoObject", ["set", "cube"], "set, cube")

    # Manifests.
    weird = ['we"ird', "tab\there", "plain"]
    L = g.simple_layer("CryptoObject", weird, W, H,
                       manifest='{"we"ird":"%s","tab\there":"%s","plain":"%s"}'
                       % tuple(g.id_hex(n) for n in weird))
    g.write_exr(P("manifest_blender.exr"), [dict(layers=[L], width=W, height=H)])
    c.ok("manifest_blender_name", "manifest_blender.exr", "CryptoObject", ['we"ird'],
         '"we\\"ird"')
    c.ok("manifest_blender_wildcard", "manifest_blender.exr", "CryptoObject", ["tab\there"],
         "tab*", note="the wildcard needs the recovered names")
    for label, text in (("empty", ""), ("array", '["bunny", "cube"]'),
                        ("not_hex", '{"bunny": "13851a7", "cube": "zzzzzzzz", "set": 12}')):
        f = "manifest_%s.exr" % label
        g.write_simple(P(f), names=NAMES, width=W, height=H, manifest=text)
        c.ok("manifest_" + label, f, "CryptoObject", ["bunny", "cube"], "bunny, cube")
    # A Latin-1 byte in a (Blender-invalid) manifest name; with -o:keep-metadata=1 the manifest
    # is written back into the output, where JSON cannot carry that byte.
    g.write_simple(P("manifest_latin1.exr"), names=NAMES, width=W, height=H,
                   manifest='{"cafX":"%s","bunny":"%s"}' % (g.id_hex("caf\xe9"), g.id_hex("bunny")))
    data = open(P("manifest_latin1.exr"), "rb").read()
    assert data.count(b'"cafX"') == 1
    open(P("manifest_latin1.exr"), "wb").write(data.replace(b'"cafX"', b'"caf\xe9"'))
    c.ok("manifest_latin1_keep_metadata", "manifest_latin1.exr", "CryptoObject", ["bunny"],
         "bunny", output_flag="-o:keep-metadata=1")

    # Duplicate names: the first id of a name is kept.
    L = g.simple_layer("CryptoObject", NAMES, W, H,
                       manifest='{"alias":"%s","alias":"%s"}' % (g.id_hex("cube"), g.id_hex("set")))
    g.write_exr(P("manifest_duplicates.exr"), [dict(layers=[L], width=W, height=H)])
    c.ok("manifest_duplicates", "manifest_duplicates.exr", "CryptoObject", ["cube"], "alias")
    # Two names with one id (a real MurmurHash3 collision from the bunny manifest).
    pair = ["flowerA.flowerA_stem.:2841", "plant.smallLeaf2.:133"]
    assert g.hash_name(pair[0]) == g.hash_name(pair[1]) == 0x4FDA530C
    g.write_simple(P("manifest_collision.exr"), names=pair + ["cube"], width=W, height=H)
    c.ok("manifest_collision", "manifest_collision.exr", "CryptoObject", [pair[1]],
         "plant.smallLeaf2.:133")
    c.info("manifest_collision_info", "manifest_collision.exr", 0, pair)

    # Sidecars.
    with open(P("side.json"), "w") as f:
        f.write(g.manifest_json(NAMES))
    os.makedirs(P("elsewhere"), exist_ok=True)
    with open(P("elsewhere/secret.json"), "w") as f:
        f.write(json.dumps({SECRET: g.id_hex("bunny")}))
    os.makedirs(P("shot"), exist_ok=True)
    if not os.path.lexists(P("shot/link.json")):
        os.symlink("../elsewhere/secret.json", P("shot/link.json"))
    g.write_simple(P("sidecar_ok.exr"), names=NAMES, width=W, height=H, manifest=None,
                   sidecar="side.json")
    c.ok("sidecar_ok", "sidecar_ok.exr", "CryptoObject", ["bunny", "cube"], "bu*, cube")
    g.write_simple(P("sidecar_missing.exr"), names=NAMES, width=W, height=H, manifest=None,
                   sidecar="nope.json")
    c.ok("sidecar_missing", "sidecar_missing.exr", "CryptoObject", ["bunny"], "bunny",
         note="names are hashed without a manifest")
    for label, side in (("absolute", os.path.abspath(P("side.json"))),
                        ("dotdot", "../elsewhere/secret.json"),
                        ("backslash", "elsewhere\\secret.json"),
                        ("dot", "./side.json")):
        f = "sidecar_%s.exr" % label
        g.write_simple(P(f), names=NAMES, width=W, height=H, manifest=None, sidecar=side)
        c.error("sidecar_" + label, f, ["refused"], matte_list=SECRET)
    g.write_simple(P("shot/sidecar_symlink.exr"), names=NAMES, width=W, height=H, manifest=None,
                   sidecar="link.json")
    c.error("sidecar_symlink", "shot/sidecar_symlink.exr", ["refused"], matte_list=SECRET)

    # A sidecar that is a FIFO (a tarball can carry one): must not block; it is no manifest.
    os.makedirs(P("fifo"), exist_ok=True)
    if not os.path.exists(P("fifo/m.json")):
        os.mkfifo(P("fifo/m.json"))
    g.write_simple(P("fifo/sidecar_fifo.exr"), names=NAMES, width=W, height=H, manifest=None,
                   sidecar="m.json")
    c.ok("sidecar_fifo", "fifo/sidecar_fifo.exr", "CryptoObject", ["bunny"], "bunny", timeout=20,
         note="a sidecar that is not a regular file is treated as missing (warning)")

    # A header that claims a 60000 x 60000 data window in a file of 30 KB: a complete offset
    # table whose entries all point at the one real chunk, so OpenEXR opens it and only a reader
    # that allocates before it reads is in trouble.
    g.write_simple(P("huge_window.exr"), names=NAMES[:2], width=1, height=1, depth=2,
                   part_kw=dict(compression="zip"))
    claim_huge_window(P("huge_window.exr"), 60000)
    c.error("huge_window", "huge_window.exr", [], timeout=60,
            note="must fail cleanly (exit 2, one line), not allocate 60000^2 pixels")

    # A wildcard with many unclosed '[' against a long name: must stay (at most) quadratic.
    L = g.simple_layer("CryptoObject", NAMES, W, H,
                       manifest=json.dumps({"[" * 6000: g.id_hex("[" * 6000), "bunny": g.id_hex("bunny")}))
    g.write_exr(P("pattern_brackets.exr"), [dict(layers=[L], width=W, height=H)])
    c.ok("pattern_unclosed_brackets", "pattern_brackets.exr", "CryptoObject", [],
         "*" + "[" * 3000 + "x", timeout=20, note="matches nothing; cubic matching hangs")

    # Decrypt of ids scattered to opposite corners: each id's crop is most of the frame, so
    # 2,000 names need ~8 GB of crops. Must fail cleanly (memory limit), not die in the allocator.
    sw, sh, nid = 2000, 1000, 2000
    ids = np.zeros((sh, sw, 2), np.uint32)
    cov = np.zeros((sh, sw, 2), np.float32)
    scattered = ["s%04d" % i for i in range(nid)]
    bits = np.array([g.hash_name(n) for n in scattered], np.uint32)
    for x in range(nid // 2):
        ids[0, x] = ids[sh - 1, sw - 1 - x] = bits[2 * x:2 * x + 2]
        cov[0, x] = cov[sh - 1, sw - 1 - x] = (0.5, 0.5)
    L = g.Layer("CryptoObject", ids, cov, manifest=g.manifest_json(scattered))
    g.write_exr(P("decrypt_scattered.exr"), [dict(layers=[L], width=sw, height=sh, beauty=False)])
    c.error("decrypt_scattered", "decrypt_scattered.exr", [], timeout=120,
            args=["{input}", "--layer", "CryptoObject", "--decrypt", "-o", "{output}"],
            note="needs the address-space limit (skipped under ASan)")
    c.cases[-1]["needs_memory_limit"] = True

    # A 100,000-name manifest; a wildcard over it.
    many = ["obj%06d" % i for i in range(100000)]
    in_pixels = ["obj%06d" % i for i in (5, 12345, 12346, 99999)]
    L = g.simple_layer("CryptoObject", in_pixels, W, H, manifest=g.manifest_json(many))
    g.write_exr(P("manifest_100k.exr"), [dict(layers=[L], width=W, height=H)])
    c.ok("manifest_100k", "manifest_100k.exr", "CryptoObject",
         ["obj%06d" % i for i in range(12340, 12350)], "obj01234?")

    # Multipart: a crypto layer in each of two parts.
    A = g.simple_layer("CryptoObject", NAMES, W, H, manifest=g.manifest_json(NAMES))
    B = g.simple_layer("CryptoMaterial", ["fur", "metal", "glass"], W, H, seed=3,
                       manifest=g.manifest_json(["fur", "metal", "glass"]))
    g.write_exr(P("multipart.exr"), [dict(layers=[A], width=W, height=H, extra={"name": "objects"}),
                                     dict(layers=[B], width=W, height=H, extra={"name": "materials"})])
    c.ok("multipart_part0", "multipart.exr", "CryptoObject", ["cube"], "cube", subimage=0)
    # A channel of an undefined pixel type (0x80002) in the second part, found by fuzz_header:
    # OpenEXR lets it through, OpenImageIO 2.4 asserts on it (SIGABRT).
    shutil.copyfile(os.path.join(HERE, "..", "fuzz", "regressions", "fuzz_header",
                                 "oiio_unknown_pixel_type_abort.exr"), P("bad_pixel_type.exr"))
    c.error("bad_pixel_type", "bad_pixel_type.exr", [], layer="CryptoObject", matte_list="cube")
    c.info("bad_pixel_type_info", "bad_pixel_type.exr", 2, [])
    # A string attribute declaring 1.8 GB in a 1.5 KB file, found by fuzz_header: OpenEXR 3.1
    # allocates the declared size before reading (its channel list, read to its terminator, runs
    # 6 bytes past its declared size, so only a walk with OpenEXR's rules finds the attribute).
    shutil.copyfile(os.path.join(HERE, "..", "fuzz", "regressions", "fuzz_header",
                                 "openexr31_string_size_past_the_end_oom.exr"), P("huge_attribute.exr"))
    c.error("huge_attribute", "huge_attribute.exr", ["corrupt header", "manif_file", "past the end"])
    c.info("huge_attribute_info", "huge_attribute.exr", 2, [])
    c.ok("multipart_part1", "multipart.exr", "CryptoMaterial", ["fur", "glass"], "fur, glass",
         subimage=1)

    # Windows.
    g.write_simple(P("window_outside.exr"), names=NAMES, width=W, height=H,
                   part_kw=dict(origin=(-20, 30), display=(0, 0, 4, 4)))
    c.ok("window_outside", "window_outside.exr", "CryptoObject", ["bunny"], "bunny")
    g.write_simple(P("one_pixel.exr"), names=NAMES, width=1, height=1)
    c.ok("one_pixel", "one_pixel.exr", "CryptoObject", NAMES, "*")
    wide = g.Layer("CryptoObject", np.zeros((1, 16384, 2), np.uint32), np.zeros((1, 16384, 2), np.float32),
                   manifest=g.manifest_json(NAMES))
    wide.ids[0, :, 0] = np.array([g.hash_name(NAMES[i % 5]) for i in range(16384)], np.uint32)
    wide.coverage[0, :, 0] = np.linspace(0, 1, 16384, dtype=np.float32)
    g.write_exr(P("wide_16k.exr"), [dict(layers=[wide], width=16384, height=1)])
    c.ok("wide_16k", "wide_16k.exr", "CryptoObject", ["ground"], "ground")

    # A layer name with a newline: the error must still be one line.
    g.write_simple(P("newline_layer.exr"), layer_name="Crypto\nObject", names=NAMES, width=W,
                   height=H, id_type="half")
    c.error("newline_layer_name", "newline_layer.exr", ["half"], layer="Crypto\nObject")

    # Scenes for the reference sampler.
    scenes = {
        "scene_absurd_size": ({"width": 1000000, "height": 1000000, "objects": []},
                              ["width", "limit"]),
        "scene_absurd_samples": ({"width": 4096, "height": 4096, "samples": 6400000, "objects": []},
                                 ["samples", "limit"]),
        "scene_negative_radius": ({"width": 8, "height": 8, "objects": [
            {"name": "a", "shape": {"type": "disc", "center": [4, 4], "radius": -1}}]}, ["radius"]),
        "scene_unknown_filter": ({"width": 8, "height": 8, "filter": {"type": "sinc"},
                                  "objects": []}, ["filter", "sinc"]),
        "scene_number_overflow": ('{"width": 1e400, "height": 8, "objects": []}', ["1e400"]),
        "scene_not_json": ('{"width": 8, "height": 8, "objects": [', ["JSON"]),
    }
    for name, (scene, problem) in scenes.items():
        f = name + ".json"
        with open(P(f), "w") as fh:
            fh.write(scene if isinstance(scene, str) else json.dumps(scene))
        c.error(name, f, problem, args=["--render", "{input}", "-o", "{output}"])

    with open(P("cases.json"), "w") as f:
        json.dump(c.cases, f, indent=1)
    return c.cases


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: make_corpus.py OUT_DIR")
    cases = build(sys.argv[1])
    print("%d cases in %s" % (len(cases), sys.argv[1]))
