#include "cholmod_memory.h"

#include <cstring>

#include "huge_pages.h"

namespace polychrome::detail {

bool allocate_supernodal_factor(cholmod_factor* factor, cholmod_common& cc) {
  cholmod_change_factor(CHOLMOD_REAL, /*to_ll*/ true, /*to_super*/ true, /*to_packed*/ true, /*to_monotonic*/ true,
                        factor, &cc);
  if (cc.status < CHOLMOD_OK) return false;
  if (factor->x && factor->xsize > 0) {
    const size_t bytes = factor->xsize * sizeof(double);
    advise_huge_pages(factor->x, bytes);
    std::memset(factor->x, 0, bytes);
  }
  return true;
}

}  // namespace polychrome::detail
