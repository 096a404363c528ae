# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Where the Python-based suites find the real-world sample files: tests/data in the repository
(so a clone alone tests itself), or $IDMATTE_FIXTURES when set. A missing fixture folder is a
failure, never a skip: `psyop()` raises.
"""

import os
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
FIXTURES = Path(os.environ.get("IDMATTE_FIXTURES") or REPO / "tests" / "data")
PSYOP = FIXTURES / "psyop"


def psyop(name=None):
    """The psyop fixture folder (or one file in it); FileNotFoundError when it is missing."""
    if not PSYOP.is_dir():
        raise FileNotFoundError(f"fixtures not found at {PSYOP} (tests/data in the repository, "
                                f"or set IDMATTE_FIXTURES)")
    if name is None:
        return PSYOP
    path = PSYOP / name
    if not path.exists():
        raise FileNotFoundError(f"fixture {path} is missing")
    return path
