# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Ground truth for the CLI tests, computed independently of idmatte.

The hashes, the raw-channel decoder and the EXR writers are the shared reference
(tests/support/idmatte_reference.py); here are only what the CLI tests need on top of it: a
layer decoded rank-first, the images built for artists (keyable, preview, sRGB) and a small
reading of the matte-list rules. Nothing calls idmatte or reads its outputs to make a truth.
"""

import numpy as np

from idmatte_reference import (hash_name, layer_attributes, matte_of_ids, rank_channels,
                               read_image, read_manifest, split_ranks)


# ---------------------------------------------------------------------------------------------
# Reading layers

class Layer:
    """One crypto layer of a file, decoded with numpy: ids (uint32) and coverage per rank, both
    (depth, h, w)."""

    def __init__(self, path, name, subimage=0):
        pixels, spec = read_image(path, subimage)
        names = list(spec.channelnames)
        ids, cov = split_ranks(pixels, rank_channels(names, name))
        self.ids = np.ascontiguousarray(np.moveaxis(ids, -1, 0))  # (depth, h, w)
        self.cov = np.ascontiguousarray(np.moveaxis(cov, -1, 0))
        self.spec = spec
        self.data_window = (spec.x, spec.y, spec.width, spec.height)
        self.display_window = (spec.full_x, spec.full_y, spec.full_width, spec.full_height)
        self.name = name
        self.pixels = pixels
        self.channelnames = names
        declared = [a for a in layer_attributes(spec).values() if a.get("name") == name]
        self.manifest = read_manifest(path, declared[-1]) if declared else {}

    def matte(self, ids):
        return matte_of_ids(np.moveaxis(self.ids, 0, -1), np.moveaxis(self.cov, 0, -1),
                            set(int(i) for i in ids))

    def matte_of_names(self, names):
        return self.matte([self.manifest.get(n, hash_name(n)) for n in names])

    def beauty(self):
        idx = [self.channelnames.index(c) for c in "RGBA"]
        return self.pixels[:, :, idx]


# ---------------------------------------------------------------------------------------------
# Images built for artists (FORMAT.md)

def keyable(layer: Layer):
    u = layer.ids.astype(np.uint64)
    c1 = ((u << np.uint64(8)) & np.uint64(0xFFFFFFFF)).astype(np.float64) / 4294967295.0
    c2 = ((u << np.uint64(16)) & np.uint64(0xFFFFFFFF)).astype(np.float64) / 4294967295.0
    r = (layer.cov * c1.astype(np.float32)).sum(axis=0)
    g = (layer.cov * c2.astype(np.float32)).sum(axis=0)
    return r, g, layer.ids[0]


def preview_colors(layer: Layer, mode="colors"):
    depth = min(4, layer.ids.shape[0])
    f = np.abs(layer.ids[:depth].view(np.float32))
    mant, _ = np.frexp(f)
    out = []
    for factor in (1.0, 16.0, 64.0):
        out.append((np.fmod(mant * np.float32(factor), np.float32(0.25)) * layer.cov[:depth]).sum(axis=0))
    rgb = np.stack(out, axis=-1)
    if mode == "edges":
        rgb = rgb * (2.0 * layer.cov[1])[..., None]
    return rgb


def srgb_encode(x):
    x = np.clip(x, 0.0, None)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def expand_to_display(img, data_window, display_window):
    """A data-window image placed in its display window, zeros outside."""
    x, y, w, h = data_window
    fx, fy, fw, fh = display_window
    out = np.zeros((fh, fw) + img.shape[2:], dtype=img.dtype)
    out[y - fy:y - fy + h, x - fx:x - fx + w] = img
    return out


def parse_list(text):
    """List text -> entries, FORMAT.md level 1 (a small independent reading of the rules)."""
    entries, i, n = [], 0, len(text)
    while i < n:
        while i < n and text[i] == " ":
            i += 1
        cur, quoted = [], False
        if i < n and text[i] == '"':
            quoted, i = True, i + 1
        while i < n:
            c = text[i]
            if c == "\\" and i + 1 < n:
                cur.append(text[i + 1])
                i += 2
                continue
            if quoted and c == '"':
                i += 1
                quoted = False
                continue
            if not quoted and c == ",":
                break
            cur.append(c)
            i += 1
        entries.append("".join(cur))
        i += 1  # the comma
    return entries


def unescape_entry(entry):
    """Entry -> the name it matches literally (level 2: drop the backslashes)."""
    out, i = [], 0
    while i < len(entry):
        if entry[i] == "\\" and i + 1 < len(entry):
            i += 1
        out.append(entry[i])
        i += 1
    return "".join(out)
