// polychrome — internal: METIS's nested dissection (METIS_NodeND) of a graph called directly, with
// settings of our choosing: CHOLMOD's own call takes METIS's defaults, whose refinement and
// matching passes cost ~30 s of CPU at 3.2M vertices (README, "Speed, measured").
#pragma once

#include <vector>

namespace polychrome::numerics {

/// METIS_NodeND's settings (METIS 5.1's defaults for a nested dissection as initialized here).
struct MetisOrderingOptions {
  int refinement_passes = 10;    ///< METIS_OPTION_NITER
  bool random_matching = false;  ///< METIS_OPTION_CTYPE: random matching instead of sorted heavy-edge
  bool two_hop_matching = true;  ///< !METIS_OPTION_NO2HOP
  bool compress = true;          ///< METIS_OPTION_COMPRESS: merge vertices of identical adjacency
  int imbalance = 200;           ///< METIS_OPTION_UFACTOR: a separator's sides may differ by imbalance/1000
  /// The cheaper settings (measured on the 6.4M-face Nefertiti: README, "Speed, measured"): one
  /// refinement pass, random matching, no 2-hop matching, no compression, 40% imbalance.
  static MetisOrderingOptions fast();
};

/// The order (position → vertex) of the graph whose neighbours of v are adjacency[offset[v] ..
/// offset[v+1]) (symmetric, no self loops: a Topology's one-rings), n = offset.size() − 1.
/// Throws SolverError if METIS fails.
std::vector<int> metis_ordering(const std::vector<int>& offset, const std::vector<int>& adjacency,
                                const MetisOrderingOptions& options = {});

}  // namespace polychrome::numerics
