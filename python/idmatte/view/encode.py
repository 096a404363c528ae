# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Pictures (8 bits, from the core's display path) to compressed bytes for the page: screen
resolution, PNG or JPEG.

Pillow (Debian's python3-pil) encodes: libpng/libjpeg-turbo with the GIL released, a few
milliseconds for a screen-sized image, where a float EXR of a 1080p frame would be tens of MB.
Mattes and id images go as PNG (lossless, so the page shows exactly the 8-bit matte); the graded
beauty can go as JPEG.
"""

import io

import numpy as np
from PIL import Image

from .. import _idmatte

FORMATS = {"png": ("PNG", "image/png"), "jpeg": ("JPEG", "image/jpeg")}

#: The largest width the page may ask for (a 8K frame is the most any screen shows).
MAX_WIDTH = 8192


def scaled(image, width):
    """A PIL image of `image` (a uint8 picture, Session.image) no wider than `width` (0: full
    size), aspect kept.

    Only ever scales down (the browser scales up for free), with a box filter, so a screen
    pixel is the mean of the pixels it covers and a matte's soft edges stay soft.
    """
    h, w = image.shape[:2]
    pil = Image.fromarray(np.ascontiguousarray(image, dtype=np.uint8))
    if 0 < width < w:
        return pil.resize((width, max(1, round(h * width / w))), Image.BOX)
    return pil


def encode(image, width=0, fmt="png", quality=90):
    """Bytes of `image` (a uint8 picture) at most `width` wide as PNG or JPEG, and its MIME
    type."""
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
    """Writes `image` (a uint8 picture, Session.graded_display_image) as an 8-bit PNG through
    the core's writer.

    Atomic (a temporary file in the same folder, renamed), so a failure leaves no partial file
    and an existing symlink at `path` is replaced, never followed; the file gets the mode any
    new file gets (0666 less the umask), as the CLI's outputs do.
    """
    # The writer takes [0, 1] floats and rounds them to 8 bits: v / 255 comes back as v exactly.
    _idmatte._write_display_picture(path, np.ascontiguousarray(image[..., :3], dtype=np.float32) / 255)
