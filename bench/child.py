# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""One measured task in a fresh process (bench/run_bench.py starts it): prints one JSON line
{"seconds": load plus work, in-process}. Peak memory is taken by the parent (wait4's maxrss).

    python3 child.py TASK FILE LAYER NAMES_JSON

Every result is touched (summed), so lazy work is paid inside the timing.
  idmatte_one       idmatte: open, one matte
  idmatte_ten       idmatte: open, the matte of ten names in one union
  idmatte_crop_all  idmatte: open, decrypt(), every matte's crop
  idmatte_dense_all idmatte: open, decrypt(), every matte as a full array (each freed after use)
  idmatte_reextract idmatte: ranks decoded, then the best of 20 mattes of one name (work only;
                    also the CPU time per matte, all threads)
  capi_one          cryptomatte-api: load, one mask
  capi_ten          cryptomatte-api: load, ten masks summed
  capi_dense_all    cryptomatte-api: load, every mask as a full array (each freed after use)
"""

import json
import sys
import time


def capi_layer(path, layer):
    import cryptomatte_api as capi
    for cm in capi.Cryptomatte.load(path):
        if cm.metadata().name() == layer:
            return cm
    raise SystemExit(f"{path}: cryptomatte-api found no layer {layer}")


def main():
    task, path, layer, names = sys.argv[1], sys.argv[2], sys.argv[3], json.loads(sys.argv[4])
    one, ten = names[0], names[:10]
    if task.startswith("idmatte"):
        import idmatte
    if task.startswith("capi"):
        import cryptomatte_api  # noqa: F401  (imported before the clock starts, as idmatte is)
    import numpy  # noqa: F401
    check = 0.0
    t0 = time.perf_counter()
    if task == "idmatte_one":
        check = float(idmatte.open(path).layer(layer).matte([one]).sum())
    elif task == "idmatte_ten":
        check = float(idmatte.open(path).layer(layer).matte(ten).sum())
    elif task == "idmatte_crop_all":
        mattes = idmatte.open(path).layer(layer).decrypt()
        for name in mattes:
            check += float(mattes.crop(name)[0].sum())
    elif task == "idmatte_dense_all":
        mattes = idmatte.open(path).layer(layer).decrypt()
        for name in mattes:
            check += float(mattes[name].sum())
    elif task == "idmatte_reextract":
        L = idmatte.open(path).layer(layer)
        L.ranks()
        sel = L.select([one])
        best = float("inf")
        c0 = time.process_time()
        for _ in range(20):
            t1 = time.perf_counter()
            m = L.matte(sel)
            best = min(best, time.perf_counter() - t1)
        cpu = (time.process_time() - c0) / 20  # every thread's CPU time, per matte
        check = float(m.sum())
        print(json.dumps({"seconds": best, "cpu_per_matte": cpu, "check": check}))
        return
    elif task == "capi_one":
        check = float(capi_layer(path, layer).mask(one).sum())
    elif task == "capi_ten":
        cm = capi_layer(path, layer)
        check = float(sum(m for m in cm.masks(ten).values()).sum())
    elif task == "capi_dense_all":
        cm = capi_layer(path, layer)
        for name in cm.metadata().manifest().names():
            check += float(cm.mask(name).sum())
    else:
        raise SystemExit(f"unknown task {task}")
    print(json.dumps({"seconds": time.perf_counter() - t0, "check": check}))


if __name__ == "__main__":
    main()
