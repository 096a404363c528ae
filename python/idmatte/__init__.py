# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""idmatte: ranked ID-coverage (Cryptomatte) EXRs from Python, with numpy in and out.

Stages, each resolved once::

    File (headers, layers) -> Layer (channels, manifest) -> Selection (a list resolved to ids)
    -> mattes, keyable and preview images, picks, decrypt

Example::

    import idmatte
    f = idmatte.open("render.exr")        # lazy: reads headers only
    f.layers                              # ['CryptoAsset', 'CryptoMaterial', 'CryptoObject']
    L = f.layer("CryptoObject")           # exact name or unambiguous suffix
    L.manifest                            # {name: id_hex} (a lazy read-only Mapping)
    L.tree(depth=2)                       # the names as a tree, split on "/" and ":"
    L.tree(depth=1, under="/city/block_0003")   # one level of a big scene, with list entries
    L.find_names("lamp")                  # {'total', 'names'}: text anywhere, or a pattern
    m = L.matte(["bunny1:*", "ground"])   # numpy float32 (height, width), the data window
    m = L.matte('bunny*, "comma, inside"')  # Nuke-style list text works too
    L.pick(120, 45)                       # {'id': ..., 'name': ..., 'coverage': ..., ...}
    mattes = L.decrypt()                  # {name: matte}, cropped inside, expanded on access

Conventions:

- Lists: a ``str`` is list text as Nuke's and Fusion's Cryptomatte tools write it (commas,
  double quotes, backslash escapes; see parse_list); a Python ``list`` holds one entry (pattern)
  per item, no splitting. In an entry, unescaped ``*``, ``?``, ``[...]`` are wildcards matched
  against manifest names, ``<number>`` is a raw float id, anything else is a name (hashed, so
  it works without a manifest). escape_name() makes the entry matching a name literally.
- Windows are tuples ``(xbegin, ybegin, xend, yend)``, ends exclusive (OpenImageIO's ROI);
  arrays cover the data window, so pixel (x, y) is ``array[y - ybegin, x - xbegin]``.
- Arrays are float32 and C-contiguous, shape (h, w) or (h, w, c), handed over without a copy.
- Long calls release the GIL (their docstrings say so): threads extracting at once overlap.
  ``nthreads=0`` uses OpenImageIO's thread setting, ``nthreads=1`` the calling thread only.
- Errors raise idmatte.Error (a ValueError) with the message the CLI prints, as the subclass
  of its kind: UsageError (bad arguments), InputError (a file that cannot be read),
  FormatError (a corrupt or invalid file), OutputError (cannot write), ResourceError (too
  large); ``except idmatte.Error`` catches them all. Wrong argument types raise TypeError.
- Frame sequences use the CLI's grammar: PathPattern (``####``, ``@@@@``, ``%04d``),
  parse_frame_list (``1-240x2``, ``1,5,10-12``), parse_chunk and chunk_slice (``--chunk K/N``);
  sequence_frames, missing_frames and missing_frames_text resolve and report frames as it does.

Batch jobs over frame sequences, locally or on a Dask cluster: idmatte.jobs.
"""

import json as _json
import os as _os
from collections.abc import Mapping as _Mapping

from . import _idmatte
from ._decrypt import Mattes
from ._idmatte import (
    Error,
    File,
    FormatError,
    InputError,
    Layer,
    OutputError,
    PathPattern,
    ResourceError,
    Selection,
    UnmatchedWarning,
    UsageError,
    __version__,
    cache_stats,
    clear_cache,
    chunk_slice,
    default_ocio_config,
    escape_name,
    format_list,
    has_wildcards,
    hash_name,
    id_from_hex,
    id_hex,
    merge,
    merge_beauty,
    missing_frames,
    missing_frames_text,
    name_to_id,
    open,
    pack,
    parse_chunk,
    parse_frame_list,
    parse_list,
    raw_id_entry,
    sequence_frames,
    set_cache_limit,
    unescape_entry,
    write_layers,
)
from ._interop import from_imagebuf, layer_from_imagebuf as _layer_from_imagebuf, to_imagebuf, write_exr

__all__ = [
    "Error",
    "File",
    "FormatError",
    "InputError",
    "Layer",
    "Manifest",
    "Mattes",
    "OutputError",
    "PathPattern",
    "ResourceError",
    "Selection",
    "UnmatchedWarning",
    "UsageError",
    "__version__",
    "cache_stats",
    "clear_cache",
    "chunk_slice",
    "default_ocio_config",
    "escape_name",
    "format_list",
    "from_imagebuf",
    "has_wildcards",
    "hash_name",
    "id_from_hex",
    "id_hex",
    "jobs",
    "merge",
    "merge_beauty",
    "missing_frames",
    "missing_frames_text",
    "name_to_id",
    "nodes",
    "open",
    "pack",
    "parse_chunk",
    "parse_frame_list",
    "parse_list",
    "raw_id_entry",
    "render",
    "sequence_frames",
    "set_cache_limit",
    "to_imagebuf",
    "unescape_entry",
    "write_exr",
    "write_layers",
]


class Manifest(_Mapping):
    """A layer's manifest (Layer.manifest): a read-only Mapping {name: id_hex}.

    Lazy: ``len``, ``in`` and lookup ask the parsed C++ manifest and iteration (in name order)
    makes one string per name as it goes, so a 250,000-name manifest costs no Python objects up
    front. Equal to a dict with the same items; ``dict(manifest)`` copies it.
    """

    __slots__ = ("_view",)

    def __init__(self, view):
        self._view = view

    def __getitem__(self, name):
        found = self._view.find(name) if isinstance(name, str) else None
        if found is None:
            raise KeyError(name)
        return found

    def __contains__(self, name):
        return isinstance(name, str) and self._view.find(name) is not None

    def __len__(self):
        return len(self._view)

    def __iter__(self):
        return iter(self._view)

    def __repr__(self):
        return "<idmatte.Manifest of %d names>" % len(self)


def _layer_decrypt(self, *, nthreads=0):
    """Every manifest name's matte: a read-only Mapping name -> matte (idmatte.Mattes).

    One pass over the pixels finds, for every manifest name, the bounding box of the pixels
    its id covers and keeps the matte cropped to that box, so the result stays small (a
    1,500-name UHD layer costs megabytes, not tens of gigabytes). As with matte(), the first
    decrypt of a layer streams it from the file (its ranks are not kept) unless they are
    cached already; a second one caches them. Looking a name up expands
    its matte to a full float32 (height, width) array over the data window, each time it is
    looked up (nothing full-size is cached). Mattes.crop(name) gives the cropped view without
    expanding. Names sharing an id (hash collisions) get the same matte. Iterates in manifest
    name order. The GIL is released while decrypting.
    """
    return Mattes(self._decrypt(nthreads), self.name)


Layer.decrypt = _layer_decrypt
Layer.from_imagebuf = staticmethod(_layer_from_imagebuf)


def render(scene, path, *, nthreads=0, compression="zips"):
    """Render a 2D test scene with the reference sampler and write it as Cryptomatte EXR.

    ``scene`` is a dict in the Scene JSON schema (version 1, see INTERFACE.md) or the path of a
    scene file. A dict is dumped to JSON and checked by the same strict parser as a file:
    unknown keys, wrong types and out-of-range values raise idmatte.Error naming the key path,
    e.g. ``scene: objects[2].shape.radius: must be >= 0``. ``path`` must end in ``.exr``.

    Writes beauty R G B A and the layers CryptoObject, CryptoMaterial and CryptoAsset; with
    ``"split": true`` one EXR per layer (``<stem>.<layer>.exr``), with ``"manifest":
    "sidecar"`` JSON manifests next to them. Files are written to temporary names and renamed,
    so a failure leaves nothing behind. The same scene and seed give bit-identical files for
    any ``nthreads``. The GIL is released while rendering.

    Returns the paths written (EXRs first, then sidecar manifests).
    """
    if isinstance(scene, _Mapping):
        try:
            text = _json.dumps(scene)
        except (TypeError, ValueError) as e:
            raise TypeError(f"render: the scene dict is not JSON data: {e}") from None
        return _idmatte._render_json(text, "scene", path, nthreads, compression)
    if isinstance(scene, (str, bytes, _os.PathLike)):
        return _idmatte._render_file(scene, path, nthreads, compression)
    raise TypeError(
        f"render: expected a scene dict or the path of a scene file, got {type(scene).__name__}"
    )


# Shown as members of idmatte (not idmatte._idmatte) by help() and in tracebacks.
for _obj in (File, Layer, PathPattern, Selection):
    _obj.__module__ = __name__
del _obj

from . import jobs  # noqa: E402  (needs the names above)
from . import nodes  # noqa: E402
