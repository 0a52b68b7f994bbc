// polychrome — the full-resolution band solve (band_refinement.h).
//
// Rings are grown over triangles, one pass over the triangle list per ring, without any
// adjacency structure of the input (at 25M faces a topology costs gigabytes); only the band's
// sub-mesh gets one, inside its own Colorizer. The band's system is a strip: its Cholesky
// factor has little fill, so a simplicial factorization (Eigen, AMD order) is enough.
#include "polychrome/multires/band_refinement.h"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>

#include "polychrome/descriptors/shape_diameter.h"
#include "polychrome/error.h"
#include "polychrome/field/penalties.h"
#include "polychrome/geometry/cotan_laplacian.h"
#include "polychrome/geometry/edge_lengths.h"
#include "polychrome/propagation/colorizer.h"
#include "polychrome/propagation/concavity_weights.h"

namespace polychrome {

namespace {

constexpr uint8_t kFar = 255;

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

/// dist[v] = 0 for seeds; grows rings up to `max_ring` (≤ 254), kFar beyond.
void grow_rings(const Mesh& mesh, std::vector<uint8_t>& dist, int max_ring) {
  for (int r = 1; r <= max_ring; ++r) {
    bool any = false;
    for (const Tri& t : mesh.triangles) {
      if (dist[t[0]] != r - 1 && dist[t[1]] != r - 1 && dist[t[2]] != r - 1) continue;
      for (int k = 0; k < 3; ++k)
        if (dist[t[k]] == kFar) dist[t[k]] = static_cast<uint8_t>(r), any = true;
    }
    if (!any) break;
  }
}

std::vector<uint8_t> seed_distances(const Mesh& mesh, const LabelProbabilities& lp, double margin) {
  const int nv = mesh.num_vertices(), K = lp.num_labels;
  std::vector<int> lead(nv, -1);
  std::vector<uint8_t> dist(nv, kFar);
  for (int v = 0; v < nv; ++v) {
    if (!lp.colored[v] || K == 0) continue;
    const double* p = &lp.p[size_t(v) * K];
    double a = -1, b = -1;
    for (int k = 0; k < K; ++k) {
      if (p[k] > a) b = a, a = p[k], lead[v] = k;
      else if (p[k] > b) b = p[k];
    }
    if (K > 1 && a - b < margin) dist[v] = 0;
  }
  for (const Tri& t : mesh.triangles)
    if (lead[t[0]] != lead[t[1]] || lead[t[1]] != lead[t[2]])
      for (int k = 0; k < 3; ++k)
        if (lead[t[k]] >= 0) dist[t[k]] = 0;
  return dist;
}

int auto_rings(const Mesh& mesh, int proxy_triangles, int rings) {
  if (rings >= 0) return std::min(rings, 200);
  if (proxy_triangles <= 0) throw InputError("multires/band", "rings", "automatic rings need the proxy's triangle count");
  const double ratio = double(mesh.num_triangles()) / proxy_triangles;
  return std::min(200, 2 + static_cast<int>(std::ceil(1.5 * std::sqrt(std::max(1.0, ratio)))));
}

/// The full method's weights (Colorizer: Eq. 8 and propagation_weights) from similarities s and a
/// given field: P (Eq. 6-7), ŝ = s (1 − strength · P^power), the geometric factor of
/// options.weights.geometric (× the concavity factor when on).
PropagationWeights full_weights_with_field(const Mesh& sub, const Topology& topo, const std::vector<double>& s,
                                           const std::vector<Vec3>& field, const ColorizerOptions& options) {
  const double min_edge = min_edge_length(sub, topo);
  const std::vector<double> P =
      min_edge > 0 ? edge_penalties(sub, topo, field, 0.5 * min_edge) : std::vector<double>(topo.edges.size(), 0.0);
  std::vector<double> shat(s.size());
  for (size_t e = 0; e < s.size(); ++e) {
    const double p = options.penalty_power == 1.0 ? P[e] : std::pow(P[e], options.penalty_power);
    shat[e] = s[e] * (1.0 - options.penalty_strength * p);
  }
  std::vector<double> geometric;
  if (options.weights.geometric == GeometricWeight::Cotan) {
    CotanOptions co;
    co.clamp_negative = true;
    geometric = cotan_weights(sub, topo, co);
  } else if (options.weights.geometric == GeometricWeight::InverseLength) {
    geometric = edge_lengths(sub, topo);
    for (double& l : geometric) l = l > 0 ? 1.0 / l : 0.0;
  }
  if (options.concavity.strength > 0) {
    const std::vector<double> f = concavity_factors(sub, topo, options.concavity);
    if (geometric.empty()) geometric.assign(f.size(), 1.0);
    for (size_t e = 0; e < f.size(); ++e) geometric[e] *= f[e];
  }
  // The shape diameter: the sub-mesh's values of the input's (given by the caller, see refine_band).
  if (options.shape_diameter.strength > 0 && options.shape_diameter.given) {
    const std::vector<double> f = shape_diameter_factors(topo, *options.shape_diameter.given, options.shape_diameter);
    if (geometric.empty()) geometric.assign(f.size(), 1.0);
    for (size_t e = 0; e < f.size(); ++e) geometric[e] *= f[e];
  }
  return propagation_weights(topo, shat, options.weights, options.scale_from_unpenalized ? s : std::vector<double>{},
                             geometric);
}

}  // namespace

std::vector<char> border_band(const Mesh& mesh, const LabelProbabilities& transferred, double margin, int rings) {
  std::vector<uint8_t> dist = seed_distances(mesh, transferred, margin);
  grow_rings(mesh, dist, std::min(rings, 200));
  std::vector<char> out(dist.size());
  for (size_t v = 0; v < dist.size(); ++v) out[v] = dist[v] != kFar;
  return out;
}

LabelProbabilities refine_band(const Mesh& mesh, const LabelProbabilities& transferred, const Constraints& constraints,
                               const ColorizerOptions& options, const BandOptions& band, int proxy_triangles,
                               const FieldAt& field_at, BandStats* stats) {
  const int nv = mesh.num_vertices(), K = transferred.num_labels;
  if (static_cast<int>(transferred.colored.size()) != nv || transferred.p.size() != size_t(nv) * K)
    throw InputError("multires/band", "probabilities", "do not match the mesh");
  BandStats st;
  st.rings = auto_rings(mesh, proxy_triangles, band.rings);
  std::vector<uint8_t> dist = seed_distances(mesh, transferred, band.margin);
  grow_rings(mesh, dist, std::min(254, st.rings));
  LabelProbabilities out = transferred;
  std::vector<int> band_vertices;
  for (int v = 0; v < nv; ++v)
    if (dist[v] != kFar) band_vertices.push_back(v);
  dist = {};
  if (band_vertices.empty() || K == 0) {
    if (stats) *stats = st;
    return out;
  }
  // Chunks of at most max_chunk_vertices band vertices, in slabs along the longest axis of the
  // bounding box: each chunk's sub-mesh pipeline is bounded, whatever the band's total size.
  // A chunk's Dirichlet values include the chunks solved before it.
  const size_t max_chunk = size_t(std::max(1000, band.max_chunk_vertices));
  if (band_vertices.size() > max_chunk) {
    Vec3 lo = mesh.positions[band_vertices[0]], hi = lo;
    for (int v : band_vertices) lo = lo.cwiseMin(mesh.positions[v]), hi = hi.cwiseMax(mesh.positions[v]);
    int axis = 0;
    (hi - lo).maxCoeff(&axis);
    std::sort(band_vertices.begin(), band_vertices.end(),
              [&](int a, int b) { return mesh.positions[a][axis] < mesh.positions[b][axis]; });
  }
  std::vector<int> stroke_label(nv, -1);
  for (size_t i = 0; i < constraints.vertices.size(); ++i) stroke_label[constraints.vertices[i]] = constraints.labels[i];
  // One chunk: cd[v] = 0 for the chunk's band vertices, the rings of context around them, kFar beyond.
  auto solve_chunk = [&](const std::vector<uint8_t>& cd) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<int> local(nv, -1), global;
    std::vector<Tri> tris;
    for (const Tri& t : mesh.triangles) {
      if (cd[t[0]] == kFar || cd[t[1]] == kFar || cd[t[2]] == kFar) continue;
      Tri s;
      for (int k = 0; k < 3; ++k) {
        int& l = local[t[k]];
        if (l < 0) l = static_cast<int>(global.size()), global.push_back(t[k]);
        s[k] = l;
      }
      tris.push_back(s);
    }
    const int ns = static_cast<int>(global.size());
    st.context_vertices += ns;
    st.context_triangles += static_cast<int>(tris.size());
    if (ns == 0) return;
    std::vector<Vec3> pos(ns);
    for (int i = 0; i < ns; ++i) pos[i] = mesh.positions[global[i]];
    const Mesh sub = Mesh::from_triangles(std::move(pos), std::move(tris));
    ColorizerOptions so = options;
    so.prefactor = false;
    so.progress = {};
    if (options.shape_diameter.given) {  // the input's shape diameter at the sub-mesh's vertices, the input's mean
      const std::vector<double>& full = *options.shape_diameter.given;
      if (full.size() != size_t(nv)) throw InputError("multires/band", "shape diameter", "not one value per vertex");
      auto mine = std::make_shared<std::vector<double>>(ns);
      for (int i = 0; i < ns; ++i) (*mine)[i] = full[global[i]];
      so.shape_diameter.given = std::move(mine);
      if (!(so.shape_diameter.given_mean > 0)) so.shape_diameter.given_mean = shape_diameter_mean_difference(build_topology(mesh), full);
    }
    const bool given_field = options.method == Method::Full && field_at;
    if (given_field) so.method = Method::Basic;  // s and the geometric factor; the field comes from field_at
    const Colorizer geometry(sub, so);
    const Topology& topo = geometry.topology();
    PropagationWeights given;
    if (given_field) {
      std::vector<Vec3> field(ns);
      for (int i = 0; i < ns; ++i) {
        const Vec3 f = field_at(global[i]);
        const double n = f.norm();
        field[i] = n > 1e-6 ? Vec3(f / n) : Vec3::Zero();
      }
      given = full_weights_with_field(sub, topo, geometry.similarity(), field, so);
    }
    const PropagationWeights& w = given_field ? given : geometry.weights(options.method);
    st.preprocess_seconds += seconds_since(t0);
    const auto t1 = std::chrono::steady_clock::now();
    if (!w.symmetric || w.edge.size() != topo.edges.size()) return;  // Eq. 4 literal: no symmetric system here

    // Unknowns: band vertices (dist ≤ rings) not under a stroke, colored.
    std::vector<int> stroke(ns, -1);
    for (int i = 0; i < ns; ++i) stroke[i] = stroke_label[global[i]];
    std::vector<int> unknown(ns, -1);
    int nu = 0;
    for (int i = 0; i < ns; ++i) {
      const int g = global[i];
      if (cd[g] == 0 && stroke[i] < 0 && transferred.colored[g]) unknown[i] = nu++;
    }
    st.band_vertices += nu;
    auto fixed_value = [&](int i, int k) {
      if (stroke[i] >= 0) return stroke[i] == k ? 1.0 : 0.0;
      return out.p[size_t(global[i]) * K + k];
    };
    double wmax = 0;
    for (double x : w.edge) wmax = std::max(wmax, x);
    // A tiny pull toward the transferred value keeps a band component without any fixed
    // neighbour (a small part entirely inside the band) definite, and changes nothing else.
    const double reg = 1e-9 * (wmax > 0 ? wmax : 1.0);
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(size_t(nu) + 4 * topo.edges.size());
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(nu, K);
    std::vector<double> diag(nu, reg);
    for (int i = 0; i < ns; ++i)
      if (unknown[i] >= 0)
        for (int k = 0; k < K; ++k) rhs(unknown[i], k) = reg * out.p[size_t(global[i]) * K + k];
    for (size_t e = 0; e < topo.edges.size(); ++e) {
      const int a = topo.edges[e][0], b = topo.edges[e][1];
      const double we = w.edge[e];
      const int ua = unknown[a], ub = unknown[b];
      if (ua < 0 && ub < 0) continue;
      if (ua >= 0) diag[ua] += we;
      if (ub >= 0) diag[ub] += we;
      if (ua >= 0 && ub >= 0) {
        trip.emplace_back(ua, ub, -we);
        trip.emplace_back(ub, ua, -we);
      } else if (ua >= 0) {
        for (int k = 0; k < K; ++k) rhs(ua, k) += we * fixed_value(b, k);
      } else {
        for (int k = 0; k < K; ++k) rhs(ub, k) += we * fixed_value(a, k);
      }
    }
    for (int i = 0; i < nu; ++i) trip.emplace_back(i, i, diag[i]);
    Eigen::SparseMatrix<double> A(nu, nu);
    A.setFromTriplets(trip.begin(), trip.end());
    trip = {};
    Eigen::SimplicialLLT<Eigen::SparseMatrix<double>> llt(A);
    if (llt.info() != Eigen::Success) throw SolverError("multires/band: the band system could not be factorized");
    const Eigen::MatrixXd x = llt.solve(rhs);
    if (llt.info() != Eigen::Success) throw SolverError("multires/band: the band system could not be solved");
    for (int i = 0; i < ns; ++i) {
      const int g = global[i];
      if (unknown[i] >= 0) {
        double sum = 0;
        for (int k = 0; k < K; ++k) sum += std::max(0.0, x(unknown[i], k));
        for (int k = 0; k < K; ++k) out.p[size_t(g) * K + k] = sum > 0 ? std::max(0.0, x(unknown[i], k)) / sum : 0.0;
      } else if (stroke[i] >= 0) {
        for (int k = 0; k < K; ++k) out.p[size_t(g) * K + k] = stroke[i] == k ? 1.0 : 0.0;
      }
    }
    st.solve_seconds += seconds_since(t1);
  };
  std::vector<uint8_t> cd(nv, kFar);
  for (size_t first = 0; first < band_vertices.size(); first += max_chunk) {
    const size_t last = std::min(band_vertices.size(), first + max_chunk);
    std::fill(cd.begin(), cd.end(), kFar);
    for (size_t i = first; i < last; ++i) cd[band_vertices[i]] = 0;
    grow_rings(mesh, cd, std::min(254, std::max(1, band.context_rings)));
    solve_chunk(cd);
  }
  if (stats) *stats = st;
  return out;
}

}  // namespace polychrome
