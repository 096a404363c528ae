// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The selected ids as the pixel kernels test them: "is this id selected?" answered without
// branches that depend on the pixel data, so a frame of ranks streams through at memory speed.
//
// - up to kLinear ids: a compare against every one (a few lanes of integer compares; the
//   compiler unrolls the fixed-size loop);
// - more: an open-addressing table (power of two, at most half full, multiplicative hash),
//   where an id is found in about one probe. Empty slots hold 0; whether id 0 itself is
//   selected is kept aside, so a null rank matches only when 0 was asked for.
// Either way the answer equals std::binary_search over the sorted ids (tests/unit/test_matte.cpp
// checks the kernels against a plain reference for sets of every size).

#include <cstddef>
#include <cstdint>
#include <vector>

namespace idmatte::pvt {

// The shape of an open-addressing table of `count` ids: a power of two at most half full, and
// an id's home slot by Fibonacci hashing (the top bits of id * 2^32/phi). Ids are already
// hashes of names, but raw-id entries and hand-made files may be sequential: the multiply
// spreads those too. IdSet and decrypt's id -> slot table share it.
struct IdTableShape {
    explicit IdTableShape(size_t count)
    {
        while (size < count * 2)
            size *= 2;
        mask = uint32_t(size - 1);
        for (size_t s = size; s > 1; s >>= 1)
            --shift;
    }
    uint32_t home(uint32_t id) const { return (id * 2654435769u) >> shift; }
    uint32_t next(uint32_t slot) const { return (slot + 1) & mask; }

    size_t size = 16;
    uint32_t mask = 0;
    int shift = 32;
};

class IdSet {
public:
    static constexpr int kLinear = 8;

    explicit IdSet(const std::vector<uint32_t>& ids)
    {
        for (uint32_t id : ids)
            m_has_zero |= id == 0;
        if (ids.size() <= size_t(kLinear)) {
            m_linear = true;
            m_count = int(ids.size());
            // Unused slots repeat the first id (or 0 when empty, which only matches if 0 is
            // selected, and then 0 was asked for): a compare against them changes nothing.
            const uint32_t fill = ids.empty() ? 0u : ids.front();
            for (int i = 0; i < kLinear; ++i)
                m_small[i] = i < m_count ? ids[size_t(i)] : fill;
            if (ids.empty())
                m_small_empty = true;
            return;
        }
        m_shape = IdTableShape(ids.size());
        m_table.assign(m_shape.size, 0u);
        for (uint32_t id : ids) {
            if (id == 0)
                continue;
            uint32_t slot = m_shape.home(id);
            while (m_table[slot] != 0 && m_table[slot] != id)
                slot = m_shape.next(slot);
            m_table[slot] = id;
        }
    }

    bool linear() const { return m_linear; }

    /// Whether `id` is selected.
    bool contains(uint32_t id) const
    {
        if (m_linear) {
            bool hit = false;
            for (int i = 0; i < kLinear; ++i)
                hit |= m_small[i] == id;
            return hit && !m_small_empty;
        }
        if (id == 0)
            return m_has_zero;
        uint32_t slot = m_shape.home(id);
        for (;;) {
            const uint32_t t = m_table[slot];
            if (t == id)
                return true;
            if (t == 0)
                return false;
            slot = m_shape.next(slot);
        }
    }

private:
    bool m_linear = false;
    bool m_has_zero = false;
    bool m_small_empty = false;
    int m_count = 0;
    uint32_t m_small[kLinear] = {};
    std::vector<uint32_t> m_table;
    IdTableShape m_shape{ 0 };
};

}  // namespace idmatte::pvt
