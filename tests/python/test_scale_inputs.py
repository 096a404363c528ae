# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The production-scale inputs (issue 22) that the tests and bench/ make for themselves:
idmatte_reference's vectorised MurmurHash3 equals its scalar one (FORMAT.md's algorithm), the
city manifest is valid JSON with the right ids, and bench/inputs.py's discs are named from it
with pixels that do not depend on the manifest's size. Nothing here calls idmatte."""

import json
import sys
from pathlib import Path

import numpy as np

import idmatte_reference as ref

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
import inputs  # noqa: E402


def test_vectorised_murmur3_equals_the_scalar_one():
    words = [b"hello", b"cube", b"bunny", b"abc", b"ab", b"a", b"abcd", b"abcdefg"]
    for w in words:
        row = np.frombuffer(w, np.uint8).reshape(1, -1)
        assert int(ref.murmur3_32_fixed(row)[0]) == ref.murmur3_32(w), w
    names = [ref.city_name(i) for i in range(0, 250_000, 997)]
    rows = np.frombuffer("".join(names).encode(), np.uint8).reshape(len(names), -1)
    got = ref.fix_exponent_array(ref.murmur3_32_fixed(rows))
    assert [int(v) for v in got] == [ref.hash_name(n) for n in names]


def test_city_manifest_is_json_with_the_names_ids():
    text = ref.city_manifest_json(5000, extra=["obj_0001", "/x"])
    m = json.loads(text)
    assert len(m) == 5002
    for i in (0, 1, 999, 1000, 4999):
        assert m[ref.city_name(i)] == ref.id_hex(ref.city_name(i))
    assert m["/x"] == ref.id_hex("/x")
    assert json.loads(ref.city_manifest_json(0)) == {}


def test_discs_are_city_names_in_the_manifest_and_pixels_ignore_its_size(tmp_path):
    names = inputs.disc_names(1536, city=1536)
    assert len(set(names)) == 1536 and names[3] == "/city/block_0003/prop_000/geo"
    big = json.loads(inputs.manifest_text(1536, 250_000))
    assert len(big) == 250_000 and all(n in big for n in names)
    assert set(json.loads(inputs.manifest_text(1536, 1536))) == set(names)
    a = inputs.frame_ranks(192, 108, 1536, 0, 108, names)
    b = inputs.frame_ranks(192, 108, 1536, 0, 108, inputs.disc_names(1536, city=250_000))
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert set(np.unique(a[0])) - {0} <= {ref.hash_name(n) for n in names}
