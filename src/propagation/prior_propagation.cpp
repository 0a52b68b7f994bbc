// polychrome — the random walker with prior models (prior_propagation.h).
#include "polychrome/propagation/prior_propagation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "../numerics/sparse_cholesky.h"
#include "polychrome/error.h"

namespace polychrome {
namespace {

constexpr const char* kWhere = "propagation/prior_propagation";
/// Features beyond this many standard deviations from their mean are clamped onto the grid.
constexpr double kClampSigmas = 5.0;
/// The Gaussian blur is truncated at this many kernel widths.
constexpr double kKernelReach = 4.0;

int bins_for(int dims) { return dims == 1 ? 256 : dims == 2 ? 96 : 32; }

}  // namespace

std::vector<double> label_likelihoods(const std::vector<std::vector<double>>& features,
                                      const std::vector<std::vector<int>>& samples,
                                      const std::vector<double>& bandwidths) {
  if (bandwidths.size() != features.size()) throw InputError(kWhere, "bandwidths", "one per feature");
  for (double h : bandwidths)
    if (!(h > 0 && std::isfinite(h))) throw InputError(kWhere, "bandwidths", "must be > 0 and finite");
  if (features.size() > 3) throw InputError(kWhere, "features", "at most 3, got " + std::to_string(features.size()));
  const int K = static_cast<int>(samples.size());
  const size_t nv = features.empty() ? 0 : features[0].size();
  for (const auto& f : features) {
    if (f.size() != nv) throw InputError(kWhere, "features", "arrays of different lengths");
    for (double x : f)
      if (!std::isfinite(x)) throw InputError(kWhere, "features", "non-finite value");
  }
  for (const auto& s : samples)
    for (int v : s)
      if (v < 0 || size_t(v) >= nv) throw InputError(kWhere, "samples", "vertex " + std::to_string(v) + " out of range");
  // Each feature in kernel units (z / h), clamped; constant features dropped.
  std::vector<std::vector<double>> z;
  std::vector<double> lo, hi;
  for (size_t d = 0; d < features.size(); ++d) {
    const std::vector<double>& f = features[d];
    const double bandwidth = bandwidths[d];
    double mean = 0, var = 0;
    for (double x : f) mean += x;
    mean /= double(std::max<size_t>(nv, 1));
    for (double x : f) var += (x - mean) * (x - mean);
    const double sigma = std::sqrt(var / double(std::max<size_t>(nv, 1)));
    if (!(sigma > 0)) continue;
    const double scale = 1.0 / (sigma * bandwidth), reach = kClampSigmas / bandwidth;
    std::vector<double> g(nv);
    for (size_t v = 0; v < nv; ++v) g[v] = std::clamp((f[v] - mean) * scale, -reach, reach);
    const auto [mn, mx] = std::minmax_element(g.begin(), g.end());
    lo.push_back(*mn), hi.push_back(*mx);
    z.push_back(std::move(g));
  }
  std::vector<double> out(nv * size_t(K), 0.0);
  const int D = static_cast<int>(z.size());
  if (D == 0) {  // nothing tells the labels apart: every label with samples is as likely
    for (size_t v = 0; v < nv; ++v)
      for (int k = 0; k < K; ++k) out[v * K + k] = samples[k].empty() ? 0.0 : 1.0;
    return out;
  }
  const int B = bins_for(D);
  std::array<int, 3> stride{1, 1, 1};
  std::array<double, 3> step{1, 1, 1};
  size_t cells = 1;
  for (int d = 0; d < D; ++d) {
    stride[d] = static_cast<int>(cells);
    cells *= size_t(B);
    step[d] = std::max(hi[d] - lo[d], 1e-12) / (B - 1);
  }
  // Cloud-in-cell weights of a vertex's position on the grid: 2^D corners.
  auto corners = [&](size_t v, std::array<size_t, 8>& cell, std::array<double, 8>& weight) {
    std::array<int, 3> i0{0, 0, 0};
    std::array<double, 3> t{0, 0, 0};
    for (int d = 0; d < D; ++d) {
      const double u = (z[d][v] - lo[d]) / step[d];
      i0[d] = std::clamp(static_cast<int>(std::floor(u)), 0, B - 2);
      t[d] = std::clamp(u - i0[d], 0.0, 1.0);
    }
    for (int c = 0; c < (1 << D); ++c) {
      size_t idx = 0;
      double w = 1;
      for (int d = 0; d < D; ++d) {
        const int bit = (c >> d) & 1;
        idx += size_t(i0[d] + bit) * stride[d];
        w *= bit ? t[d] : 1 - t[d];
      }
      cell[c] = idx, weight[c] = w;
    }
  };
  std::vector<double> grid(cells), tmp(cells);
  std::array<size_t, 8> cell{};
  std::array<double, 8> weight{};
  for (int k = 0; k < K; ++k) {
    if (samples[k].empty()) continue;
    std::fill(grid.begin(), grid.end(), 0.0);
    for (int v : samples[k]) {
      corners(v, cell, weight);
      for (int c = 0; c < (1 << D); ++c) grid[cell[c]] += weight[c];
    }
    // The separable Gaussian (unit width in kernel units) along each axis: peak 1 per sample.
    for (int d = 0; d < D; ++d) {
      const int r = static_cast<int>(std::ceil(kKernelReach / step[d]));
      std::vector<double> kernel(2 * size_t(r) + 1);
      for (int j = -r; j <= r; ++j) kernel[j + r] = std::exp(-0.5 * (j * step[d]) * (j * step[d]));
      std::fill(tmp.begin(), tmp.end(), 0.0);
      for (size_t idx = 0; idx < cells; ++idx) {
        if (grid[idx] == 0) continue;
        const int i = static_cast<int>((idx / stride[d]) % B);
        const size_t base = idx - size_t(i) * stride[d];
        for (int j = std::max(0, i - r); j <= std::min(B - 1, i + r); ++j)
          tmp[base + size_t(j) * stride[d]] += grid[idx] * kernel[j - i + r];
      }
      std::swap(grid, tmp);
    }
    const double inv = 1.0 / double(samples[k].size());
    for (size_t v = 0; v < nv; ++v) {
      corners(v, cell, weight);
      double x = 0;
      for (int c = 0; c < (1 << D); ++c) x += weight[c] * grid[cell[c]];
      out[v * K + k] = std::max(0.0, x * inv);
    }
  }
  return out;
}

LabelProbabilities propagate_with_priors(const Topology& topo, int num_vertices, const std::vector<double>& edge_weight,
                                         const std::vector<int>& vertices, const std::vector<int>& labels,
                                         int num_labels, const std::vector<double>& likelihood, double strength,
                                         const std::vector<int>& ordering) {
  const int n = num_vertices, K = num_labels;
  if (n < 0 || topo.ring_offset.size() != size_t(n) + 1)
    throw InputError(kWhere, "topology", "does not match " + std::to_string(n) + " vertices");
  if (edge_weight.size() != topo.edges.size())
    throw InputError(kWhere, "weights", std::to_string(edge_weight.size()) + " values, expected " +
                                            std::to_string(topo.edges.size()));
  for (double w : edge_weight)
    if (!(std::isfinite(w) && w >= 0)) throw InputError(kWhere, "weights", "must be finite and >= 0");
  if (!(strength >= 0 && std::isfinite(strength))) throw InputError(kWhere, "strength", "must be >= 0 and finite");
  if (K < 0 || likelihood.size() != size_t(n) * size_t(K))
    throw InputError(kWhere, "likelihood", "must hold #V x K values");
  for (double x : likelihood)
    if (!(std::isfinite(x) && x >= 0)) throw InputError(kWhere, "likelihood", "must be finite and >= 0");
  if (vertices.size() != labels.size()) throw InputError(kWhere, "constraints", "vertices and labels differ in count");
  std::vector<int> label_of(n, -1);
  for (size_t q = 0; q < vertices.size(); ++q) {
    if (vertices[q] < 0 || vertices[q] >= n || labels[q] < 0 || labels[q] >= K)
      throw InputError(kWhere, "constraint " + std::to_string(q), "vertex or label out of range");
    if (label_of[vertices[q]] >= 0) throw InputError(kWhere, "constraint " + std::to_string(q), "vertex given twice");
    label_of[vertices[q]] = labels[q];
  }
  LabelProbabilities out;
  out.num_labels = K;
  out.p.assign(size_t(n) * K, 0.0);
  out.colored.assign(n, 1);
  out.changed_rows = n;
  if (n == 0) return out;
  int num_components = 0;
  const std::vector<int> component = connected_components(topo, edge_weight, &num_components);
  std::vector<char> scribbled(num_components, 0);
  for (int v : vertices) scribbled[component[v]] = 1;
  std::vector<char> identity(n, 0);
  std::vector<double> degree(n, 0.0);
  for (size_t e = 0; e < topo.edges.size(); ++e)
    degree[topo.edges[e][0]] += edge_weight[e], degree[topo.edges[e][1]] += edge_weight[e];
  double mean_degree = 0;
  int with_edges = 0;
  for (int v = 0; v < n; ++v) {
    if (!scribbled[component[v]]) identity[v] = 1, out.colored[v] = 0, ++out.uncolored;
    if (label_of[v] >= 0) identity[v] = 1;
    if (degree[v] > 0) mean_degree += degree[v], ++with_edges;
  }
  const double gamma = strength * (with_edges ? mean_degree / with_edges : 0.0);
  // The full-size upper CSC pattern of LabelPropagator (identity rows for constrained and
  // excluded vertices), so that its ordering applies.
  std::vector<int> col_start(n + 1), col_rows;
  std::vector<double> values;
  col_rows.reserve(topo.edges.size() + n);
  values.reserve(topo.edges.size() + n);
  for (int j = 0; j < n; ++j) {
    col_start[j] = static_cast<int>(col_rows.size());
    for (int r = topo.ring_offset[j]; r < topo.ring_offset[j + 1] && topo.ring_vertex[r] < j; ++r) {
      const int i = topo.ring_vertex[r];
      col_rows.push_back(i);
      values.push_back(identity[i] || identity[j] ? 0.0 : -edge_weight[topo.ring_edge[r]]);
    }
    double lambda = 0;
    for (int k = 0; k < K; ++k) lambda += likelihood[size_t(j) * K + k];
    col_rows.push_back(j);
    values.push_back(identity[j] ? 1.0 : degree[j] + gamma * lambda);
  }
  col_start[n] = static_cast<int>(col_rows.size());
  // Right-hand sides (column-major n × K): indicators on the constraints, γ λ_k and the
  // couplings to the constraints on the free rows.
  std::vector<double> B(size_t(n) * K, 0.0), X(size_t(n) * K, 0.0);
  for (int v = 0; v < n; ++v) {
    if (label_of[v] >= 0) {
      B[v + size_t(label_of[v]) * n] = 1.0;
      continue;
    }
    if (identity[v]) continue;
    for (int k = 0; k < K; ++k) B[v + size_t(k) * n] = gamma * likelihood[size_t(v) * K + k];
    for (int r = topo.ring_offset[v]; r < topo.ring_offset[v + 1]; ++r) {
      const int u = topo.ring_vertex[r];
      if (label_of[u] >= 0) B[v + size_t(label_of[u]) * n] += edge_weight[topo.ring_edge[r]];
    }
  }
  numerics::SparseCholesky system(n, col_start, col_rows,
                                  ordering.empty() ? numerics::Ordering::Metis : numerics::Ordering::Given, ordering,
                                  kWhere);
  std::copy(values.begin(), values.end(), system.values());
  system.factorize("the prior propagation matrix");
  if (K > 0) system.solve(B.data(), K, X.data());
  for (int v = 0; v < n; ++v) {
    if (!out.colored[v]) continue;
    for (int k = 0; k < K; ++k) out.p[size_t(v) * K + k] = std::clamp(X[v + size_t(k) * n], 0.0, 1.0);
  }
  return out;
}

}  // namespace polychrome
