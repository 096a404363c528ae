#!/usr/bin/env python3
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""pytest for `make sanitize`'s CLI suites: they import the instrumented idmatte module and run
the instrumented command.

The interpreter is started with the sanitizer runtimes preloaded and leak checks off (CPython
is not leak-clean at exit); the runtimes read ASAN_OPTIONS once, at start. Every process the
tests start then gets what an instrumented program needs: IDMATTE_CHILD_ASAN_OPTIONS as its
ASAN_OPTIONS (leak checks on) and no LD_PRELOAD.
"""

import os
import sys

import pytest

os.environ["ASAN_OPTIONS"] = os.environ.pop("IDMATTE_CHILD_ASAN_OPTIONS")
os.environ.pop("LD_PRELOAD", None)
sys.exit(pytest.main(sys.argv[1:]))
