#include "geometric_dissection.h"

#include <amd.h>

#include <algorithm>
#include <limits>
#include <string>
#include <utility>

#include "polychrome/error.h"

namespace polychrome::numerics {
namespace {

constexpr const char* kWhere = "numerics/geometric_dissection";

/// The recursion's state. Every pending part is a contiguous range of `order`; a cut rearranges
/// its range into [A | B | S] and pushes A and B.
class Dissection {
 public:
  Dissection(const std::vector<Eigen::Vector3d>& p, const std::vector<int>& off, const std::vector<int>& adj,
             const GeometricDissectionOptions& o)
      : p_(p), off_(off), adj_(adj), leaf_size_(std::max(o.leaf_size, 1)), best_axis_(o.best_axis) {
    const int n = static_cast<int>(p.size());
    order_.resize(n);
    for (int v = 0; v < n; ++v) order_[v] = v;
    stamp_.assign(n, 0);
    side_.assign(n, 0);
    local_.assign(n, 0);
  }

  std::vector<int> run() {
    std::vector<std::pair<int, int>> stack = {{0, static_cast<int>(order_.size())}};
    while (!stack.empty()) {
      const auto [lo, hi] = stack.back();
      stack.pop_back();
      if (hi - lo <= leaf_size_) {
        order_leaf(lo, hi);
        continue;
      }
      int a = 0, b = 0;
      cut(lo, hi, &a, &b);
      if (a > lo) stack.push_back({lo, a});
      if (b > a) stack.push_back({a, b});
    }
    return std::move(order_);
  }

 private:
  /// Marks the part's vertices (a new stamp): neighbours outside it are not looked at.
  int mark(int lo, int hi) {
    const int s = ++parts_;
    for (int k = lo; k < hi; ++k) stamp_[order_[k]] = s;
    return s;
  }

  /// The two halves of the part at the median along `axis` (side_ 0 / 1), and the number of
  /// vertices of each half with a neighbour in the other.
  void halve(int lo, int hi, int axis, int s, int* boundary0, int* boundary1) {
    const int m = hi - lo;
    keys_.resize(m);
    for (int k = 0; k < m; ++k) keys_[k] = {p_[order_[lo + k]][axis], order_[lo + k]};
    std::nth_element(keys_.begin(), keys_.begin() + m / 2, keys_.end());
    for (int k = 0; k < m; ++k) side_[keys_[k].second] = k < m / 2 ? 0 : 1;
    int c[2] = {0, 0};
    for (int k = lo; k < hi; ++k) {
      const int v = order_[k];
      for (int r = off_[v]; r < off_[v + 1]; ++r) {
        const int u = adj_[r];
        if (stamp_[u] == s && side_[u] != side_[v]) {
          ++c[int(side_[v])];
          break;
        }
      }
    }
    *boundary0 = c[0], *boundary1 = c[1];
  }

  void cut(int lo, int hi, int* a_end, int* b_end) {
    const int s = mark(lo, hi);
    int axes[3] = {0, 1, 2}, naxes = 3;
    if (!best_axis_) {
      Eigen::Vector3d mn = p_[order_[lo]], mx = mn;
      for (int k = lo; k < hi; ++k) mn = mn.cwiseMin(p_[order_[k]]), mx = mx.cwiseMax(p_[order_[k]]);
      (mx - mn).maxCoeff(&axes[0]);
      naxes = 1;
    }
    int best = -1, best_b0 = 0, best_b1 = 0, last = -1;
    for (int i = 0; i < naxes; ++i) {
      int b0 = 0, b1 = 0;
      halve(lo, hi, axes[i], s, &b0, &b1);
      last = axes[i];
      if (best < 0 || std::min(b0, b1) < std::min(best_b0, best_b1)) best = axes[i], best_b0 = b0, best_b1 = b1;
    }
    if (last != best) halve(lo, hi, best, s, &best_b0, &best_b1);
    // The separator: the boundary vertices of the side with fewer of them.
    const char sep_side = best_b0 <= best_b1 ? 0 : 1;
    sep_.clear();
    for (int k = lo; k < hi; ++k) {
      const int v = order_[k];
      if (side_[v] != sep_side) continue;
      for (int r = off_[v]; r < off_[v + 1]; ++r) {
        const int u = adj_[r];
        if (stamp_[u] == s && side_[u] != sep_side) {
          sep_.push_back(v);
          break;
        }
      }
    }
    for (int v : sep_) side_[v] = 2;
    // [A | B | S], each in its previous relative order.
    scratch_.clear();
    for (char t = 0; t < 3; ++t) {
      for (int k = lo; k < hi; ++k)
        if (side_[order_[k]] == t) scratch_.push_back(order_[k]);
      if (t == 0) *a_end = lo + static_cast<int>(scratch_.size());
      if (t == 1) *b_end = lo + static_cast<int>(scratch_.size());
    }
    std::copy(scratch_.begin(), scratch_.end(), order_.begin() + lo);
  }

  /// A part small enough: minimum degree on its own subgraph.
  void order_leaf(int lo, int hi) {
    const int m = hi - lo;
    if (m <= 2) return;
    const int s = mark(lo, hi);
    for (int k = lo; k < hi; ++k) local_[order_[k]] = k - lo;
    lp_.assign(m + 1, 0);
    li_.clear();
    for (int k = 0; k < m; ++k) {
      const int v = order_[lo + k];
      for (int r = off_[v]; r < off_[v + 1]; ++r)
        if (stamp_[adj_[r]] == s) li_.push_back(local_[adj_[r]]);
      lp_[k + 1] = static_cast<int>(li_.size());
    }
    lperm_.resize(m);
    if (li_.empty() || amd_order(m, lp_.data(), li_.data(), lperm_.data(), nullptr, nullptr) < AMD_OK) return;
    scratch_.resize(m);
    for (int k = 0; k < m; ++k) scratch_[k] = order_[lo + lperm_[k]];
    std::copy(scratch_.begin(), scratch_.end(), order_.begin() + lo);
  }

  const std::vector<Eigen::Vector3d>& p_;
  const std::vector<int>& off_;
  const std::vector<int>& adj_;
  const int leaf_size_;
  const bool best_axis_;
  std::vector<int> order_, stamp_, local_, sep_, scratch_, lp_, li_, lperm_;
  std::vector<char> side_;
  std::vector<std::pair<double, int>> keys_;
  int parts_ = 0;
};

}  // namespace

std::vector<int> geometric_nested_dissection(const std::vector<Eigen::Vector3d>& positions,
                                             const std::vector<int>& ring_offset, const std::vector<int>& ring_vertex,
                                             const GeometricDissectionOptions& options) {
  const size_t n = positions.size();
  if (n > size_t(std::numeric_limits<int>::max()) - 1)
    throw InputError(kWhere, "positions", std::to_string(n) + " vertices: more than 32-bit indices hold");
  if (ring_offset.size() != n + 1 || ring_offset.front() != 0 || size_t(ring_offset.back()) != ring_vertex.size())
    throw InputError(kWhere, "ring_offset", "does not describe " + std::to_string(n) + " vertices' one-rings");
  for (int u : ring_vertex)
    if (u < 0 || size_t(u) >= n) throw InputError(kWhere, "ring_vertex", "a neighbour outside 0.." + std::to_string(n - 1));
  if (n == 0) return {};
  return Dissection(positions, ring_offset, ring_vertex, options).run();
}

}  // namespace polychrome::numerics
