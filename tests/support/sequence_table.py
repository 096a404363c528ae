# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The shared table of the frame-sequence grammar (tests/data/sequence_grammar.json), read by
the CLI's and Python's grammar tests alike."""

import json
from pathlib import Path

TABLE = json.loads((Path(__file__).resolve().parents[1] / "data" / "sequence_grammar.json")
                   .read_text())


def expected_frames(row):
    """A frame-list row's frames: written out, or [first, last, step] for long ones."""
    if "range" in row:
        first, last, step = row["range"]
        return list(range(first, last + 1, step))
    return row["frames"]
