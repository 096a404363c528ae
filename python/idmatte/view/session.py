# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""One viewer's state as a node graph: what the page shows is evaluated by idmatte.nodes.

    CryptoSource(file of the frame, layer) -> Keyer (the matte list; pick / unpick)
        -> Keyable, Preview(highlight=key)
        -> MatteGrade(exposure) -> MatteGrade(CDL + saturation)

The server never computes an image itself: it sets node parameters and evaluates, and every
picture it shows goes through the core's display path (picture.h: the display window, the
display transform of colour, 8 bits), the one the CLI writes PNGs with, so the page shows the
pixels of the CLI's file of the same view. The only thing the nodes do not offer, the ranked ids
under the cursor, is the core's pick record (Layer.pick, over the same decoded ranks the nodes
share through the core's cache).

All methods are called from worker threads; one lock serialises them, because nodes are
mutable (their params) and one page drives one session.
"""

import math
import os
import threading


import idmatte
from idmatte import nodes

#: The views the page toggles between.
VIEWS = ("beauty", "keyable", "preview", "matte")

#: Grade parameters: name -> (default, low, high). Anything outside is refused, not clamped, so
#: a malformed request is an error the client sees.
GRADE_LIMITS = {
    "exposure": (0.0, -10.0, 10.0),
    "saturation": (1.0, 0.0, 4.0),
    "slope": ([1.0, 1.0, 1.0], 0.0, 10.0),
    "offset": ([0.0, 0.0, 0.0], -1.0, 1.0),
    "power": ([1.0, 1.0, 1.0], 0.1, 10.0),
}

#: Layers kept decoded for the cursor readout (a frame slider moves between a few at a time;
#: a decoded 1080p layer of 6 ranks is ~100 MB).
KEEP_LAYERS = 3

#: Children of one tree node sent at a time (a flat manifest of 250,000 names is one level).
TREE_PAGE = 500
#: Names a search sends back (the page says how many more matched).
SEARCH_LIMIT = 200
#: Tree levels kept built for the page (it asks again for each page of a big level).
KEEP_LEVELS = 8

#: What each view's pixels are, for the display path: data (shown as they are) or colour
#: (through the display transform; the beauty with associated alpha).
ROLES = {"beauty": "premultiplied", "keyable": "colour", "preview": "colour", "matte": "data"}


class UsageError(ValueError):
    """A request the session refuses (unknown frame, layer, view, out-of-range parameter)."""


def check_grade(grade):
    """A complete, validated grade dict from a partial one; raises UsageError."""
    if not isinstance(grade, dict):
        raise UsageError("grade: expected an object")
    unknown = sorted(set(grade) - set(GRADE_LIMITS))
    if unknown:
        raise UsageError(f"grade: unknown parameter {unknown[0]!r}")
    out = {}
    for key, (default, low, high) in GRADE_LIMITS.items():
        value = grade.get(key, default)
        if isinstance(default, list):
            if not isinstance(value, list) or len(value) != 3:
                raise UsageError(f"grade: {key} must be a list of 3 numbers")
            out[key] = [_number(f"grade: {key}[{i}]", v, low, high) for i, v in enumerate(value)]
        else:
            out[key] = _number(f"grade: {key}", value, low, high)
    return out


def _number(what, value, low, high):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise UsageError(f"{what} must be a number")
    value = float(value)
    if not math.isfinite(value) or not low <= value <= high:
        raise UsageError(f"{what} must be in [{low:g}, {high:g}]")
    return value


def _fields(node):
    """A names-tree node without its children."""
    return {k: v for k, v in node.items() if k != "children"}


class Frames:
    """The files a viewer may read: one path, or a sequence pattern and its frames.

    Resolved by the core (idmatte.sequence_frames, missing_frames, missing_frames_text), so
    `'shot.####.exr' --frames 1-48` means here what it means to the idmatte command, and a
    missing frame is reported in its words.
    """

    def __init__(self, path, frames=None):
        path = os.fspath(path)
        pattern = idmatte.PathPattern(path)
        numbers = idmatte.sequence_frames(pattern, frames)  # the CLI's resolution and texts
        missing = idmatte.missing_frames(pattern, numbers)
        if missing:
            raise UsageError(f"{path}: {idmatte.missing_frames_text(pattern, missing, len(numbers))}")
        self.paths = {int(f): os.path.abspath(pattern.at(int(f))) for f in numbers}
        self.numbers = sorted(self.paths)
        self.sequence = pattern.has_frame


class Session:
    """The node graph of one viewer and the state the page sees (frame, layer, list, grade)."""

    def __init__(self, frames, layer=""):
        self.frames = frames
        self.frame = frames.numbers[0]
        self._lock = threading.Lock()
        self._open_layers = {}   # (path, layer, file identity) -> idmatte.Layer, LRU order
        self._levels = {}        # (that key, tree path) -> the node's level, LRU order
        self.version = 0
        first = idmatte.open(self.path)
        self.layers = list(first.layers)
        if not self.layers:
            raise UsageError(f"{self.path}: no ID-coverage layers")
        if not layer:  # objects are what one keys first; else the first layer by name
            # (the --help of __main__.py says so: keep them together)
            objects = [n for n in self.layers if n.lower().endswith("object")]
            layer = (objects or self.layers)[0]
        self.layer = first.layer(layer).name
        self.grade = check_grade({})
        self.before = False

        self.source = nodes.CryptoSource(file=self.path, layer=self.layer)
        self.keyer = nodes.Keyer(self.source, matte_list="")
        self.keyable = nodes.Keyable(self.source)
        self.preview = nodes.Preview(self.source, mode="colors", highlight=self.keyer)
        self.exposure = nodes.MatteGrade(self.source, self.keyer,
                                         transform=self._exposure_transform())
        self.cdl = nodes.MatteGrade(self.exposure, self.keyer, transform=self._cdl_transform())

    # ---- state ---------------------------------------------------------------------------

    @property
    def path(self):
        return self.frames.paths[self.frame]

    def _layer_key(self):
        st = os.stat(self.path)
        return (self.path, self.layer, st.st_size, st.st_mtime_ns, st.st_ino)

    def _layer(self):
        """The core's view of the current layer, kept open (its decoded ranks with it) for
        the next request; reopened when the file changes on disk."""
        key = self._layer_key()
        layer = self._open_layers.pop(key, None)
        if layer is None:
            layer = idmatte.open(self.path).layer(self.layer)
        self._open_layers[key] = layer          # most recent last
        while len(self._open_layers) > KEEP_LAYERS:
            del self._open_layers[next(iter(self._open_layers))]
        return layer

    def _view_node(self, view):
        if view == "beauty":
            return self.source if self.before else self.cdl
        return {"matte": self.keyer, "keyable": self.keyable, "preview": self.preview}[view]

    def layouts(self):
        """Each view's windows and channels, from the nodes' layouts: headers only, no pixel
        is computed (what the page sizes its views by)."""
        return {view: self._view_node(view).layout() for view in VIEWS}

    def state(self):
        with self._lock:
            L = self._layer()
            checked = L.select(self.keyer.params["matte_list"])  # the core's list check
            layouts = self.layouts()
            return {
                "version": self.version,
                "file": os.path.basename(self.path),
                "frames": self.frames.numbers if self.frames.sequence else [],
                "frame": self.frame,
                "layers": self.layers,
                "layer": self.layer,
                "list": self.keyer.params["matte_list"],
                "entries": list(checked.entries),
                "unmatched": list(checked.unmatched),
                "diagnostics": list(checked.diagnostics),
                "grade": self.grade,
                "before": self.before,
                # The matte's windows: where picks and the cursor readout land.
                "data_window": list(layouts["matte"]["data_window"]),
                "display_window": list(layouts["matte"]["display_window"]),
                "views": list(VIEWS),
                "layouts": {v: {k: list(x) if isinstance(x, tuple) else x for k, x in lay.items()}
                            for v, lay in layouts.items()},
            }

    def _changed(self):
        self.version += 1

    def set_frame(self, frame):
        with self._lock:
            if frame not in self.frames.paths:
                raise UsageError(f"frame {frame} is not one of the viewer's frames")
            path = self.frames.paths[frame]
            names = idmatte.open(path).layers
            if self.layer not in names:
                raise UsageError(f"frame {frame}: {os.path.basename(path)} has no layer "
                                 f"{self.layer!r}")
            self.frame = frame
            self.source.params["file"] = path
            self._changed()

    def set_layer(self, name):
        with self._lock:
            if name not in self.layers:
                raise UsageError(f"no layer {name!r} (layers: {', '.join(self.layers)})")
            self.layer = name
            self.source.params["layer"] = name
            self._changed()

    def set_list(self, text):
        with self._lock:
            self._layer().select(text)  # idmatte.Error for bad list text, before any change
            self.keyer.params["matte_list"] = text
            self._changed()
            return self.keyer.params["matte_list"]

    def edit_list(self, entries, remove=False):
        """Adds `entries` to the matte list (those it lacks, at the end), or removes every
        entry equal to one of them: what a click on the names tree does with a node's
        entries."""
        with self._lock:
            current = idmatte.parse_list(self.keyer.params["matte_list"])
            if remove:
                edited = [e for e in current if e not in entries]
            else:
                edited = current + [e for e in dict.fromkeys(entries) if e not in current]
            self._layer().select(edited)  # a raw id entry that is malformed is refused here
            text = idmatte.format_list(edited)
            self.keyer.params["matte_list"] = text
            self._changed()
            return text

    # ---- names ---------------------------------------------------------------------------

    def tree_level(self, path, offset=0):
        """One level of the current layer's names tree: the node at `path` ("" for the top)
        and up to TREE_PAGE of its children from `offset`, each {name, path, count, is_name,
        has_children, entries} (name_tree.h). Built by the core one level at a time, so a
        250,000-name manifest costs one pass per level, never the whole tree."""
        with self._lock:
            key = (self._layer_key(), path)
            level = self._levels.pop(key, None)
            if level is None:
                node = self._layer().tree(depth=1, under=path)
                if path and not node["count"]:
                    raise UsageError(f"no names under {path!r} in layer {self.layer}")
                level = {**_fields(node), "children": [{"name": name, **_fields(child)}
                                                       for name, child in node["children"].items()]}
            self._levels[key] = level
            while len(self._levels) > KEEP_LEVELS:
                del self._levels[next(iter(self._levels))]
            return {**_fields(level), "children": level["children"][offset:offset + TREE_PAGE],
                    "offset": offset, "total": len(level["children"]), "layer": self.layer}

    def find_names(self, query):
        """The current layer's names that match `query` (the core's find_names: a pattern, or
        text found anywhere ignoring case), the first SEARCH_LIMIT in name order, each with
        the entry that selects exactly it."""
        with self._lock:
            found = self._layer().find_names(query, SEARCH_LIMIT)
            return {"query": query, "total": found["total"], "limit": SEARCH_LIMIT,
                    "names": [{"name": n, "entry": idmatte.escape_name(n)}
                              for n in found["names"]]}

    def pick(self, x, y, remove=False):
        """The Keyer's eyedropper at image pixel (x, y); returns the new list text."""
        with self._lock:
            x0, y0, x1, y1 = self._layer().data_window
            if not (x0 <= x < x1 and y0 <= y < y1):
                raise UsageError(f"pick {x},{y}: outside the image (x {x0}..{x1 - 1}, "
                                 f"y {y0}..{y1 - 1})")
            if remove:
                self.keyer.unpick(x, y)
            else:
                self.keyer.pick(x, y)
            self._changed()
            return self.keyer.params["matte_list"]

    def set_grade(self, grade, before):
        with self._lock:
            self.grade = check_grade(grade)
            self.before = bool(before)
            self.exposure.params["transform"] = self._exposure_transform()
            self.cdl.params["transform"] = self._cdl_transform()
            self._changed()

    def _exposure_transform(self):
        return {"type": "exposure_contrast", "exposure": self.grade["exposure"]}

    def _cdl_transform(self):
        g = self.grade
        return {"type": "cdl", "slope": g["slope"], "offset": g["offset"], "power": g["power"],
                "sat": g["saturation"]}

    # ---- pixels --------------------------------------------------------------------------

    def hover(self, x, y):
        """The ranked ids at image pixel (x, y): [{rank, id, name, entry, coverage, selected}],
        the core's pick record of that pixel (Layer.pick's "ranks")."""
        with self._lock:
            L = self._layer()
            x0, y0, x1, y1 = L.data_window
            if not (x0 <= x < x1 and y0 <= y < y1):
                return []
            return L.pick(x, y, current=self.keyer.params["matte_list"])["ranks"]

    def image(self, view):
        """The picture of a view as uint8: (h, w) for the matte, (h, w, 3) otherwise, over the
        display window; the pixels of the CLI's 8-bit PNG of that view."""
        if view not in VIEWS:
            raise UsageError(f"view must be one of {', '.join(VIEWS)}")
        with self._lock:
            picture = self._picture(self._view_node(view), view)
            return picture[..., :3] if view == "beauty" else picture

    def graded_display_image(self):
        """The graded beauty's picture, uint8 (h, w, 3) (what "save graded" writes)."""
        with self._lock:
            return self._picture(self.cdl, "beauty")[..., :3]

    @staticmethod
    def _picture(node, view):
        pixels = node.evaluate()
        pixels = pixels[..., 3] if view == "matte" else pixels  # a Keyer's matte is its A
        if view in ("keyable", "preview"):
            pixels = pixels[..., :3]
        layout = node.layout()  # the windows of the node's image, for the display window
        return idmatte._idmatte._display_picture(pixels, tuple(layout["data_window"][:2]),
                                                 tuple(layout["display_window"]), ROLES[view])

    def save_matte(self, path):
        """Writes the current matte as an EXR (the core writer: matte header, atomic)."""
        with self._lock:
            self._layer().save_matte(self.keyer.params["matte_list"], path)
