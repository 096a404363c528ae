# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Float images to compressed bytes for the page: 8 bits, screen resolution, PNG or JPEG.

Pillow (Debian's python3-pil) encodes: libpng/libjpeg-turbo with the GIL released, a few
milliseconds for a screen-sized image, where a float EXR of a 1080p frame would be tens of MB.
Mattes and id images go as PNG (lossless, so the page shows exactly the 8-bit matte); the graded
beauty can go as JPEG.
"""

import io
import os
import tempfile

import numpy as np
from PIL import Image

FORMATS = {"png": ("PNG", "image/png"), "jpeg": ("JPEG", "image/jpeg")}

#: The largest width the page may ask for (a 8K frame is the most any screen shows).
MAX_WIDTH = 8192


def to_8bit(image):
    """float (h, w) or (h, w, 3) in [0, 1] -> uint8, rounded to nearest; NaN -> 0."""
    out = np.multiply(image, np.float32(255.0), dtype=np.float32)  # the only full-size copy
    out += np.float32(0.5)
    np.clip(out, 0.0, 255.0, out=out)
    with np.errstate(invalid="ignore"):       # NaN (corrupt coverage) casts to 0
        return out.astype(np.uint8)


def scaled(image, width):
    """A PIL image of `image` (float) no wider than `width` (0: full size), aspect kept.

    Only ever scales down (the browser scales up for free), with a box filter, so a screen
    pixel is the mean of the pixels it covers and a matte's soft edges stay soft. A matte is
    scaled as float before the 8-bit conversion (less to convert, no double rounding).
    """
    h, w = image.shape[:2]
    size = (width, max(1, round(h * width / w))) if 0 < width < w else None
    if image.ndim == 2 and size:
        small = Image.fromarray(np.ascontiguousarray(image, dtype=np.float32), "F")
        image = np.asarray(small.resize(size, Image.BOX))
        size = None
    pil = Image.fromarray(to_8bit(image))
    return pil.resize(size, Image.BOX) if size else pil


def encode(image, width=0, fmt="png", quality=90):
    """Bytes of `image` (float, [0,1]) at most `width` wide as PNG or JPEG, and its MIME type."""
    kind, mime = FORMATS[fmt]
    pil = scaled(image, width)
    buf = io.BytesIO()
    if kind == "PNG":
        # Level 1: mattes and id colours are flat and compress well already; time matters more.
        pil.save(buf, kind, compress_level=1)
    else:
        pil.save(buf, kind, quality=quality)
    return buf.getvalue(), mime


def write_png(image, path):
    """Writes `image` (float, display-referred [0,1]) as an 8-bit PNG, atomically.

    Written to a temporary file in the same folder and renamed, so a failure leaves no partial
    file and an existing symlink at `path` is replaced, never followed.
    """
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".idmatte-", suffix=".png", dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            scaled(image, 0).save(f, "PNG")
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
