// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The matte kernels' id set (src/lib/kernels/id_set_pvt.h) answers as std::binary_search over
// the sorted ids, for sets of every size around its switch from compares to a hash table, with
// and without the null id, for ids in and out of the set, including colliding and sequential
// ids.
#include "../../src/lib/kernels/id_set_pvt.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

using idmatte::pvt::IdSet;

namespace {

void expect_same_answers(std::vector<uint32_t> ids, const std::vector<uint32_t>& probes)
{
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    const IdSet set(ids);
    for (uint32_t p : probes)
        ASSERT_EQ(set.contains(p), std::binary_search(ids.begin(), ids.end(), p))
            << "set of " << ids.size() << " ids, probe " << p;
}

}  // namespace

TEST(IdSet, EverySizeAgainstBinarySearch)
{
    std::mt19937 rng(11);
    for (size_t n : { 0, 1, 2, 3, 7, 8, 9, 15, 16, 17, 100, 1000, 5000 }) {
        for (bool with_zero : { false, true }) {
            std::vector<uint32_t> ids;
            for (size_t i = 0; i < n; ++i)
                ids.push_back(rng());
            if (with_zero)
                ids.push_back(0);
            std::vector<uint32_t> probes = ids;  // every member
            for (int i = 0; i < 2000; ++i)
                probes.push_back(rng());  // almost surely not members
            probes.push_back(0);
            probes.push_back(0xffffffffu);
            expect_same_answers(ids, probes);
        }
    }
}

TEST(IdSet, SequentialAndCollidingIds)
{
    // Sequential raw ids, and ids that share their hash slot (multiples of the table size
    // apart after the multiply): probing must walk past the collisions and stop at a gap.
    std::vector<uint32_t> seq, probes;
    for (uint32_t i = 1; i <= 300; ++i)
        seq.push_back(i);
    for (uint32_t i = 0; i <= 700; ++i)
        probes.push_back(i);
    expect_same_answers(seq, probes);
    std::vector<uint32_t> strided;
    for (uint32_t i = 1; i <= 64; ++i)
        strided.push_back(i << 26);
    for (uint32_t i = 0; i <= 200; ++i)
        probes.push_back(i << 25);
    expect_same_answers(strided, probes);
}

TEST(IdSet, EmptySetMatchesNothingNotEvenNull)
{
    const IdSet set(std::vector<uint32_t> {});
    EXPECT_FALSE(set.contains(0));
    EXPECT_FALSE(set.contains(1));
}
