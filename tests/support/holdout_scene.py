# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The scene the authoring tests split with holdouts (tests/python/test_author.py and
tests/cli/test_cli_author.py): overlapping, transparent, moving and defocused discs in two
groups, fg* and bg*, deep enough that no render truncates. Plain data: no idmatte here."""

import copy

SCENE = {
    "version": 1, "width": 64, "height": 48, "samples": 9, "seed": 3, "depth": 10,
    "objects": [
        {
            "name": ("fg" if i % 2 else "bg") + str(i),
            "material": "m" + str(i % 3),
            "z": (i * 5) % 4,
            "opacity": 1.0 if i % 3 == 0 else 0.35 + 0.08 * i,
            "motion": [i % 4 - 1.5, i % 3],
            "defocus": 1.5 if i == 5 else 0.0,
            "color": [(i % 3) / 2, (i % 5) / 4, (i % 7) / 6],
            "shape": {"type": "disc", "center": [10 + 6 * i, 12 + 3 * i], "radius": 7 + i % 3},
        }
        for i in range(8)
    ],
}

NAMES = [o["name"] for o in SCENE["objects"]]


def with_holdouts(prefix):
    """SCENE with every object whose name starts with `prefix` a holdout."""
    scene = copy.deepcopy(SCENE)
    for o in scene["objects"]:
        o["holdout"] = o["name"].startswith(prefix)
    return scene
