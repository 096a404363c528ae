# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""idmatte.view: eyedropper keying and matte-limited grading in a browser, served locally.

    python3 -m idmatte.view render.exr [--port N] [--save-dir DIR] [--layer NAME]
    python3 -m idmatte.view 'shot.####.exr' --frames 1-48      # adds a frame slider
    idmatte view render.exr                                     # the same, from the command

Starts a server on 127.0.0.1 only and prints the page's URL with its random token; Ctrl-C stops
it. The page is a thin client over idmatte.nodes (CryptoSource, Keyer, Keyable, Preview,
MatteGrade, ColorConvert): session.py holds the graph, server.py the HTTP side, encode.py turns
float images into PNG/JPEG at screen resolution, static/ is the page (no build step, no CDN).
"""

from .session import Frames, Session, UsageError  # noqa: F401
from .server import make_app, serve  # noqa: F401
