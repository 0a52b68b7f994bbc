#include "polychrome/allocator.h"

#include <malloc.h>

#include <cstdlib>
#include <new>

#include "huge_pages.h"

namespace polychrome {

void keep_freed_memory() {
#if defined(__GLIBC__)
  // Blocks up to 32 MB (glibc's largest threshold) from the heap instead of fresh mmaps, and a
  // heap that is not trimmed back to the kernel below 1 GiB of free space.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

}  // namespace polychrome

// Replacement global operator new (linked into the programs that call keep_freed_memory(), i.e.
// this object file): a block of at least 2 MiB is marked for transparent huge pages before it
// is first touched. Above 32 MB glibc maps every block fresh, and on this VM each 4 KiB page
// fault of a fresh block costs tens of µs (a 1 GiB vector: 44 s with 4 KiB faults against 8-16 s
// with huge pages on the loaded machine); at 6.4M faces the preprocessing touched ~17 GB that
// way (README, "Speed, measured"). Semantics are the default ones (malloc, free by the default
// operator delete); off under the sanitizers, which replace operator new themselves.
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define POLYCHROME_NO_NEW_REPLACEMENT 1
#endif
#endif
#ifndef POLYCHROME_NO_NEW_REPLACEMENT
namespace {
constexpr std::size_t kHugeBlock = std::size_t(2) << 20;

void* allocate(std::size_t n) {
  for (;;) {
    if (void* p = std::malloc(n ? n : 1)) {
      if (n >= kHugeBlock) polychrome::detail::advise_huge_pages(p, n);
      return p;
    }
    std::new_handler h = std::get_new_handler();
    if (!h) throw std::bad_alloc();
    h();
  }
}
}  // namespace

void* operator new(std::size_t n) { return allocate(n); }
void* operator new[](std::size_t n) { return allocate(n); }
#endif
#endif
