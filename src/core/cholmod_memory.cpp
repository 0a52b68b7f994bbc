#include "cholmod_memory.h"

#include <sys/mman.h>

#include <cstdint>
#include <cstring>

namespace polychrome::detail {

bool allocate_supernodal_factor(cholmod_factor* factor, cholmod_common& cc) {
  cholmod_change_factor(CHOLMOD_REAL, /*to_ll*/ true, /*to_super*/ true, /*to_packed*/ true, /*to_monotonic*/ true,
                        factor, &cc);
  if (cc.status < CHOLMOD_OK) return false;
  if (factor->x && factor->xsize > 0) {
    const size_t bytes = factor->xsize * sizeof(double);
#ifdef MADV_HUGEPAGE
    const uintptr_t a = reinterpret_cast<uintptr_t>(factor->x), e = a + bytes, page = 4096;
    const uintptr_t a2 = (a + page - 1) & ~(page - 1);
    if (e > a2) madvise(reinterpret_cast<void*>(a2), (e - a2) & ~(page - 1), MADV_HUGEPAGE);
#endif
    std::memset(factor->x, 0, bytes);
  }
  return true;
}

}  // namespace polychrome::detail
