#pragma once
/// \file
/// Transparent huge pages for large buffers written for the first time (docs/performance.md
/// "Session 14"): on the 2-core VM a 4 KB page's first touch costs ~4 us in the kernel, and the
/// 1-hour drive's record and estimate vectors (~35 MB) were written into ~9 000 fresh pages.

#include <cstddef>
#include <vector>

namespace tagnav::core {

/// Buffers below this many bytes are left alone (they hold at most one aligned 2 MB page).
inline constexpr std::size_t kHugePageAdviceMinBytes = std::size_t{4} << 20;

/// Asks the kernel to back the 2 MB-aligned part of [data, data + bytes) with transparent
/// huge pages when it is first touched (Linux madvise(MADV_HUGEPAGE), honoured where THP is
/// "always" or "madvise"); elsewhere, or for fewer than kHugePageAdviceMinBytes, nothing.
/// Only advice: the contents and the memory's owner are unchanged.
void advise_huge_pages(const void* data, std::size_t bytes) noexcept;

/// The same for a vector's reserved storage (call after reserve(), before filling it).
template <class T>
void advise_huge_pages(const std::vector<T>& storage) noexcept {
  advise_huge_pages(storage.data(), storage.capacity() * sizeof(T));
}

}  // namespace tagnav::core
