#!/usr/bin/env python3
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""What Layer.from_imagebuf costs a Python host that holds an OpenImageIO ImageBuf, against the
temporary file it replaces, on a rendered 1080p layer of 1,536 ids (6 ranks). All measured in
this run: the host's own read of the buffer (not idmatte's cost, for scale), the layer from the
buffer (numpy pixels -> the core's rank planes) and its first matte, and the temporary-file
route (write the buffer as EXR, open it, decode the ranks, the same matte). Prints the ratio
from_imagebuf / temporary file (the goal: below 1).

    PYTHONPATH=build/python /usr/bin/python3 bench/bench_from_imagebuf.py [--repeat 5]
"""

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

import idmatte

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_python import LIST, bench_scene  # noqa: E402


def best(f, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times), statistics.median(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="idmatte_fib_"))
    render = work / "render.exr"
    idmatte.render(bench_scene(samples=4), str(render))
    buf = oiio.ImageBuf(str(render))
    read = best(lambda: oiio.ImageBuf(str(render)).read(force=True), args.repeat)
    buf.read(force=True)

    def from_buffer():
        return idmatte.Layer.from_imagebuf(buf, "CryptoObject").matte(LIST)

    def via_file():
        tmp = work / "tmp.exr"
        buf.write(str(tmp))
        idmatte.clear_cache()
        return idmatte.open(str(tmp)).layer("CryptoObject").matte(LIST)

    assert np.array_equal(from_buffer(), via_file())
    mem, file = best(from_buffer, args.repeat), best(via_file, args.repeat)
    print(f"host's ImageBuf read (for scale)   best {read[0] * 1e3:7.1f} ms  median {read[1] * 1e3:7.1f} ms")
    print(f"Layer.from_imagebuf + matte         best {mem[0] * 1e3:7.1f} ms  median {mem[1] * 1e3:7.1f} ms")
    print(f"temporary EXR + open + matte        best {file[0] * 1e3:7.1f} ms  median {file[1] * 1e3:7.1f} ms")
    print(f"ratio from_imagebuf / temporary file: {mem[0] / file[0]:.2f} (goal < 1)")


if __name__ == "__main__":
    main()
