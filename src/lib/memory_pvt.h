// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The machine's memory, for refusing allocations a header can demand: Linux grants any size
// and kills the process on first touch, so a size past physical memory is refused up front
// (with an Error naming what was asked), never attempted.

#include <cstddef>

#include <unistd.h>

namespace idmatte::pvt {

/// Physical memory in bytes; 0 when the system does not say.
inline size_t physical_memory_bytes()
{
    const long pages = ::sysconf(_SC_PHYS_PAGES), page_size = ::sysconf(_SC_PAGE_SIZE);
    return pages > 0 && page_size > 0 ? size_t(pages) * size_t(page_size) : 0;
}

/// True when `bytes` is known to exceed physical memory.
inline bool exceeds_physical_memory(size_t bytes)
{
    const size_t physical = physical_memory_bytes();
    return physical > 0 && bytes > physical;
}

}  // namespace idmatte::pvt
