// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The machine's memory, for refusing allocations a header can demand: Linux grants any size
// and kills the process on first touch, so a size past physical memory is refused up front
// (with an Error naming what was asked), never attempted.

#include <cstddef>
#include <cstdint>

#include <sys/mman.h>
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

/// Ask for transparent huge pages on the whole 2 MiB pages inside [p, p + bytes), before they
/// are touched: a fresh large result (a UHD matte is 33 MB, past malloc's mmap threshold, so
/// every one is new memory) then takes a fault per 2 MiB instead of per 4 KiB, a third of the
/// time of writing it. Advice only: nothing changes where it is not taken.
inline void advise_huge_pages(void* p, size_t bytes)
{
    constexpr uintptr_t huge = uintptr_t(2) << 20;
    const uintptr_t begin = (uintptr_t(p) + huge - 1) & ~(huge - 1);
    const uintptr_t end = (uintptr_t(p) + bytes) & ~(huge - 1);
    if (end > begin)
        ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

}  // namespace idmatte::pvt
