#!/usr/bin/env python3
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Time one suite of `make test`, or print the table of the suites timed so far.

    timed.py LOG NAME -- COMMAND...   run COMMAND, append NAME, wall and CPU seconds, exit code
                                      to LOG; exit with COMMAND's code
    timed.py LOG                      print LOG as a table, with the total CPU time

CPU is user + system time of every process COMMAND started and waited for (getrusage of the
children): on a shared machine wall time swells with the load, CPU time much less, so both
are printed.
"""

import resource
import subprocess
import sys
import time


def cpu_of_children():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(log, name, command):
    start, cpu = time.monotonic(), cpu_of_children()
    code = subprocess.call(command)
    wall, cpu = time.monotonic() - start, cpu_of_children() - cpu
    with open(log, "a") as f:
        f.write(f"{name}\t{wall:.1f}\t{cpu:.1f}\t{code}\n")
    return code


def report(log):
    try:
        rows = [line.rstrip("\n").split("\t") for line in open(log) if line.strip()]
    except FileNotFoundError:
        rows = []
    print(f"{'suite':<22} {'wall s':>8} {'cpu s':>8}  result")
    for name, wall, cpu, code in rows:
        print(f"{name:<22} {float(wall):8.1f} {float(cpu):8.1f}  "
              f"{'ok' if code == '0' else 'FAILED (exit ' + code + ')'}")
    # Wall times overlap (a build runs behind the suites); CPU times add up.
    print(f"{'total CPU':<22} {'':>8} {sum(float(r[2]) for r in rows):8.1f}")
    return 0


def main(argv):
    if len(argv) == 2:
        return report(argv[1])
    if len(argv) >= 5 and argv[3] == "--":
        return run(argv[1], argv[2], argv[4:])
    print(__doc__.strip(), file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
