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
        size_t size = 16;
        while (size < ids.size() * 2)
            size *= 2;
        m_mask = uint32_t(size - 1);
        m_shift = 32;
        for (size_t s = size; s > 1; s >>= 1)
            --m_shift;
        m_table.assign(size, 0u);
        for (uint32_t id : ids) {
            if (id == 0)
                continue;
            uint32_t slot = hash(id);
            while (m_table[slot] != 0 && m_table[slot] != id)
                slot = (slot + 1) & m_mask;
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
        uint32_t slot = hash(id);
        for (;;) {
            const uint32_t t = m_table[slot];
            if (t == id)
                return true;
            if (t == 0)
                return false;
            slot = (slot + 1) & m_mask;
        }
    }

private:
    // Fibonacci hashing: the top bits of id * 2^32/phi. Ids are already hashes of names, but
    // raw-id entries and hand-made files may be sequential: the multiply spreads those too.
    uint32_t hash(uint32_t id) const { return (id * 2654435769u) >> m_shift; }

    bool m_linear = false;
    bool m_has_zero = false;
    bool m_small_empty = false;
    int m_count = 0;
    uint32_t m_small[kLinear] = {};
    std::vector<uint32_t> m_table;
    uint32_t m_mask = 0;
    int m_shift = 0;
};

}  // namespace idmatte::pvt
