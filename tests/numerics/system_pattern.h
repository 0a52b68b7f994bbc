// The propagation system's sparsity pattern for the ordering tests (tests/numerics).
#pragma once

#include <vector>

#include "polychrome/topology.h"

namespace polychrome::numerics::test_pattern {

struct System {
  int n = 0;
  std::vector<int> col_start, col_rows;
};

/// The propagation system's pattern: column j holds its neighbours i < j and j.
inline System pattern(const Topology& topo) {
  System s;
  s.n = static_cast<int>(topo.ring_offset.size() - 1);
  for (int j = 0; j < s.n; ++j) {
    s.col_start.push_back(static_cast<int>(s.col_rows.size()));
    for (int r = topo.ring_offset[j]; r < topo.ring_offset[j + 1] && topo.ring_vertex[r] < j; ++r)
      s.col_rows.push_back(topo.ring_vertex[r]);
    s.col_rows.push_back(j);
  }
  s.col_start.push_back(static_cast<int>(s.col_rows.size()));
  return s;
}

/// The values of w's weighted Laplacian + shift·I (SPD for w > 0, shift > 0) in s's pattern, w one
/// per edge of topo.
inline std::vector<double> shifted_laplacian_values(const Topology& topo, const System& s,
                                                    const std::vector<double>& w, double shift) {
  std::vector<double> values(s.col_rows.size(), 0.0), diag(s.n, shift);
  for (size_t e = 0; e < topo.edges.size(); ++e) diag[topo.edges[e][0]] += w[e], diag[topo.edges[e][1]] += w[e];
  for (int j = 0; j < s.n; ++j)
    for (int p = s.col_start[j]; p < s.col_start[j + 1]; ++p)
      values[p] = s.col_rows[p] == j ? diag[j] : -w[topo.find_edge(s.col_rows[p], j)];
  return values;
}

}  // namespace polychrome::numerics::test_pattern
