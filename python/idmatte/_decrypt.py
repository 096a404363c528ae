# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The result of Layer.decrypt(): a Mapping name -> matte over cropped storage."""

from collections.abc import Mapping


class Mattes(Mapping):
    """Every manifest name's matte of one layer, as a read-only Mapping name -> matte.

    Made by Layer.decrypt(). Inside, each matte is kept cropped to the bounding box of the
    pixels its id covers (idmatte::decrypt's SparseMatte), so the whole mapping costs about
    ``nbytes`` bytes however many names there are. ``mattes[name]`` expands that name's matte
    to a new float32 (height, width) array over the layer's data window, each time (nothing
    full-size is kept: hold on to the array if you need it twice). ``crop(name)`` returns the
    cropped view and its box without expanding. Iteration is in manifest name order.
    An unknown name raises KeyError, as for a dict.
    """

    __slots__ = ("_sparse", "_layer", "__weakref__")

    def __init__(self, sparse, layer_name):
        self._sparse = sparse
        self._layer = layer_name

    def _index(self, name):
        i = self._sparse.index(name) if isinstance(name, str) else -1
        if i < 0:
            raise KeyError(name)
        return i

    def __getitem__(self, name):
        """The full matte of ``name``: float32 (height, width) over the data window.

        Expanded from the crop on every lookup (GIL released while expanding).
        """
        return self._sparse.expand(self._index(name))

    def __iter__(self):
        return iter(self._sparse.names)

    def __len__(self):
        return len(self._sparse)

    def __contains__(self, name):
        return isinstance(name, str) and self._sparse.index(name) >= 0

    def crop(self, name):
        """(array, bbox): the matte cropped to its bounding box, without expanding.

        ``array`` is a read-only float32 view of shape (bbox height, bbox width) into the
        decrypted storage; ``bbox`` is (xbegin, ybegin, xend, yend) in image coordinates, or
        None (with a (0, 0) array) when the id covers no pixel. Outside the box the matte is 0.
        """
        if not isinstance(name, str):
            raise KeyError(name)
        return self._sparse.crop(name)

    def bbox(self, name):
        """The bounding box (xbegin, ybegin, xend, yend) of the pixels ``name`` covers, or None."""
        return self._sparse.bbox(self._index(name))

    def id(self, name):
        """The id of ``name`` as its "%08x" manifest spelling."""
        return self._sparse.id(self._index(name))

    def save(self, path, *, split=False, compression="zip"):
        """Write the mattes as EXR, as the CLI's ``--decrypt -o`` does; returns the paths written.

        One file (default): one float channel per name (a safe, unique channel name; the real
        names in the header attribute ``idmatte/channel_names``, JSON channel -> name) and the
        decrypted names' manifest in ``idmatte/manifest``. ``split=True``: one matte file per
        name, at ``path`` with ``{name}`` replaced by the safe name, or else ``.<name>`` put
        before the extension; each has the matte header of the entry selecting that name
        (``idmatte/matte_list``). The same headers, byte for byte, as the CLI writes. Written
        to temporary names and renamed; the input is never overwritten. ``compression`` is
        lossless (zip, zip:1 to zip:9, zips, piz, rle, none): a lossy one is an Error, as for
        the CLI. GIL released.
        """
        return self._sparse.save(path, split, compression)

    @property
    def nbytes(self):
        """Bytes held by the cropped mattes (what the whole mapping costs)."""
        return self._sparse.nbytes

    @property
    def data_window(self):
        """The region every expanded matte covers: (xbegin, ybegin, xend, yend)."""
        return self._sparse.data_window

    @property
    def display_window(self):
        """The layer's display window: (xbegin, ybegin, xend, yend)."""
        return self._sparse.display_window

    @property
    def shape(self):
        """(height, width) of every expanded matte."""
        x0, y0, x1, y1 = self._sparse.data_window
        return (y1 - y0, x1 - x0)

    def __repr__(self):
        return (
            f"<idmatte.Mattes of layer '{self._layer}': {len(self)} names, "
            f"{self.nbytes / 1e6:.1f} MB cropped>"
        )


Mattes.__module__ = "idmatte"
