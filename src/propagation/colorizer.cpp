// polychrome — the colorization session (Sections 3 and 4 of the paper).
//
// Preprocessing: normals → curvature (+ derivatives for Full) → spin descriptors (Sec. 3.1) →
// diffusion distances → similarity s (Eq. 2) → [Full: valleys → feature-line field → penalties
// P (Eq. 7) → ŝ = s (1 − P) (Eq. 8)] → weights → the propagation system (analyzed once).
// Each solve propagates one indicator per label (label_propagation.h) and mixes the colors.
#include "polychrome/propagation/colorizer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <istream>
#include <ostream>
#include <string>

#include "polychrome/descriptors/diffusion_distance.h"
#include "polychrome/descriptors/edge_similarity.h"
#include "polychrome/error.h"
#include "polychrome/geometry/cotan_laplacian.h"
#include "polychrome/geometry/curvature.h"
#include "polychrome/geometry/edge_lengths.h"
#include "polychrome/geometry/normals.h"
#include "polychrome/field/feature_line_field.h"
#include "polychrome/field/penalties.h"

namespace polychrome {

namespace {

constexpr const char* kWhere = "propagation/colorizer";

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

struct Colorizer::Impl {
  Mesh mesh;
  Topology topo;
  std::unique_ptr<SurfaceLocator> locator;
  ColorizerOptions options;
  PreprocessTimings timings;

  std::vector<Vec3> normals;
  Curvature curvature;
  std::vector<double> H;
  double median_edge = 0, min_edge = 0;
  std::vector<double> similarity;      // s (Eq. 2)
  std::vector<double> geometric;       // optional geometric weight factor (#E)
  bool full_ready = false;             // valleys, field and penalties computed
  std::vector<char> detected_valleys;  // #T, from curvature
  std::vector<int> feature_triangles;  // hand-drawn (Fig. 9), sorted unique
  std::vector<char> valleys;           // #T detected | hand-drawn
  std::vector<Vec3> field;             // #V F(v)
  std::vector<double> penalty;         // #E P (Eq. 7); zeros until Full is computed
  PropagationWeights basic_weights, full_weights;
  std::unique_ptr<FeatureLineFieldSolver> field_solver;  // keeps its analysis for new feature lines
  std::unique_ptr<LabelPropagator> propagator;
  Method active = Method::Basic;  // whose weights the propagator holds
  LabelProbabilities last;

  void progress(const char* stage, double f) const {
    if (options.progress) options.progress(stage, f);
  }

  WeightOptions weight_options() const {
    WeightOptions w = options.weight_options;
    w.mode = options.weights;
    return w;
  }

  void compute_geometric() {
    geometric.clear();
    switch (options.weight_options.geometric) {
      case GeometricWeight::None:
        break;
      case GeometricWeight::Cotan: {
        CotanOptions co;
        co.clamp_negative = true;
        geometric = cotan_weights(mesh, topo, co);
        break;
      }
      case GeometricWeight::InverseLength: {
        geometric = edge_lengths(mesh, topo);
        for (double& l : geometric) l = l > 0 ? 1.0 / l : 0.0;
        break;
      }
    }
  }

  /// Eq. 8 similarities and the weights of the full method.
  void compute_full_weights() {
    std::vector<double> shat(similarity.size());
    for (size_t e = 0; e < shat.size(); ++e) shat[e] = similarity[e] * (1.0 - penalty[e]);
    full_weights = propagation_weights(topo, shat, weight_options(),
                                       options.scale_from_unpenalized ? similarity : std::vector<double>{}, geometric);
  }

  /// valleys = detected | feature triangles, then the field, the penalties and the weights.
  void compute_field_and_penalties() {
    valleys = detected_valleys;
    valleys.resize(mesh.num_triangles(), 0);
    for (int t : feature_triangles) valleys[t] = 1;
    auto t0 = std::chrono::steady_clock::now();
    progress("field", 0);
    if (!field_solver) field_solver = std::make_unique<FeatureLineFieldSolver>(mesh, topo, options.field);
    field = field_solver->solve(valleys).field;
    // ε = half the shortest edge (Sec. 4.3); without any edge of positive length, no penalty.
    if (min_edge > 0) penalty = edge_penalties(mesh, topo, field, 0.5 * min_edge);
    else penalty.assign(topo.edges.size(), 0.0);
    progress("field", 1);
    timings.field = seconds_since(t0);
  }

  /// Curvature derivatives, valleys, field, penalties: everything Sec. 4 adds.
  void compute_full() {
    auto t0 = std::chrono::steady_clock::now();
    if (curvature.dcurv.size() != mesh.positions.size()) {
      progress("curvature", 0);
      curvature_derivatives(mesh, topo, curvature);
      timings.curvature += seconds_since(t0);
    }
    t0 = std::chrono::steady_clock::now();
    progress("valleys", 0);
    detected_valleys = median_edge > 0 ? polychrome::valley_triangles(mesh, topo, curvature, median_edge, options.valleys)
                                       : std::vector<char>(mesh.num_triangles(), 0);
    progress("valleys", 1);
    timings.valleys = seconds_since(t0);
    compute_field_and_penalties();
    t0 = std::chrono::steady_clock::now();
    compute_full_weights();
    timings.weights += seconds_since(t0);
    full_ready = true;
  }

  const PropagationWeights& weights_for(Method m) const { return m == Method::Full ? full_weights : basic_weights; }

  void activate(Method m) {
    if (propagator && active == m) return;
    if (!propagator) propagator = std::make_unique<LabelPropagator>(topo, mesh.num_vertices(), weights_for(m), options.solver);
    else propagator->set_weights(weights_for(m));
    active = m;
  }

  void preprocess() {
    const auto start = std::chrono::steady_clock::now();
    const int nv = mesh.num_vertices();
    const bool full = options.method == Method::Full;
    // Curvature.
    auto t0 = std::chrono::steady_clock::now();
    progress("curvature", 0);
    normals = vertex_normals(mesh, topo);
    CurvatureOptions co;
    co.derivatives = full;
    curvature = principal_curvatures(mesh, topo, normals, co);
    H = polychrome::mean_curvature(curvature);
    median_edge = median_edge_length(mesh, topo);
    min_edge = min_edge_length(mesh, topo);
    progress("curvature", 1);
    timings.curvature = seconds_since(t0);
    // Descriptors (Sec. 3.1).
    t0 = std::chrono::steady_clock::now();
    progress("descriptors", 0);
    std::vector<SpinImage> spin;
    if (median_edge > 0) spin = spin_descriptors(mesh.positions, normals, H, median_edge, options.spin);
    else spin.assign(nv, SpinImage{});  // no edge of positive length: every descriptor alike
    progress("descriptors", 1);
    timings.descriptors = seconds_since(t0);
    // Diffusion distances and similarities (Eq. 1, 2).
    t0 = std::chrono::steady_clock::now();
    progress("distances", 0);
    {
      std::vector<DiffusionPyramid> pyr = diffusion_pyramids(spin);
      spin.clear();
      spin.shrink_to_fit();
      similarity = edge_similarity(edge_diffusion_distances(topo, pyr));
    }
    progress("distances", 1);
    timings.distances = seconds_since(t0);
    // Weights (both methods keep theirs).
    t0 = std::chrono::steady_clock::now();
    compute_geometric();
    basic_weights = propagation_weights(topo, similarity, weight_options(), {}, geometric);
    penalty.assign(topo.edges.size(), 0.0);
    field.assign(nv, Vec3::Zero());
    valleys.assign(mesh.num_triangles(), 0);
    timings.weights = seconds_since(t0);
    if (full) compute_full();
    t0 = std::chrono::steady_clock::now();
    progress("weights", 0);
    activate(options.method);  // the symbolic analysis of the system
    progress("weights", 1);
    timings.weights += seconds_since(t0);
    timings.total = seconds_since(start);
  }

  Coloring coloring(const Constraints& c, const LabelProbabilities& lp) const {
    const int nv = mesh.num_vertices(), K = lp.num_labels;
    Coloring out;
    out.vertex_colors.resize(nv);
    out.vertex_labels.assign(nv, -1);
    out.uncolored_vertices = lp.uncolored;
    for (int v = 0; v < nv; ++v) {
      if (!lp.colored[v]) {
        out.vertex_colors[v] = mesh.colors && static_cast<int>(mesh.colors->size()) == nv ? (*mesh.colors)[v]
                                                                                         : Vec3::Constant(128.0 / 255.0);
        continue;
      }
      // Colors mix the labels' colors with the propagated probabilities: the same as solving
      // Y, U, V (or R, G, B) separately, since the operator is linear and Σ_k P_k = 1.
      const double* p = &lp.p[size_t(v) * K];
      Vec3 col = Vec3::Zero();
      int best = -1;
      double best_p = 0;
      for (int k = 0; k < K; ++k) {
        col += p[k] * c.label_rgb[k];
        if (p[k] > best_p) best_p = p[k], best = k;
      }
      out.vertex_colors[v] = col.cwiseMax(0.0).cwiseMin(1.0);
      out.vertex_labels[v] = best;
    }
    // Face labels: per input face, the label with the largest mean probability over its vertices.
    const int nf = mesh.num_faces();
    out.face_labels.assign(nf, -1);
    std::vector<double> mean(K);
    for (int f = 0; f < nf; ++f) {
      std::fill(mean.begin(), mean.end(), 0.0);
      for (int q = mesh.face_offsets[f]; q < mesh.face_offsets[f + 1]; ++q) {
        const double* p = &lp.p[size_t(mesh.face_vertices[q]) * K];
        for (int k = 0; k < K; ++k) mean[k] += p[k];
      }
      double best_p = 0;
      for (int k = 0; k < K; ++k)
        if (mean[k] > best_p) best_p = mean[k], out.face_labels[f] = k;
    }
    return out;
  }
};

Colorizer::Colorizer() : impl_(std::make_unique<Impl>()) {}

Colorizer::Colorizer(const Mesh& mesh, const ColorizerOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.mesh = mesh;
  s.options = options;
  s.topo = build_topology(s.mesh);
  s.locator = std::make_unique<SurfaceLocator>(s.mesh);
  s.preprocess();
}

Colorizer::~Colorizer() = default;
Colorizer::Colorizer(Colorizer&&) noexcept = default;
Colorizer& Colorizer::operator=(Colorizer&&) noexcept = default;

const Mesh& Colorizer::mesh() const { return impl_->mesh; }
const Topology& Colorizer::topology() const { return impl_->topo; }
const SurfaceLocator& Colorizer::locator() const { return *impl_->locator; }
const ColorizerOptions& Colorizer::options() const { return impl_->options; }
const PreprocessTimings& Colorizer::timings() const { return impl_->timings; }
const LabelProbabilities& Colorizer::last_probabilities() const { return impl_->last; }

void Colorizer::set_method(Method m) {
  Impl& s = *impl_;
  if (m == Method::Full && !s.full_ready) s.compute_full();
  s.options.method = m;
  s.activate(m);
}

void Colorizer::set_feature_triangles(const std::vector<int>& triangles) {
  Impl& s = *impl_;
  std::vector<int> t = triangles;
  for (int x : t)
    if (x < 0 || x >= s.mesh.num_triangles())
      throw InputError(kWhere, "feature triangle " + std::to_string(x),
                       "out of range (" + std::to_string(s.mesh.num_triangles()) + " triangles)");
  std::sort(t.begin(), t.end());
  t.erase(std::unique(t.begin(), t.end()), t.end());
  if (t == s.feature_triangles) return;
  s.feature_triangles = std::move(t);
  if (!s.full_ready) {  // Basic: remembered; used once the full method is computed
    s.valleys.assign(s.mesh.num_triangles(), 0);
    for (int x : s.feature_triangles) s.valleys[x] = 1;
    return;
  }
  s.compute_field_and_penalties();
  s.compute_full_weights();
  if (s.active == Method::Full && s.propagator) s.propagator->set_weights(s.full_weights);
}

Coloring Colorizer::solve(const Constraints& constraints) {
  Impl& s = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
  const int K = constraints.num_labels();
  if (constraints.vertices.size() != constraints.labels.size() ||
      static_cast<int>(constraints.label_rgb.size()) != K)
    throw InputError(kWhere, "constraints", "vertices, labels and label colors do not match");
  for (const Vec3& c : constraints.label_rgb)
    if (!c.allFinite()) throw InputError(kWhere, "constraints", "non-finite label color");
  s.activate(s.options.method);
  s.last = s.propagator->solve(constraints.vertices, constraints.labels, K);
  Coloring out = s.coloring(constraints, s.last);
  out.solve_seconds = seconds_since(t0);
  return out;
}

Coloring Colorizer::colorize(const Scribbles& scribbles) {
  Impl& s = *impl_;
  validate_scribbles(scribbles, s.mesh);
  Constraints c = scribble_constraints(s.mesh, s.topo, *s.locator, scribbles);
  std::vector<int> ft = feature_line_triangles(s.mesh, s.topo, *s.locator, scribbles);
  std::sort(ft.begin(), ft.end());
  ft.erase(std::unique(ft.begin(), ft.end()), ft.end());
  if (ft != s.feature_triangles) set_feature_triangles(ft);
  return solve(c);
}

const std::vector<double>& Colorizer::mean_curvature() const { return impl_->H; }
const std::vector<double>& Colorizer::similarity() const { return impl_->similarity; }
const std::vector<double>& Colorizer::penalty() const { return impl_->penalty; }
const std::vector<char>& Colorizer::valley_triangles() const { return impl_->valleys; }
const std::vector<Vec3>& Colorizer::field() const { return impl_->field; }

// ---------------------------------------------------------------- preprocessed state

void Colorizer::save_preprocessed(std::ostream&) const {
  throw SolverError(std::string(kWhere) + ": save_preprocessed is not implemented yet");
}

Colorizer Colorizer::load_preprocessed(const Mesh&, std::istream&, const ColorizerOptions&) {
  throw SolverError(std::string(kWhere) + ": load_preprocessed is not implemented yet");
}

}  // namespace polychrome
