#include "polychrome/allocator.h"

#include <malloc.h>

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
