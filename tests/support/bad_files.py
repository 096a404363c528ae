# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Hostile files shared by the suites (the reliability corpus, the CLI's exit codes, Python's
exception kinds), built from idmatte_reference's writer, never through idmatte."""

import struct


def exr_header_end(path):
    """Byte offset just past the (single-part) header's terminating null byte."""
    data = open(path, "rb").read()
    pos = 8  # magic + version
    while True:
        end = data.index(b"\0", pos)
        if end == pos:
            return pos + 1
        t_end = data.index(b"\0", end + 1)
        size = struct.unpack_from("<i", data, t_end + 1)[0]
        pos = t_end + 5 + size


def claim_huge_window(path, size=60000):
    """Rewrite a one-chunk, zip-compressed, single-part EXR (a 1-pixel-high image) so that its
    header claims a `size` x `size` data and display window: a complete offset table whose
    entries all point at the one real chunk, so OpenEXR opens it and only a reader that
    allocates before it reads is in trouble. The file stays a few hundred KB."""
    data = open(path, "rb").read()
    end = exr_header_end(path)
    header, chunk = bytearray(data[:end]), data[end + 8:]
    for attr in (b"dataWindow\0box2i\0", b"displayWindow\0box2i\0"):
        at = header.index(attr) + len(attr) + 4
        header[at:at + 16] = struct.pack("<iiii", 0, 0, size - 1, size - 1)
    nchunks = (size + 15) // 16  # zip: 16 scanlines per chunk
    where = len(header) + 8 * nchunks
    open(path, "wb").write(bytes(header) + struct.pack("<Q", where) * nchunks + chunk)
    return path
