#include "heap_tuning.hpp"

#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>

namespace quell::cli {
namespace {

constexpr std::size_t kHeapReserve = std::size_t{64} << 20;  // the seed job touches ~10 MB
constexpr std::uintptr_t kHugePage = std::uintptr_t{2} << 20;
void* volatile heap_head = nullptr;  // volatile: the allocation is not optimized out

}  // namespace

void tune_heap_for_short_run() {
  // glibc's defaults mmap blocks >= 128 kB and trim the heap top at free: on the seed job that
  // meant thousands of brk/mmap calls and their page faults.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  // First-touch page faults cost ~12 us per 4 kB page on the VMs we measured (the seed job took
  // ~1,300 of them: 15 ms of system time). Grow the heap once by kHeapReserve and ask for huge
  // pages on it: a 2 MB page is one fault (what glibc.malloc.hugetlb=1 with a large top_pad
  // does, without the environment variable). The madvise must come before anything touches the
  // new range: a 4 kB page already there keeps its 2 MB region out of THP. malloc writes only
  // the chunk headers at both ends. Untouched reserve costs nothing; where THP is off, madvise
  // fails and the heap works as before.
  const auto start = reinterpret_cast<std::uintptr_t>(sbrk(0));
  const std::uintptr_t first = (start + kHugePage - 1) & ~(kHugePage - 1);
  // The heap's unaligned head (up to 2 MB, wherever the kernel put the heap) would take small
  // pages; one block that is never freed nor touched keeps allocations out of it.
  if (first > start) heap_head = std::malloc(first - start);
  void* volatile reserve = std::malloc(kHeapReserve);  // volatile: the pair is not optimized out
  const auto end = reinterpret_cast<std::uintptr_t>(sbrk(0));
  if (end > first) madvise(reinterpret_cast<void*>(first), end - first, MADV_HUGEPAGE);
  std::free(reserve);  // back into the heap's top chunk, not to the kernel (trim threshold)
}

}  // namespace quell::cli
