#include "metis_ordering.h"

#include <metis.h>

#include <string>

#include "polychrome/error.h"

namespace polychrome::numerics {

static_assert(sizeof(idx_t) == sizeof(int), "METIS built with 32-bit indices (Debian's libmetis-dev)");

MetisOrderingOptions MetisOrderingOptions::fast() {
  MetisOrderingOptions o;
  o.refinement_passes = 1;
  o.random_matching = true;
  o.two_hop_matching = false;
  o.compress = false;
  o.imbalance = 400;
  return o;
}

std::vector<int> metis_ordering(const std::vector<int>& offset, const std::vector<int>& adjacency,
                                const MetisOrderingOptions& options) {
  if (offset.empty()) return {};
  idx_t n = static_cast<idx_t>(offset.size() - 1);
  if (n == 0) return {};
  idx_t opt[METIS_NOPTIONS];
  METIS_SetDefaultOptions(opt);
  opt[METIS_OPTION_NITER] = options.refinement_passes;
  opt[METIS_OPTION_CTYPE] = options.random_matching ? METIS_CTYPE_RM : METIS_CTYPE_SHEM;
  opt[METIS_OPTION_NO2HOP] = options.two_hop_matching ? 0 : 1;
  opt[METIS_OPTION_COMPRESS] = options.compress ? 1 : 0;
  opt[METIS_OPTION_UFACTOR] = options.imbalance;
  std::vector<int> perm(n), iperm(n);
  // METIS does not write the graph (its arrays are not const in the interface).
  const int status = METIS_NodeND(&n, const_cast<idx_t*>(offset.data()), const_cast<idx_t*>(adjacency.data()), nullptr,
                                  opt, perm.data(), iperm.data());
  if (status != METIS_OK)
    throw SolverError("numerics/metis_ordering: METIS_NodeND failed (status " + std::to_string(status) + ")");
  return perm;  // METIS's perm: position → vertex
}

}  // namespace polychrome::numerics
