# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Setup shared by every Python-based suite under tests/ (python, cli, docs, reliability).

Puts tests/support on sys.path, so the suites import the independent reference
(`idmatte_reference`: FORMAT.md's hashes, a raw-channel decoder and EXR writers, never through
idmatte) by name.
"""

import sys
from pathlib import Path

SUPPORT = str(Path(__file__).resolve().parent / "support")
if SUPPORT not in sys.path:
    sys.path.insert(0, SUPPORT)
