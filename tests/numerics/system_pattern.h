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

}  // namespace polychrome::numerics::test_pattern
