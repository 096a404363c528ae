# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""numpy <-> OpenImageIO ImageBuf, and writing arrays as EXR."""

import json
from collections.abc import Mapping

import numpy as np

from . import _idmatte


def _windows(shape, like, data_window, display_window):
    """(data window, display window) for an array of ``shape`` (h, w, ...)."""
    h, w = int(shape[0]), int(shape[1])
    if like is not None:
        if data_window is None:
            data_window = like.data_window
        if display_window is None:
            display_window = like.display_window
    if data_window is None:
        data_window = (0, 0, w, h)
    x0, y0, x1, y1 = (int(v) for v in data_window)
    if (x1 - x0, y1 - y0) != (w, h):
        raise _idmatte.UsageError(
            f"data window {tuple(data_window)} is {x1 - x0}x{y1 - y0} but the array is {w}x{h}"
        )
    if display_window is None:
        display_window = (x0, y0, x1, y1)
    return (x0, y0, x1, y1), tuple(int(v) for v in display_window)


def _as_image_array(array, what):
    """``array`` as float32 (h, w) or (h, w, c), refusing what would be written wrong.

    Looked at before converting: numpy turns None into NaN and 255 into 255.0 without a word,
    which would write a silent hole or a matte 255 times too bright.
    """
    if isinstance(array, (str, bytes)) or array is None:
        raise TypeError(f"{what}: expected an array-like of numbers, got {type(array).__name__}")
    try:
        a = np.asarray(array)
    except (TypeError, ValueError) as e:
        raise TypeError(f"{what}: expected an array-like of numbers: {e}") from None
    if a.dtype.kind in "iu":
        raise TypeError(
            f"{what}: {a.dtype} pixels are not written as they are (255 would be stored as "
            f"255.0): convert to float32 first, e.g. array.astype(np.float32) / 255 for 8-bit "
            f"values, or array.view(np.float32) for id bits held as uint32")
    if a.dtype.kind not in "fb":
        what_it_is = "None (or other objects)" if a.dtype.kind == "O" else str(a.dtype)
        raise TypeError(f"{what}: expected an array of numbers, got {what_it_is} elements")
    if a.ndim not in (2, 3):
        raise TypeError(f"{what}: expected shape (h, w) or (h, w, c), got {a.shape}")
    if a.size == 0:
        raise _idmatte.UsageError(f"{what}: the array is empty (shape {a.shape})")
    return np.ascontiguousarray(a, dtype=np.float32)


def _default_channels(nchannels):
    return {1: ["A"], 3: ["R", "G", "B"], 4: ["R", "G", "B", "A"]}.get(
        nchannels, [f"c{i}" for i in range(nchannels)]
    )


def to_imagebuf(array, *, like=None, data_window=None, display_window=None, channels=None):
    """An OpenImageIO ImageBuf (``import OpenImageIO as oiio``) holding a copy of ``array``.

    ``array`` is any array-like of shape (h, w) or (h, w, c), stored as float32. The windows
    default to those of ``like`` (a Layer or Mattes) when given, else the data window is
    (0, 0, w, h) and the display window equals it. ``channels`` defaults to A for one channel,
    R G B for three, R G B A for four. Raises ImportError when OpenImageIO's Python module is
    not installed.

    >>> buf = idmatte.to_imagebuf(L.matte("bunny"), like=L)
    >>> buf.write("matte.exr")
    """
    import OpenImageIO as oiio

    a = _as_image_array(array, "to_imagebuf")
    if a.ndim == 2:
        a = a.reshape(a.shape[0], a.shape[1], 1)
    h, w, c = a.shape
    (x0, y0, x1, y1), (fx0, fy0, fx1, fy1) = _windows(a.shape, like, data_window, display_window)
    spec = oiio.ImageSpec(w, h, c, oiio.FLOAT)
    spec.x, spec.y = x0, y0
    spec.full_x, spec.full_y = fx0, fy0
    spec.full_width, spec.full_height = fx1 - fx0, fy1 - fy0
    names = list(channels) if channels is not None else _default_channels(c)
    if len(names) != c:
        raise _idmatte.UsageError(f"to_imagebuf: {len(names)} channel names for {c} channels")
    spec.channelnames = tuple(names)
    spec.alpha_channel = names.index("A") if "A" in names and c > 1 else -1
    buf = oiio.ImageBuf(spec)
    if not buf.set_pixels(oiio.ROI(x0, x1, y0, y1, 0, 1, 0, c), a):
        raise _idmatte.UsageError(f"to_imagebuf: {buf.geterror()}")
    return buf


def from_imagebuf(buf, *, squeeze=True):
    """The pixels of an OpenImageIO ImageBuf as a float32 C-contiguous numpy array.

    Shape (h, w, c) over the buffer's data window, or (h, w) for a one-channel buffer when
    ``squeeze`` is set (so ``from_imagebuf(to_imagebuf(m))`` gives ``m`` back). Float channels
    come through bit for bit (ids survive); other types are converted by value. A buffer backed
    by a file is read here; a read error raises idmatte.InputError with OpenImageIO's message.
    """
    import OpenImageIO as oiio

    if not isinstance(buf, oiio.ImageBuf):
        raise TypeError(f"from_imagebuf: expected an OpenImageIO.ImageBuf, got {type(buf).__name__}")
    pixels = buf.get_pixels(oiio.FLOAT)
    if pixels is None or buf.has_error:
        raise _idmatte.InputError(f"{buf.name or 'ImageBuf'}: {buf.geterror() or 'cannot read pixels'}")
    a = np.ascontiguousarray(pixels, dtype=np.float32)
    spec = buf.spec()
    a = a.reshape(spec.height, spec.width, spec.nchannels)
    if squeeze and spec.nchannels == 1:
        a = a.reshape(spec.height, spec.width)
    return a


def layer_from_imagebuf(buf, name="", manifest=None):
    """A Layer from the pixels of an OpenImageIO ImageBuf a host holds: no temporary file.

    ``buf`` holds the rank channels (``<layer>NN.R/G/B/A``) and, in its spec, the
    ``cryptomatte/<key>/*`` metadata, found by the same rules as idmatte.open (an image read
    from a Cryptomatte EXR has both). ``name`` is the layer: exact or an unambiguous suffix,
    "" for the only one. ``manifest``, a dict {name: id_hex}, replaces the buffer's own (for a
    buffer whose metadata lost it). The ranks are copied out of ``buf`` now, ids as float32 bit
    patterns, so ``buf`` may change or go afterwards; a sidecar manifest is looked for next to
    ``buf.name`` when it names a file. Every Layer method works on the result, except premult
    (a Layer from memory has no beauty beside it).

    Raises idmatte.UsageError for an empty ImageBuf and TypeError for anything that is not an
    OpenImageIO.ImageBuf; idmatte.Error as File.layer does when the buffer declares no such
    layer. A buffer read as half (or any type but float) keeps no ids: its mattes raise
    idmatte.FormatError saying so.

    >>> buf = oiio.ImageBuf("render.exr")          # or pixels a host made
    >>> L = idmatte.Layer.from_imagebuf(buf, "CryptoObject")
    >>> m = L.matte("bunny*")
    """
    import OpenImageIO as oiio

    if not isinstance(buf, oiio.ImageBuf):
        raise TypeError(
            f"Layer.from_imagebuf: expected an OpenImageIO.ImageBuf, got {type(buf).__name__}"
            + (" (for a file, use idmatte.open(path).layer(name))"
               if isinstance(buf, (str, bytes)) or hasattr(buf, "__fspath__") else ""))
    if manifest is not None and not isinstance(manifest, Mapping):
        raise TypeError(f"Layer.from_imagebuf: manifest: expected a dict {{name: id_hex}}, "
                        f"got {type(manifest).__name__}")
    source = buf.name or ""
    spec = buf.spec()  # reads the header of a buffer backed by a file
    if buf.has_error:
        raise _idmatte.InputError(f"{source or 'ImageBuf'}: cannot read: {buf.geterror()}")
    if not buf.initialized:
        return _idmatte.Layer._from_pixels(np.zeros((0, 0, 0), np.float32), source, (0, 0, 0, 0),
                                           (0, 0, 0, 0), [], [], {}, name, "")
    # The pixels in the buffer's own type (a bit copy for float): the core refuses ids that
    # are not float32 itself, naming the channel, instead of ids converted by value here.
    pixels = buf.get_pixels(spec.format)
    if pixels is None or buf.has_error:
        raise _idmatte.InputError(f"{source or 'ImageBuf'}: {buf.geterror() or 'cannot read pixels'}")
    pixels = np.ascontiguousarray(pixels).reshape(spec.height, spec.width, spec.nchannels)
    native = buf.nativespec()
    stored = ([str(native.channelformat(c)) for c in range(native.nchannels)]
              if native.nchannels == spec.nchannels else [])
    attributes = {p.name: p.value for p in spec.extra_attribs if str(p.type) == "string"}
    data = (spec.x, spec.y, spec.x + spec.width, spec.y + spec.height)
    display = (spec.full_x, spec.full_y, spec.full_x + spec.full_width,
               spec.full_y + spec.full_height)
    text = json.dumps(dict(manifest)) if manifest is not None else ""
    return _idmatte.Layer._from_pixels(pixels, source, data, display, list(spec.channelnames),
                                       stored, attributes, name, text)


def write_exr(path, array, *, like=None, data_window=None, display_window=None, channels=None,
              attributes=None, compression="zip"):
    """Write an array as a float32 OpenEXR file, atomically.

    ``array`` is any array-like of shape (h, w) or (h, w, c); windows and channel names as for
    to_imagebuf(); ``attributes`` a dict of str header attributes. Written to a temporary name
    in the same folder and renamed when complete, so a failure never leaves a partial file.
    ``compression`` is any OpenEXR codec ("zip", "zip:1", "piz", "dwaa:45", ...; lossy ones
    only for pictures); an unknown one is an Error. The file ``like`` was read from is never
    overwritten (idmatte.OutputError). Does not need OpenImageIO's Python module.
    The GIL is released while writing.

    >>> idmatte.write_exr("bunny.exr", mattes["bunny"], like=L)
    """
    a = _as_image_array(array, "write_exr")
    (x0, y0, _, _), display = _windows(a.shape, like, data_window, display_window)
    if channels is None:
        channels = _default_channels(1 if a.ndim == 2 else a.shape[2])
    # The file `like` came from is an input: never replaced (a Layer or File has a path).
    protect = [p for p in [getattr(like, "path", None)] if isinstance(p, str) and p]
    _idmatte._write_exr(path, a, (x0, y0), display, list(channels), attributes, compression,
                        protect)
