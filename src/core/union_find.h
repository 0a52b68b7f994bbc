// polychrome — the root of a disjoint-set forest, with path halving (internal header).
#pragma once

#include <vector>

namespace polychrome {

/// The representative of x in the forest `parent` (parent[r] == r at a root); halves the path.
inline int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace polychrome
