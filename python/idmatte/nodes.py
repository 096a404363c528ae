# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Compositing nodes over OpenImageIO images: key with an eyedropper, grade inside a matte.

The same nodes as the C++ library ``idmatte::nodes``, wired in Python::

    from idmatte import nodes
    src = nodes.CryptoSource(file="render.exr", layer="CryptoObject")  # output: the file's RGBA
    key = nodes.Keyer(src, matte_list="bunny1:*")       # output RGBA: source RGB, A = matte
    key.pick(120, 45); key.unpick(30, 80)               # edit key.params["matte_list"]
    key.params["matte_list"] = 'bunny2:body, "comma, inside"'
    rgba = key.evaluate()                               # numpy float32 (h, w, 4)
    grade = nodes.MatteGrade(src, key, transform={"type": "cdl", "slope": [1.2, 1.0, 0.8]})
    out = grade.evaluate()                              # in + matte * (ocio(in) - in)
    g = nodes.Graph.load("comp.json"); g["grade"].evaluate()

Rules every node follows:

- Inputs are other nodes, given positionally in the order of ``input_names`` or by keyword;
  every other keyword is a parameter. ``node.params`` is a live mapping: setting an item
  changes the node (type-checked against the parameter's default; a wrong type or value
  raises idmatte.Error naming ``node.param``).
- ``evaluate()`` returns a read-only float32 numpy array (h, w, channels) over the node's data
  window (or over ``roi=(xbegin, ybegin, xend, yend)``), a view of the node's cached result
  (no copy; ``.copy()`` it to modify). ``evaluate_imagebuf()`` gives an OpenImageIO ImageBuf.
  The GIL is released while evaluating.
- A node recomputes only when its fingerprint (parameters, inputs, file identity) changed:
  a Keyer's list change re-runs only the matte kernel, a grade change only the grade.
- Errors raise idmatte.Error with the message the C++ node puts on its ImageBuf; it starts
  with the name of the node that failed.
"""

import json as _json
from collections.abc import MutableMapping as _MutableMapping

from . import _idmatte
from ._idmatte import Error

_n = _idmatte._nodes

__all__ = [
    "ColorConvert",
    "CryptoSource",
    "Decrypt",
    "Graph",
    "Keyable",
    "Keyer",
    "MatteGrade",
    "Merge",
    "Node",
    "Params",
    "Preview",
]


class Params(_MutableMapping):
    """The parameters of one node as a live mapping {name: value}.

    Values are JSON data (str, bool, int, float, list, dict). Setting an item sets the node's
    parameter at once; its type must be the default's (idmatte.Error otherwise, naming
    ``node.param``). Items cannot be deleted; unknown names raise KeyError.
    """

    def __init__(self, handle):
        self._h = handle

    def __getitem__(self, name):
        if name not in self._h.param_names:
            raise KeyError(name)
        return _json.loads(self._h.param_json(name))

    def __setitem__(self, name, value):
        if name not in self._h.param_names:
            raise KeyError(f"{self._h.type} has no parameter {name!r} "
                           f"(parameters: {', '.join(self._h.param_names)})")
        try:
            text = _json.dumps(value)
        except (TypeError, ValueError) as e:
            raise TypeError(f"{self._h.name or self._h.type}.{name}: not JSON data: {e}") from None
        self._h.set_param_json(name, text)

    def __delitem__(self, name):
        raise TypeError("node parameters cannot be deleted (set them to another value)")

    def __iter__(self):
        return iter(self._h.param_names)

    def __len__(self):
        return len(self._h.param_names)

    def __repr__(self):
        return f"Params({dict(self)!r})"


_classes = {}


def _wrap(handle):
    """The Python node of a C++ node handle (its class chosen by type)."""
    if handle is None:
        return None
    cls = _classes.get(handle.type, Node)
    node = cls.__new__(cls)
    node._h = handle
    return node


def _handle(obj, what):
    if isinstance(obj, Node):
        return obj._h
    if obj is None:
        return None
    raise TypeError(f"{what}: expected a node, got {type(obj).__name__}")


class Node:
    """A node: named inputs, typed parameters, evaluate() -> numpy. Subclassed per type."""

    _type = ""

    def __init__(self, *inputs, name=None, **kwargs):
        if not self._type:
            raise TypeError("make a node of a type: CryptoSource, Keyer, MatteGrade, ...")
        self._h = _n.make(self._type, "" if name is None else str(name))
        names = self._h.input_names
        if len(inputs) > len(names):
            raise TypeError(f"{self._type} takes at most {len(names)} inputs "
                            f"({', '.join(names) or 'none'}), got {len(inputs)}")
        for input_name, node in zip(names, inputs):
            self._h.set_input(input_name, _handle(node, f"{self._type} input {input_name!r}"))
        params = {}
        for key, value in kwargs.items():
            if key in names:
                self._h.set_input(key, _handle(value, f"{self._type} input {key!r}"))
            elif key in self._h.param_names:
                params[key] = value
            else:
                raise TypeError(f"{self._type} has no input or parameter {key!r} (inputs: "
                                f"{', '.join(names) or 'none'}; parameters: "
                                f"{', '.join(self._h.param_names) or 'none'})")
        for key, value in params.items():
            self.params[key] = value

    @property
    def type(self):
        """The node's type name as graph files spell it, e.g. "Keyer"."""
        return self._h.type

    @property
    def name(self):
        """The node's name (its name in a graph; used in error messages)."""
        return self._h.name

    @name.setter
    def name(self, value):
        self._h.name = str(value)

    @property
    def params(self):
        """The parameters as a live mapping (see Params)."""
        return Params(self._h)

    @property
    def input_names(self):
        """The names of the node's inputs, in positional order."""
        return list(self._h.input_names)

    @property
    def inputs(self):
        """The connected inputs: {input name: node or None}."""
        return {k: _wrap(self._h.input(k)) for k in self._h.input_names}

    def set_input(self, name, node):
        """Connect ``node`` to input ``name`` (None disconnects)."""
        self._h.set_input(name, _handle(node, f"{self.type} input {name!r}"))

    def fingerprint(self):
        """The fingerprint deciding recomputation: parameters, inputs, file identity."""
        return self._h.fingerprint()

    @property
    def compute_count(self):
        """How many times this node computed its image (cached evaluations not counted)."""
        return self._h.compute_count

    def evaluate(self, roi=None, *, nthreads=0):
        """The node's image: a read-only float32 numpy array (h, w, channels).

        Covers the data window, or ``roi`` = (xbegin, ybegin, xend, yend). A view of the
        node's cached result (no copy). Raises idmatte.Error naming the node that failed.
        The GIL is released while evaluating.
        """
        return self._h.evaluate(roi, nthreads)

    def evaluate_imagebuf(self, roi=None, *, nthreads=0):
        """The node's image as an OpenImageIO ImageBuf (a copy), with its windows, channel
        names and string attributes.

        Raises idmatte.Error as evaluate(); the GIL is released while evaluating.
        """
        from ._interop import to_imagebuf

        array = self.evaluate(roi, nthreads=nthreads)
        data, display, channels, attributes = self._h.layout(roi, nthreads)
        buf = to_imagebuf(array, data_window=data, display_window=display, channels=channels)
        for name, value in attributes.items():
            buf.specmod().attribute(name, value)
        return buf

    def __eq__(self, other):
        return isinstance(other, Node) and other._h is self._h

    def __hash__(self):
        return id(self._h)

    def __repr__(self):
        return f"nodes.{self.type}(name={self.name!r}, params={dict(self.params)!r})"


class CryptoSource(Node):
    """A file's RGBA beauty and one crypto layer.

    Parameters: ``file`` (a path; relative to the graph file in a graph; may hold a ``####``
    frame token), ``layer`` (a name or unambiguous suffix; empty for the only layer),
    ``manifest`` (a sidecar JSON manifest overriding the file's). Output: the beauty RGBA.
    The file comes from the shared cache; a file changed on disk is read again.
    """

    _type = "CryptoSource"

    @property
    def layers(self):
        """The crypto layers of the file."""
        return self._h.layers()

    @property
    def layer(self):
        """The full name of the layer the node uses."""
        return self._h.layer_name()

    @property
    def manifest(self):
        """The manifest in use {name: id_hex} (the override's when one is set)."""
        return self._h.manifest()

    @property
    def frame(self):
        """The frame a ``####`` token in ``file`` stands for."""
        return self._h.frame()

    @frame.setter
    def frame(self, value):
        self._h.set_frame(int(value))


class Keyer(Node):
    """A matte from a list of names, with the eyedropper of the reference tools.

    Input ``source`` (a CryptoSource). Parameters: ``matte_list`` (list text as Nuke's
    Cryptomatte writes it), ``single_selection`` (each pick replaces the list), ``output``
    (``rgba``: source RGB, A = matte; ``matte_only``: the matte in all four channels;
    ``premult``: source RGB times the matte), ``unpremult`` (divide the source RGB by its
    alpha first).
    """

    _type = "Keyer"

    def pick(self, x, y):
        """Eyedropper add at pixel (x, y): edits ``params["matte_list"]`` as FORMAT.md says.

        Adds the highest-ranked id there that is not 0, has coverage > 0 and is not yet in
        the list (so repeated picks on an edge walk down the ranks); with single_selection
        the list is replaced. Nothing there: the list is unchanged. Returns a dict: found,
        id, name, coverage, rank, entry, and the new entries and list. GIL released.
        """
        return self._h.pick(int(x), int(y))

    def unpick(self, x, y):
        """Eyedropper remove at (x, y): the highest-ranked id there that the list selects is
        removed, with every entry naming it (by name, by a name hashing to it, or raw).
        Returns the same dict as pick(). GIL released.
        """
        return self._h.unpick(int(x), int(y))

    @property
    def manifest(self):
        """The manifest of the source's layer {name: id_hex}."""
        return self._h.manifest()


class Keyable(Node):
    """The keyable image of input ``source``: R, G id colours, B the rank-0 id, A = 1."""

    _type = "Keyable"


class Preview(Node):
    """The colour preview of input ``source`` (``mode`` colors or edges), with the selection
    of the optional input ``highlight`` (a Keyer) lifted towards white. A = 1."""

    _type = "Preview"


class Decrypt(Node):
    """Every manifest name's matte of input ``source``, one channel each (ASCII unique channel
    names; the real names in the ImageBuf's ``idmatte/channel_names`` attribute, JSON channel
    -> name, as in a decrypt EXR the CLI writes)."""

    _type = "Decrypt"


class MatteGrade(Node):
    """An OpenColorIO transform applied only through a matte: in + matte * (ocio(in) - in).

    Inputs ``image`` and ``matte`` (its A channel; not connected: everywhere). Parameters:
    ``transform`` - {"type": "cdl", "slope", "offset", "power", "sat"}, {"type":
    "exposure_contrast", "exposure", "contrast", "pivot"}, {"type": "colorspace", "src",
    "dst"} or {"type": "look", "name"}; ``premultiplied`` (default True: colour is
    unpremultiplied around the transform; alpha is never changed); ``config`` (an .ocio
    path; empty: $OCIO, else the shipped config).
    """

    _type = "MatteGrade"


class ColorConvert(Node):
    """Colour conversion of input ``image``: ``src`` (default scene_linear) to ``dst`` (a
    colour space) or to ``display`` / ``view``; ``premultiplied``, ``config`` as MatteGrade."""

    _type = "ColorConvert"


class Merge(Node):
    """``fg`` over ``bg``, optionally limited by ``mask`` (its A channel):
    bg + mask * (over(fg, bg) - bg)."""

    _type = "Merge"


for _cls in (CryptoSource, Keyer, Keyable, Preview, Decrypt, MatteGrade, ColorConvert, Merge):
    _classes[_cls._type] = _cls
del _cls


class Graph:
    """Nodes connected by name, evaluated on demand, saved and loaded as JSON (INTERFACE.md).

    Relative CryptoSource files are relative to the graph file's folder. Loading refuses an
    invalid graph (unknown type, missing input, cycle, wrong parameter type) with an
    idmatte.Error naming the file and the node.
    """

    def __init__(self, nodes=(), output=None):
        self._g = _n.Graph()
        for node in nodes:
            self.add(node)
        if output is not None:
            self.output = output

    @classmethod
    def load(cls, path):
        """Read and check a graph file. The GIL is released while reading."""
        g = cls.__new__(cls)
        g._g = _n.Graph.load(path)
        return g

    @classmethod
    def from_dict(cls, data, base_dir=""):
        """A graph from a dict in the graph file format (relative files: to ``base_dir``)."""
        g = cls.__new__(cls)
        g._g = _n.Graph.from_json(_json.dumps(data), str(base_dir))
        return g

    def to_dict(self):
        """The graph in the graph file format, as a dict."""
        return _json.loads(self._g.to_json())

    def save(self, path):
        """Write the graph file (atomically: a temporary name, then renamed)."""
        self._g.save(path)

    def add(self, node):
        """Add a named node (its inputs must be nodes of this graph when it is checked)."""
        self._g.add(_handle(node, "Graph.add"))
        return node

    def __getitem__(self, name):
        return _wrap(self._g.node(name))

    def __contains__(self, name):
        return self._g.find(name) is not None

    def __iter__(self):
        return iter(self._g.names())

    def __len__(self):
        return len(self._g.names())

    @property
    def names(self):
        """The node names, in graph order."""
        return list(self._g.names())

    @property
    def output(self):
        """The name of the node evaluate() evaluates by default."""
        return self._g.output

    @output.setter
    def output(self, name):
        self._g.output = name

    def check(self):
        """Raise idmatte.Error naming the node when an input is missing or there is a cycle."""
        self._g.check()

    def set_frame(self, frame):
        """The frame ``####`` tokens in CryptoSource files stand for."""
        self._g.set_frame(int(frame))

    def set(self, assignment):
        """Set a parameter from text "node.param=value" (as ``idmatte --set``)."""
        self._g.set_from_text(assignment)

    def evaluate(self, name=None, roi=None, *, nthreads=0):
        """Evaluate node ``name`` (default: output) as Node.evaluate does."""
        return self[name or self.output].evaluate(roi, nthreads=nthreads)

    def __repr__(self):
        return f"nodes.Graph({self.names!r}, output={self.output!r})"
