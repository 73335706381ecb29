// Transparent huge pages for large buffers that are about to be written for the first time.
#pragma once

#include <cstddef>
#include <cstdint>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace quell::detail {

inline constexpr std::uintptr_t kHugePageBytes = std::uintptr_t{2} << 20;

/// The whole huge pages inside [begin, begin + bytes): [first, last), empty if none.
struct AddressRange {
  std::uintptr_t first = 0, last = 0;
};
inline AddressRange whole_huge_pages(std::uintptr_t begin, std::size_t bytes) {
  const std::uintptr_t first = (begin + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  const std::uintptr_t last = (begin + bytes) & ~(kHugePageBytes - 1);
  return last > first ? AddressRange{first, last} : AddressRange{};
}

/// Asks the kernel to back the whole 2 MB pages inside [data, data + bytes) with huge pages
/// (MADV_HUGEPAGE; honoured when transparent huge pages are in "madvise" or "always" mode).
/// Why: a first touch costs one page fault per 4 kB page, and on small VMs a fault costs
/// 10-30 us: the 4.8 MB sampled basis of 10^5 samples took ~1200 faults, over 15 ms. Advice
/// only, never changes the data; a no-op for buffers without a whole huge page or off Linux.
inline void advise_huge_pages(void* data, std::size_t bytes) {
  const AddressRange r = whole_huge_pages(reinterpret_cast<std::uintptr_t>(data), bytes);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (r.last > r.first) madvise(reinterpret_cast<void*>(r.first), r.last - r.first, MADV_HUGEPAGE);
#else
  (void)r;
#endif
}

}  // namespace quell::detail
