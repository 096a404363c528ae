# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""python3 -m idmatte.view FILE [--frames LIST] [--port N] [--save-dir DIR] [--layer NAME]"""

import argparse
import asyncio
import os
import signal
import sys

import idmatte

from .server import make_app, serve
from .session import Frames, Session, UsageError


def _parser():
    p = argparse.ArgumentParser(
        prog="idmatte view",
        description="Key and grade ranked ID-coverage EXRs in a browser, served on 127.0.0.1.")
    p.add_argument("file", help="the EXR, or a sequence pattern such as 'shot.####.exr'")
    p.add_argument("--frames", help="frames of a sequence pattern, e.g. 1-48 or 1-10,20 "
                                    "(default: the frames on disk)")
    p.add_argument("--port", type=int, default=0, help="port on 127.0.0.1 (default: any free)")
    p.add_argument("--save-dir", default=".", help="the only folder saves are written to "
                                                   "(default: the current folder)")
    p.add_argument("--layer", default="",
                   help="the layer shown first, by full name or unambiguous suffix (default: the "
                        "first layer whose name ends in 'Object', such as CryptoObject: objects "
                        "are what one keys first; without one, the first layer by name)")
    return p


def main(argv=None):
    args = _parser().parse_args(argv)
    prog = "idmatte view"
    if not 0 <= args.port <= 65535:
        print(f"{prog}: error: --port must be in [0, 65535]", file=sys.stderr)
        return 2
    if not os.path.isdir(args.save_dir):
        print(f"{prog}: error: {args.save_dir}: --save-dir is not a folder", file=sys.stderr)
        return 2
    try:
        session = Session(Frames(args.file, args.frames), args.layer)
    except (UsageError, idmatte.Error) as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        return 2
    app = make_app(session, args.save_dir)

    def ready(url):
        print(f"idmatte view: serving {args.file} on {url}", flush=True)
        print("Open the URL in a browser; Ctrl-C stops.", flush=True)

    # Ctrl-C stops the server even when it was started with SIGINT ignored (a background job
    # of a non-interactive shell inherits that, and Python then raises no KeyboardInterrupt);
    # SIGTERM (a process manager, `kill`) stops it the same way. The first signal starts the
    # stop and later ones are ignored: a second KeyboardInterrupt raised while asyncio shuts
    # down (a `kill` then a Ctrl-C) escaped, and Python then died of SIGINT (exit -2).
    def stop(signum, frame):
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    try:
        asyncio.run(serve(app, args.port, ready))
    except KeyboardInterrupt:
        print("idmatte view: stopped", flush=True)
    except OSError as e:  # e.g. the port is taken
        print(f"{prog}: error: port {args.port}: {e.strerror or e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
