# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Compositing nodes over OpenImageIO images: key with an eyedropper, grade inside a matte.

The same nodes as the C++ library ``idmatte::nodes``, wired in Python::

    from idmatte import nodes
    src = nodes.CryptoSource(file="render.exr", layer="CryptoObject")  # output: the file's RGBA
    key = nodes.Keyer(src, matte_list="bunny1:*")       # output RGBA: source RGB, A = matte
    key.pick(120, 45); key.unpick(30, 80)               # edit key.params["matte_list"]
    key.params["matte_list"] = 'bunny2:body, "comma, inside"'
    rgba = key.evaluate()                               # numpy float32 (h, w, 4)
    ctx = nodes.Context(frame=12, roi=(0, 0, 256, 256)) # an evaluation: frame, region, ...
    part = key.evaluate(ctx); key.layout(ctx)           # the region; its windows, no pixels
    grade = nodes.MatteGrade(src, key, transform={"type": "cdl", "slope": [1.2, 1.0, 0.8]})
    out = grade.evaluate()                              # in + matte * (ocio(in) - in)
    g = nodes.Graph.load("comp.json"); g["grade"].evaluate()

Rules every node follows:

- Inputs are other nodes, given positionally in the order of ``input_names`` or by keyword;
  every other keyword is a parameter. ``node.params`` is a live mapping: setting an item
  changes the node (type-checked against the parameter's default; a wrong type or value
  raises idmatte.Error naming ``node.param``).
- Every evaluation takes a Context (frame, roi, nthreads, variables); nodes hold no frame of
  their own, so one graph serves two frames or two regions at once from two threads.
- ``evaluate(ctx)`` returns a read-only float32 numpy array (h, w, channels) over the node's
  data window (or over the context's ``roi=(xbegin, ybegin, xend, yend)``), a view of the
  shared cached result (no copy; ``.copy()`` it to modify). ``evaluate_imagebuf()`` gives an
  OpenImageIO ImageBuf; ``layout(ctx)`` the windows and channels without computing pixels.
  The GIL is released while evaluating.
- Results live in one shared cache (cache_stats()) under (fingerprint, region): a Keyer's list
  change re-runs only the matte kernel, a grade change only the grade, and frames or regions
  switched back and forth are computed once while they fit.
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
    "Context",
    "CryptoMerge",
    "CryptoSource",
    "Decrypt",
    "Encrypt",
    "Graph",
    "Keyable",
    "Keyer",
    "MatteGrade",
    "Merge",
    "Node",
    "Params",
    "Preview",
    "cache_stats",
    "clear_cache",
    "set_cache_limit",
]


class Context:
    """What one evaluation is for: ``frame`` (what a ``####`` token in a CryptoSource file
    stands for, default 1), ``roi`` (xbegin, ybegin, xend, yend; None: everything),
    ``nthreads`` (0: OpenImageIO's setting) and ``variables`` (named JSON values a host adds).
    Immutable; make one per request."""

    __slots__ = ("frame", "roi", "nthreads", "variables")

    def __init__(self, frame=1, roi=None, nthreads=0, variables=None):
        object.__setattr__(self, "frame", int(frame))
        object.__setattr__(self, "roi", _n.window(roi))
        object.__setattr__(self, "nthreads", int(nthreads))
        object.__setattr__(self, "variables", dict(variables or {}))

    def __setattr__(self, name, value):
        raise AttributeError("a Context is immutable: make another")

    def _args(self):
        return (self.frame, self.roi, self.nthreads, _json.dumps(self.variables))

    def __repr__(self):
        return (f"nodes.Context(frame={self.frame}, roi={self.roi}, nthreads={self.nthreads}, "
                f"variables={self.variables!r})")


def _context(context, roi, nthreads):
    """The Context of an evaluate() call: the one given, else one from roi / nthreads (a roi
    tuple in the first position is taken as the roi, as before contexts)."""
    if isinstance(context, Context):
        return context
    if context is not None:
        roi = context
    return Context(roi=roi, nthreads=nthreads)


def cache_stats():
    """The shared node result cache as a dict: hits, waits (hits that waited for another
    thread computing the same result), misses, evictions, entries, bytes and max_bytes (also
    under idmatte.cache_stats()["results"])."""
    return dict(_n.cache_stats())


def set_cache_limit(max_bytes):
    """Bound the shared node result cache to ``max_bytes`` (least recently used results are
    evicted first; default $IDMATTE_NODE_CACHE_MB megabytes, else 1 GiB)."""
    _n.set_cache_limit(int(max_bytes))


def clear_cache():
    """Drop every cached node result (arrays already returned stay valid) and reset its stats."""
    _n.clear_cache()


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

    def evaluate(self, context=None, *, roi=None, nthreads=0):
        """The node's image in ``context`` (a Context; default frame 1, the whole image): a
        read-only float32 numpy array (h, w, channels).

        Covers the data window, or the context's roi (xbegin, ybegin, xend, yend); a roi tuple
        or ``roi=`` alone is a context with that region. A view of the shared cached result
        (no copy). Raises idmatte.Error naming the node that failed (idmatte.UsageError for a
        bad parameter or a missing input). The GIL is released while evaluating.
        """
        return self._h.evaluate(*_context(context, roi, nthreads)._args())

    def layout(self, context=None):
        """What evaluate(context) gives, without computing pixels: {"data_window": (x0, y0,
        x1, y1), "display_window": (...), "channels": [...], "format": "float"}."""
        return self._h.layout(*_context(context, None, 0)._args())

    def evaluate_imagebuf(self, context=None, *, roi=None, nthreads=0):
        """The node's image as an OpenImageIO ImageBuf (a copy), with its windows, channel
        names and string attributes.

        Raises idmatte.Error as evaluate(); the GIL is released while evaluating.
        """
        from ._interop import to_imagebuf

        ctx = _context(context, roi, nthreads)
        array = self.evaluate(ctx)
        data, display, channels, attributes = self._h.result_layout(*ctx._args())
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


class _CryptoNode(Node):
    """A node that carries a crypto layer downstream (CryptoSource, Keyer, CryptoMerge,
    Encrypt)."""

    def crypto_layer(self, context=None):
        """The crypto layer this node's image comes from in ``context`` (default frame 1), as
        an idmatte.Layer: every Layer method (matte, decrypt, pick, ...) works on it, and
        idmatte.write_layers() writes it. GIL released."""
        return self._h.crypto_layer(_context(context, None, 0).frame)


class CryptoSource(_CryptoNode):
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

    def resolved_path(self, frame=1):
        """The path ``file`` names for ``frame`` (its frame token replaced)."""
        return self._h.resolved_path(int(frame))


class Keyer(_CryptoNode):
    """A matte from a list of names, with the eyedropper of the reference tools.

    Input ``source`` (a CryptoSource). Parameters: ``matte_list`` (list text as Nuke's
    Cryptomatte writes it), ``single_selection`` (each pick replaces the list), ``output``
    (``rgba``: source RGB, A = matte; ``matte_only``: the matte in all four channels;
    ``premult``: source RGB times the matte), ``unpremult`` (divide the source RGB by its
    alpha first).
    """

    _type = "Keyer"

    def pick(self, x, y, context=None):
        """Eyedropper add at pixel (x, y): edits ``params["matte_list"]`` as FORMAT.md says.

        Adds the highest-ranked id there that is not 0, has coverage > 0 and is not yet in
        the list (so repeated picks on an edge walk down the ranks); with single_selection
        the list is replaced. Nothing there: the list is unchanged. Returns a dict: found,
        id, name, coverage, rank, entry, and the new entries and list. Picks on the frame of
        ``context`` (default 1). GIL released.
        """
        return self._h.pick(int(x), int(y), _context(context, None, 0).frame)

    def unpick(self, x, y, context=None):
        """Eyedropper remove at (x, y): the highest-ranked id there that the list selects is
        removed, with every entry naming it (by name, by a name hashing to it, or raw).
        Returns the same dict as pick(). GIL released.
        """
        return self._h.unpick(int(x), int(y), _context(context, None, 0).frame)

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

    Inputs ``image`` and ``matte`` (its A channel; not connected: refused with
    idmatte.UsageError unless ``whole_image`` is True, which grades everywhere). Parameters:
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


class CryptoMerge(_CryptoNode):
    """Two crypto layers merged per pixel, as idmatte.merge(): inputs ``a`` (the foreground)
    and ``b`` (the background), crypto nodes. Parameters: ``mode`` (``over``: c_A + (1 -
    alpha_A) c_B; ``plus``: c_A + c_B, exact for holdout-split renders), ``depth`` (ranks kept;
    0: the larger input depth), ``drop_a`` / ``drop_b`` (list text: ids removed from that input
    first, their coverage becoming the null id). Output: the beauty, A over B (A + B for plus);
    crypto_layer() is the merged layer, which Keyer, Keyable, Preview and Decrypt read."""

    _type = "CryptoMerge"


class Encrypt(_CryptoNode):
    """A matte added to a crypto layer as the id of a name, as Layer.encrypt(): inputs
    ``source`` (a crypto node) and ``matte`` (any node; its ``channel``, default A, else Y).
    Parameters: ``name`` (the new id's name; empty: the matte node's name), ``mode`` (over,
    under or plus), ``channel``. Here ``name=`` is that parameter, as ``--encrypt:name=``
    is: the node's own name is ``node_name=`` (or the ``.name`` property). A name whose id the
    manifest gives to another name raises idmatte.UsageError naming both. Output: the
    source's image; crypto_layer() is the new layer."""

    _type = "Encrypt"

    def __init__(self, *inputs, name=None, node_name=None, **kwargs):
        super().__init__(*inputs, name=node_name, **kwargs)
        if name is not None:
            self.params["name"] = name


for _cls in (CryptoSource, Keyer, Keyable, Preview, Decrypt, MatteGrade, ColorConvert, Merge,
             CryptoMerge, Encrypt):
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

    def set(self, assignment):
        """Set a parameter from text "node.param=value" (as ``idmatte --set``)."""
        self._g.set_from_text(assignment)

    def evaluate(self, context=None, name=None, *, roi=None, nthreads=0):
        """Evaluate node ``name`` (default: output) in ``context`` as Node.evaluate does
        (a node name in the first position is taken as ``name``)."""
        if isinstance(context, str):
            context, name = name, context
        return self[name or self.output].evaluate(_context(context, roi, nthreads))

    def layout(self, context=None, name=None):
        """Node ``name``'s (default: output) layout in ``context``, as Node.layout."""
        return self[name or self.output].layout(context)

    def provenance(self, name=None, frame=1):
        """What an output of node ``name`` (default: output) was made from, as the CLI records
        it in ``idmatte/graph``: {"graph", "sources", "lists"}."""
        return _json.loads(self._g.provenance_json(name or "", int(frame)))

    def export_looks(self, path, frame=1):
        """Hand the grades back to 3D: each MatteGrade whose transform is a CDL as an ASC CDL
        ColorCorrection in ``path`` (a .ccc; id = the node's name, Description = its matte
        list; OpenColorIO's FileTransform reads it by cccid), and ``looks.json`` beside it
        (``path`` with the extension .json): {grade name: {"transform", "list", "names",
        "keyer"}}, names being what the list selects in the source's manifest for ``frame``;
        a colorspace or look transform is recorded there by name. GIL released."""
        self._g.export_looks(path, int(frame))

    def looks(self, frame=1):
        """What export_looks writes to looks.json, as a dict."""
        return _json.loads(self._g.looks_json(int(frame)))

    @property
    def frame_pattern(self):
        """The first CryptoSource file with a frame token, joined to the graph's folder ("" when
        none has one): the sequence the graph reads."""
        return self._g.frame_pattern()

    def __repr__(self):
        return f"nodes.Graph({self.names!r}, output={self.output!r})"
