// polychrome — the colorization session (Sections 3 and 4 of the paper).
//
// Preprocessing: normals → curvature (+ derivatives for Full) → spin descriptors (Sec. 3.1) →
// diffusion distances → similarity s (Eq. 2) → [Full: valleys → feature-line field → penalties
// P (Eq. 7) → ŝ = s (1 − P) (Eq. 8)] → weights → the propagation system (analyzed once).
// Each solve propagates one indicator per label (label_propagation.h) and mixes the colors.
#include "polychrome/propagation/colorizer.h"

#include <algorithm>
#include <chrono>
#include <functional>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <istream>
#include <limits>
#include <map>
#include <ostream>
#include <string>
#include <thread>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "polychrome/descriptors/diffusion_distance.h"
#include "polychrome/descriptors/edge_similarity.h"
#include "polychrome/descriptors/shape_diameter.h"
#include "polychrome/cache.h"
#include "polychrome/error.h"
#include "polychrome/geometry/cotan_laplacian.h"
#include "polychrome/geometry/curvature.h"
#include "polychrome/geometry/edge_lengths.h"
#include "polychrome/geometry/normals.h"
#include "polychrome/field/feature_line_field.h"
#include "polychrome/field/penalties.h"
#include "polychrome/propagation/concavity_weights.h"
#include "polychrome/propagation/bottleneck_labels.h"
#include "polychrome/propagation/distance_compensation.h"
#include "polychrome/propagation/border_cost.h"
#include "polychrome/propagation/label_refinement.h"
#include "polychrome/propagation/minima_rule.h"
#include "polychrome/propagation/prior_propagation.h"
#include "polychrome/propagation/valley_gates.h"
#include "../numerics/geometric_dissection.h"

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
  std::vector<double> cut_factors;  // #E part cues in the cut's costs; empty: none (label_refinement.h)
  std::vector<double> cast_sdf;     // #V shape diameter cast by this session or a saved one; empty: none
  uint64_t cast_sdf_key = 0;        // shape_diameter_cast_hash of the options it was cast with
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
  // During preprocessing: the background analysis's propagator (its order serves the field's
  // solver when that is built in the field stage, in a lean state), else null.
  const LabelPropagator* analyzed = nullptr;
  std::unique_ptr<LabelPropagator> propagator;
  Method active = Method::Basic;  // whose weights the propagator holds
  LabelProbabilities last;
  std::map<std::string, int> label_ids;  // a stable id per color, so incremental solves relate labels
  // Valley gates (valley_gates.h): the zones of the current valley set, a propagator with the
  // basic weights for the first solve, the components kept by the last solve, #E penalty factors.
  ValleyZones zones;
  bool zones_ready = false;
  std::unique_ptr<LabelPropagator> first_propagator;
  std::vector<char> kept_components;
  std::vector<double> gate;  // empty: every penalty as Eq. 8

  /// The random walker with prior models (prior_propagation.h) for the constraints, given their
  /// harmonic values (the confident samples' source).
  LabelProbabilities solve_with_prior(const Constraints& c, const LabelProbabilities& harmonic) {
    const PriorOptions& o = options.prior;
    const size_t nv = mesh.num_vertices();
    const int K = c.num_labels();
    const PropagationWeights& w = propagator->weights();
    if (!w.symmetric || w.edge.size() != topo.edges.size())
      throw InputError(kWhere, "options.prior", "needs symmetric (global) weights");
    std::vector<std::vector<double>> features;
    std::vector<double> bandwidths;
    if (o.sdf_weight > 0 || o.curvature_weight > 0) {
      const ShapeDiameterOptions& sd = options.shape_diameter;
      std::vector<double> own;
      const std::vector<double>* sdf = &cast_sdf;
      if (sd.given && sd.given->size() == nv) sdf = sd.given.get();
      else if (cast_sdf.size() != nv) {
        own = polychrome::shape_diameter(mesh, topo, vertex_normals(mesh, topo), sd);
        sdf = &own;
      }
      double floor = std::numeric_limits<double>::infinity();  // the smallest positive SDF stands in for 0
      for (double x : *sdf)
        if (x > 0) floor = std::min(floor, x);
      if (!std::isfinite(floor)) floor = 1;
      if (o.sdf_weight > 0) {
        std::vector<double> f(nv);
        for (size_t v = 0; v < nv; ++v) f[v] = std::log(std::max((*sdf)[v], floor));
        features.push_back(std::move(f)), bandwidths.push_back(o.bandwidth / std::sqrt(o.sdf_weight));
      }
      if (o.curvature_weight > 0 && H.size() == nv) {
        std::vector<double> f(nv);
        for (size_t v = 0; v < nv; ++v) f[v] = std::clamp(H[v] * std::max((*sdf)[v], floor), -4.0, 4.0);
        features.push_back(std::move(f)), bandwidths.push_back(o.bandwidth / std::sqrt(o.curvature_weight));
      }
    }
    std::vector<std::vector<int>> samples(K);
    for (size_t q = 0; q < c.vertices.size(); ++q) samples[c.labels[q]].push_back(c.vertices[q]);
    if (o.confident > 0 && o.confident <= 1 && harmonic.p.size() == nv * size_t(K)) {
      std::vector<char> stroke(nv, 0);
      for (int v : c.vertices) stroke[v] = 1;
      for (size_t v = 0; v < nv; ++v)
        for (int k = 0; k < K; ++k)
          if (!stroke[v] && harmonic.p[v * K + k] >= o.confident) samples[k].push_back(static_cast<int>(v));
    }
    std::vector<double> lambda = label_likelihoods(features, samples, bandwidths);
    if (o.normalize)
      for (size_t v = 0; v < nv; ++v) {
        double mx = 0;
        for (int k = 0; k < K; ++k) mx = std::max(mx, lambda[v * K + k]);
        if (mx > 0)
          for (int k = 0; k < K; ++k) lambda[v * K + k] /= mx;
      }
    if (o.gate > 0 && harmonic.p.size() == nv * size_t(K))
      for (size_t v = 0; v < nv; ++v) {
        double lead = 0;
        for (int k = 0; k < K; ++k) lead = std::max(lead, harmonic.p[v * K + k]);
        const double g = std::pow(std::clamp(2 * (1 - lead), 0.0, 1.0), o.gate);
        for (int k = 0; k < K; ++k) lambda[v * K + k] *= g;
      }
    if (o.leading > 0 && o.leading < K && harmonic.p.size() == nv * size_t(K)) {
      std::vector<int> order(K);
      for (size_t v = 0; v < nv; ++v) {
        for (int k = 0; k < K; ++k) order[k] = k;
        const double* row = &harmonic.p[v * K];
        std::partial_sort(order.begin(), order.begin() + o.leading, order.end(),
                          [&](int a, int b) { return row[a] > row[b]; });
        for (int i = o.leading; i < K; ++i) lambda[v * K + order[i]] = 0;
      }
    }
    const auto t0 = std::chrono::steady_clock::now();
    LabelProbabilities r = propagate_with_priors(topo, static_cast<int>(nv), w.edge, c.vertices, c.labels, K, lambda,
                                                 o.reach > 0 ? 1.0 / (o.reach * o.reach * double(nv)) : o.strength,
                                                 propagator->ordering());
    r.factor_seconds = seconds_since(t0);
    return r;
  }

  void progress(const char* stage, double f) const {
    if (options.progress) options.progress(stage, f);
  }

  /// Above options.lean_above_vertices the normals, the curvature and the field's solver are not
  /// kept once used (colorizer_options.h).
  bool lean() const { return mesh.num_vertices() > options.lean_above_vertices; }

  /// Runs f as a preprocessing stage: reports progress 0 and 1 under `stage` (none when null)
  /// and returns the seconds it took.
  template <class F>
  double timed(const char* stage, F&& f) const {
    const auto t0 = std::chrono::steady_clock::now();
    if (stage) progress(stage, 0);
    f();
    if (stage) progress(stage, 1);
    return seconds_since(t0);
  }

  void compute_geometric() {
    geometric.clear();
    // Above options.lean_above_vertices (1M) the normals and the curvature are not kept once used, nor cached: the part
    // cues recompute what they need of them here (the shape diameter casts along the normals after
    // the descriptors freed them; a cached start has neither).
    const size_t nv = mesh.num_vertices();
    std::vector<Vec3> own_normals;
    Curvature own_curvature;
    auto cue_normals = [&]() -> const std::vector<Vec3>& {
      if (normals.size() == nv) return normals;
      if (own_normals.size() != nv) own_normals = vertex_normals(mesh, topo);
      return own_normals;
    };
    auto cue_curvature = [&]() -> const Curvature& {
      if (curvature.k1.size() == nv && curvature.d1.size() == nv) return curvature;
      if (own_curvature.k1.size() != nv) {
        CurvatureOptions co;
        co.derivatives = false;
        own_curvature = principal_curvatures(mesh, topo, cue_normals(), co);
      }
      return own_curvature;
    };
    switch (options.weights.geometric) {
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
    const ConcavityOptions& cv = options.concavity;
    if (cv.strength > 0) {  // Lai et al.'s concave-crease term, multiplied into the geometric factor
      const std::vector<double> f = concavity_factors(mesh, topo, cv);
      if (geometric.empty()) geometric.assign(f.size(), 1.0);
      for (size_t e = 0; e < f.size(); ++e) geometric[e] *= f[e];
    }
    const ShapeDiameterOptions& sd = options.shape_diameter;
    const RefinementOptions& ro = options.refinement;
    std::vector<double> sdf;  // cast once, for the weights and the cut alike
    if (sd.strength > 0 || (ro.enabled && ro.shape_diameter > 0)) {
      if (sd.given && sd.given->size() == size_t(mesh.num_vertices())) sdf = *sd.given;  // cast by the caller
      else if (sd.given) throw InputError(kWhere, "options.shape_diameter.given", std::to_string(sd.given->size()) + " values for " + std::to_string(mesh.num_vertices()) + " vertices");
      else {  // a loaded state has the values it cast: cast again only for other cast options
        if (cast_sdf.size() != nv || cast_sdf_key != shape_diameter_cast_hash(sd))
          cast_sdf = polychrome::shape_diameter(mesh, topo, cue_normals(), sd), cast_sdf_key = shape_diameter_cast_hash(sd);
        sdf = cast_sdf;
      }
    }
    if (sd.strength > 0) {  // Shapira et al.'s shape diameter: lower weights across fast changes of it
      const std::vector<double> f = shape_diameter_factors(topo, sdf, sd);
      if (geometric.empty()) geometric.assign(f.size(), 1.0);
      for (size_t e = 0; e < f.size(); ++e) geometric[e] *= f[e];
    }
    if (options.minima.strength > 0) {  // the minima rule: weaker edges at negative minima of k_min
      const std::vector<double> f = minima_factors(mesh, topo, cue_curvature(), options.minima);
      if (geometric.empty()) geometric.assign(f.size(), 1.0);
      for (size_t e = 0; e < f.size(); ++e) geometric[e] *= f[e];
    }
    // The part cues in the cut's costs (label_refinement.h).
    cut_factors.clear();
    if (ro.enabled && ro.minima > 0) {
      MinimaOptions mo;
      mo.strength = ro.minima;
      mo.across = 0;  // a border along a groove cuts the edges along it: every edge at a minimum is cheaper
      cut_factors = minima_factors(mesh, topo, cue_curvature(), mo);
    }
    if (ro.enabled && ro.shape_diameter > 0) {
      ShapeDiameterOptions so = sd;
      so.strength = ro.shape_diameter;
      const std::vector<double> f = shape_diameter_factors(topo, sdf, so);
      if (cut_factors.empty()) cut_factors.assign(f.size(), 1.0);
      for (size_t e = 0; e < f.size(); ++e) cut_factors[e] *= f[e];
    }
  }

  /// Eq. 8 similarities and the weights of the full method.
  void compute_full_weights() {
    std::vector<double> shat(similarity.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, shat.size(), 1 << 15), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t e = r.begin(); e < r.end(); ++e) {
        double p = options.penalty_power == 1.0 ? penalty[e] : std::pow(penalty[e], options.penalty_power);
        if (!gate.empty()) p *= gate[e];
        shat[e] = similarity[e] * (1.0 - options.penalty_strength * p);
      }
    });
    full_weights = propagation_weights(topo, shat, options.weights,
                                       options.scale_from_unpenalized ? similarity : std::vector<double>{}, geometric,
                                       similarity);
  }

  /// valleys = detected | feature triangles, then the field, the penalties and the weights.
  void compute_field_and_penalties() {
    zones_ready = false;  // new valleys: new zones, and every penalty as Eq. 8 until the next solve
    kept_components.clear();
    gate.clear();
    valleys = detected_valleys;
    valleys.resize(mesh.num_triangles(), 0);
    for (int t : feature_triangles) valleys[t] = 1;
    timings.field = timed("field", [&] {
      std::vector<int> dropped_order;  // the order of a propagator dropped for the field's factorization
      // No valley triangle: the field is 0 everywhere (what the solver returns when nothing is
      // fixed), and no solver is built for it (above 1M vertices its Laplacian and analysis cost
      // ~5 s of CPU at 6.4M faces, where the detected valleys are empty).
      const bool any_valley = std::find(valleys.begin(), valleys.end(), char(1)) != valleys.end();
      if (!any_valley) {
        field.assign(mesh.num_vertices(), Vec3::Zero());
      } else if (!field_solver) {
        // The propagation system has the pattern of this Laplacian: its fill-reducing order serves both.
        const LabelPropagator* ordered = propagator ? propagator.get() : analyzed;
        std::vector<int> order = ordered ? ordered->ordering() : std::vector<int>{};
        // In a lean state (the solver was dropped after the preprocessing's field): the full
        // method's propagator holds a factor as large as the field's, stale once the field changes
        // (the weights change with it, so the next solve refactorizes anyway). It leaves before the
        // field's solver is rebuilt, so the two factors are never resident together; a new one with
        // the same order (no ordering step) comes back below.
        if (propagator && active == Method::Full && lean()) {
          propagator.reset();
          dropped_order = order;
        }
        field_solver = std::make_unique<FeatureLineFieldSolver>(mesh, topo, options.field, std::move(order));
        progress("field", 0.3);
      }
      // A hand-drawn line after preprocessing: an update of the field's factorization (exact), unless
      // every solve is to refactorize.
      if (any_valley) field = field_solver->solve(valleys, options.solver.incremental).field;
      if (lean()) field_solver.reset();
      if (!dropped_order.empty()) {  // the symbolic analysis only: its numeric memory comes with the next solve
        PropagationOptions po = options.solver;
        po.ordering = FillOrdering::Given;
        po.permutation = std::move(dropped_order);
        propagator = std::make_unique<LabelPropagator>(topo, mesh.num_vertices(), full_weights, po);
      }
      progress("field", 0.8);
      // ε = half the shortest edge (Sec. 4.3); without any edge of positive length, no penalty.
      if (min_edge > 0) penalty = edge_penalties(mesh, topo, field, 0.5 * min_edge);
      else penalty.assign(topo.edges.size(), 0.0);
    });
  }

  /// Curvature derivatives, valleys, field, penalties: everything Sec. 4 adds. before_field runs
  /// between the valleys and the field (preprocess() waits there for the ordering).
  void compute_full(const std::function<void()>& before_field = {}) {
    if (curvature.dcurv.size() != mesh.positions.size())
      timings.curvature += timed("curvature", [&] { curvature_derivatives(mesh, topo, curvature); });
    timings.valleys = timed("valleys", [&] {
      detected_valleys = median_edge > 0 ? polychrome::valley_triangles(mesh, topo, curvature, median_edge, options.valleys,
                                                                       [this](double f) { progress("valleys", f); })
                                         : std::vector<char>(mesh.num_triangles(), 0);
    });
    // In a lean state (above 1M vertices) the curvature (k1, k2, d1, d2 and derivatives: 96 bytes per vertex, 0.3 GiB
    // at 3.2M vertices) has done its work once the valleys are known, and leaves before the
    // field's factorization, the preprocessing's largest step (the cache then stores it empty).
    if (lean()) curvature = {};
    if (before_field) before_field();
    compute_field_and_penalties();
    timings.weights += timed(nullptr, [&] { compute_full_weights(); });
    full_ready = true;
  }

  /// Valley gates: a first solve with the basic weights decides which valley components keep
  /// their penalties; the full weights change (and the propagator refactorizes) only when that
  /// set changes, so strokes that move no border near a valley cost one extra solve.
  void update_valley_gates(const Constraints& c, const std::vector<int>& ids) {
    const ValleyGateOptions& g = options.valley_gates;
    if (!g.enabled || options.method != Method::Full || !full_ready || options.weights.mode == WeightMode::Literal ||
        c.vertices.empty())
      return;
    if (!zones_ready) {
      zones = valley_zones(mesh, topo, valleys);
      zones_ready = true;
    }
    if (zones.num_components == 0) return;
    if (!first_propagator) {
      PropagationOptions po = options.solver;
      if (propagator && !propagator->ordering().empty()) {  // the same pattern: skip the ordering step
        po.ordering = FillOrdering::Given;
        po.permutation = propagator->ordering();
      }
      first_propagator = std::make_unique<LabelPropagator>(topo, mesh.num_vertices(), basic_weights, po);
    }
    const LabelProbabilities first = first_propagator->solve(c.vertices, c.labels, ids);
    const int nv = mesh.num_vertices(), K = first.num_labels;
    std::vector<int> lead(nv, -1);
    std::vector<double> margin(nv, 1.0);
    for (int v = 0; v < nv; ++v) {
      if (!first.colored[v]) continue;
      const double* p = &first.p[size_t(v) * K];
      double a = -1, b = 0;
      for (int k = 0; k < K; ++k) {
        if (p[k] > a) b = std::max(a, 0.0), a = p[k], lead[v] = k;
        else b = std::max(b, p[k]);
      }
      margin[v] = a - b;
    }
    std::vector<char> kept = kept_valley_components(zones, lead, margin, g);
    if (kept == kept_components) return;
    const bool all_kept = std::all_of(kept.begin(), kept.end(), [](char k) { return k != 0; });
    kept_components = std::move(kept);
    if (all_kept && gate.empty()) return;  // Eq. 8 everywhere, as the weights already are
    gate = valley_gate_factors(zones, kept_components, g);
    compute_full_weights();
    if (active == Method::Full && propagator) propagator->set_weights(full_weights);
  }

  const PropagationWeights& weights_for(Method m) const { return m == Method::Full ? full_weights : basic_weights; }

  /// The options of a propagation system analyzed from scratch: options.solver, or from
  /// options.geometric_ordering_vertices on (solver.ordering Metis) a geometric nested dissection order.
  PropagationOptions fresh_solver_options() const {
    PropagationOptions po = options.solver;
    if (po.ordering == FillOrdering::Metis && mesh.num_vertices() >= options.geometric_ordering_vertices) {
      po.ordering = FillOrdering::Suggested;
      po.permutation = numerics::geometric_nested_dissection(mesh.positions, topo.ring_offset, topo.ring_vertex);
    }
    return po;
  }

  void activate(Method m) {
    if (propagator && active == m) return;
    if (!propagator) propagator = std::make_unique<LabelPropagator>(topo, mesh.num_vertices(), weights_for(m), fresh_solver_options());
    else propagator->set_weights(weights_for(m));
    active = m;
  }

  void prefactor(const PrefactorValues& saved = {}) {
    if (!options.prefactor || !propagator) return;
    progress("factorization", 0);
    timings.factor = propagator->prefactor(saved);
    progress("factorization", 1);
  }

  /// What the saved factorization was computed from: the active weights.
  uint64_t weights_hash() const {
    if (!propagator) return 0;
    const std::vector<double>& w = propagator->weights().edge;
    return hash_bytes(w.data(), w.size() * sizeof(double), w.size());
  }

  /// The symbolic analysis of the propagation system (METIS, single-threaded, about a second at
  /// 200K vertices) needs only the mesh's edges: preprocess() runs it in `thread` beside its
  /// stages, then the field's analysis (Sec. 4.2, same pattern, same order) after it.
  struct Analysis {
    std::unique_ptr<LabelPropagator> propagator;
    std::exception_ptr error;
    std::thread thread;
    ~Analysis() {
      if (thread.joinable()) thread.join();
    }
    void wait() {
      if (thread.joinable()) thread.join();
      if (error) std::rethrow_exception(error);
    }
  };

  void start_analysis(Analysis& a, bool full) {
    if (options.weights.mode == WeightMode::Literal || mesh.num_vertices() == 0) return;
    a.thread = std::thread([this, &a, full] {
      try {
        PropagationWeights uniform;
        uniform.edge.assign(topo.edges.size(), 1.0);
        a.propagator = std::make_unique<LabelPropagator>(topo, mesh.num_vertices(), std::move(uniform), fresh_solver_options());
        // Above 1M vertices the field's solver is dropped once the field is solved: it is built in
        // the field stage, and only when valleys fix vertices (none do at 6.4M faces).
        if (full && !lean())
          field_solver = std::make_unique<FeatureLineFieldSolver>(mesh, topo, options.field, a.propagator->ordering());
      } catch (...) {
        a.error = std::current_exception();
      }
    });
  }

  /// Normals, principal curvatures (with derivatives for Full), H, edge statistics.
  void compute_curvature(bool derivatives) {
    normals = vertex_normals(mesh, topo);
    progress("curvature", 0.1);
    CurvatureOptions co;
    co.derivatives = derivatives;
    curvature = principal_curvatures(mesh, topo, normals, co);
    progress("curvature", 0.8);
    H = polychrome::mean_curvature(curvature);
    median_edge = median_edge_length(mesh, topo);
    min_edge = min_edge_length(mesh, topo);
  }

  /// Spin descriptors (Sec. 3.1) → diffusion distances → similarities s (Eq. 1, 2).
  void compute_similarity() {
    // Each descriptor goes straight into its diffusion pyramid (the only use of it): the #V spin
    // images (256 bytes each, 0.8 GB at 3.2M vertices) are never held together.
    std::vector<DiffusionPyramid> pyr;
    timings.descriptors = timed("descriptors", [&] {
      if (median_edge > 0) {
        pyr.resize(mesh.num_vertices());
        for_each_spin_descriptor(
            mesh.positions, normals, H, median_edge, options.spin,
            [&pyr](int v, const SpinImage& s) { pyr[v] = diffusion_pyramid(s); },
            [this](double f) { progress("descriptors", f); });
      } else {  // no edge of positive length: every descriptor alike
        pyr.assign(mesh.num_vertices(), diffusion_pyramid(SpinImage{}));
      }
    });
    timings.distances = timed("distances", [&] {
      std::vector<double> d = edge_diffusion_distances(topo, pyr);
      pyr = {};
      progress("distances", 0.9);
      similarity = edge_similarity(d);
    });
    // The normals served the descriptors only (the valleys use the curvature's frames): above 1M
    // vertices they are not kept (77 MB at 3.2M vertices).
    if (lean()) normals = {};
  }

  void compute_basic_weights() {
    compute_geometric();
    basic_weights = propagation_weights(topo, similarity, options.weights, {}, geometric);
    penalty.assign(topo.edges.size(), 0.0);
    field.assign(mesh.num_vertices(), Vec3::Zero());
    valleys.assign(mesh.num_triangles(), 0);
  }

  void preprocess() {
    const auto start = std::chrono::steady_clock::now();
    const bool full = options.method == Method::Full;
    Analysis analysis;
    start_analysis(analysis, full);
    timings.curvature = timed("curvature", [&] { compute_curvature(full); });
    compute_similarity();
    timings.weights = timed(nullptr, [&] { compute_basic_weights(); });  // both methods keep theirs
    if (full)  // the field is analyzed in that thread (up to 1M vertices), else with its order
      compute_full([&] {
        analysis.wait();
        analyzed = analysis.propagator.get();
      });
    analyzed = nullptr;
    timings.weights += timed("weights", [&] {
      analysis.wait();
      if (analysis.propagator) {
        propagator = std::move(analysis.propagator);
        propagator->set_weights(weights_for(options.method));
        active = options.method;
      }
      activate(options.method);
    });
    prefactor();
    timings.total = seconds_since(start);
  }

  Coloring coloring(const Constraints& c, const LabelProbabilities& lp) const {
    return coloring_from_probabilities(mesh, c, lp);
  }
};

/// Leading probabilities closer than this to the second count as tied in the face-label shortcut.
constexpr double kNearTie = 1e-9;

Coloring coloring_from_probabilities(const Mesh& mesh, const Constraints& c, const LabelProbabilities& lp,
                                     bool face_labels) {
  const int nv = mesh.num_vertices(), K = lp.num_labels;
  Coloring out;
  out.vertex_colors.resize(nv);
  out.vertex_labels.assign(nv, -1);
  out.uncolored_vertices = lp.uncolored;
  const bool has_colors = mesh.colors && static_cast<int>(mesh.colors->size()) == nv;
  // Vertices whose leading probability is within kNearTie of another label's (see the face labels).
  std::vector<char> near_tie(face_labels ? nv : 0, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, 16384), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v < r.end(); ++v) {
      if (!lp.colored[v]) {
        out.vertex_colors[v] = has_colors ? (*mesh.colors)[v] : Vec3::Constant(128.0 / 255.0);
        continue;
      }
      // Colors mix the labels' colors with the propagated probabilities: the same as solving
      // Y, U, V (or R, G, B) separately, since the operator is linear and Σ_k P_k = 1.
      const double* p = &lp.p[size_t(v) * K];
      Vec3 col = Vec3::Zero();
      double best_p = 0, second_p = 0;
      for (int k = 0; k < K; ++k) {
        col += p[k] * c.label_rgb[k];
        if (p[k] > best_p) second_p = best_p, best_p = p[k], out.vertex_labels[v] = k;
        else second_p = std::max(second_p, p[k]);
      }
      out.vertex_colors[v] = col.cwiseMax(0.0).cwiseMin(1.0);
      if (face_labels && best_p - second_p < kNearTie) near_tie[v] = 1;
    }
  });
  if (!face_labels) return out;
  const int nf = mesh.num_faces();
  out.face_labels.assign(nf, -1);
  // A face's label leads the sum of its vertices' probabilities. When its colored vertices share
  // their leading label, each ahead of every other label by kNearTie or more, that label leads
  // the sum strictly, rounding included (a sum's rounding error is ~1e-16 × the face's vertices):
  // such faces take it from 4-byte vertex labels; only faces across a border (or at a near tie)
  // read K probabilities per vertex. Uncolored vertices (label −1) add 0 to every sum.
  tbb::parallel_for(tbb::blocked_range<int>(0, nf, 16384), [&](const tbb::blocked_range<int>& r) {
    std::vector<double> mean(K);
    for (int f = r.begin(); f < r.end(); ++f) {
      int shared = -1;
      bool mixed = false;
      for (int q = mesh.face_offsets[f]; q < mesh.face_offsets[f + 1] && !mixed; ++q) {
        const int u = mesh.face_vertices[q], l = out.vertex_labels[u];
        if (l < 0) continue;
        if (near_tie[u] || (shared >= 0 && l != shared)) mixed = true;
        shared = l;
      }
      if (!mixed) {
        out.face_labels[f] = shared;
        continue;
      }
      std::fill(mean.begin(), mean.end(), 0.0);
      for (int q = mesh.face_offsets[f]; q < mesh.face_offsets[f + 1]; ++q) {
        const double* p = &lp.p[size_t(mesh.face_vertices[q]) * K];
        for (int k = 0; k < K; ++k) mean[k] += p[k];
      }
      double best_p = 0;
      for (int k = 0; k < K; ++k)
        if (mean[k] > best_p) best_p = mean[k], out.face_labels[f] = k;
    }
  });
  return out;
}

Colorizer::Colorizer() : impl_(std::make_unique<Impl>()) {}

Colorizer::Colorizer(const Mesh& mesh, const ColorizerOptions& options) : Colorizer(Mesh(mesh), options) {}

Colorizer::Colorizer(Mesh&& mesh, const ColorizerOptions& options) : impl_(std::make_unique<Impl>()) {
  check_options(options);
  Impl& s = *impl_;
  s.mesh = std::move(mesh);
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

namespace {

/// correction_strokes.h's flags for `constraints`, the session's last solve read as `lp` (with
/// distance compensation strength g): each candidate's solve without it is an update of the
/// session's factorization (LabelPropagator::solve_update), read with the same g. A template only
/// so that it can take the session's private state.
template <class Session>
std::vector<char> leave_one_out_corrections(Session& s, const Constraints& constraints, const LabelProbabilities& lp,
                                            double g, const CorrectionOptions& options) {
  if (!s.propagator || lp.num_labels != constraints.num_labels() || lp.colored.size() != size_t(s.mesh.num_vertices()))
    throw InputError(kWhere, "correction strokes", "the constraints are not those of the last solve");
  std::vector<int> ids(constraints.num_labels());
  for (int k = 0; k < constraints.num_labels(); ++k) {
    const auto it = s.label_ids.find(constraints.label_colors[k]);
    if (it == s.label_ids.end()) throw InputError(kWhere, "correction strokes", "a label the last solve did not have");
    ids[k] = it->second;
  }
  DistanceCompensationOptions dc = s.options.distance_compensation;
  dc.strength = g;
  const SolveWithout without = [&](const std::vector<int>& vertices, const std::vector<int>& labels,
                                   LabelProbabilities* out) {
    if (!s.propagator->solve_update(vertices, labels, ids, out)) return false;
    if (g > 0) compensate_distance(s.mesh, s.topo, vertices, labels, dc, *out);  // as the reading
    return true;
  };
  return correction_strokes(s.topo, constraints, lp, without, options);
}

}  // namespace

Coloring Colorizer::solve(const Constraints& constraints) {
  Impl& s = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
  const int K = constraints.num_labels();
  if (constraints.vertices.size() != constraints.labels.size() ||
      static_cast<int>(constraints.label_rgb.size()) != K || static_cast<int>(constraints.label_colors.size()) != K)
    throw InputError(kWhere, "constraints", "vertices, labels and label colors do not match");
  for (const Vec3& c : constraints.label_rgb)
    if (!c.allFinite()) throw InputError(kWhere, "constraints", "non-finite label color");
  s.activate(s.options.method);
  std::vector<int> ids(K);
  for (int k = 0; k < K; ++k) {
    auto it = s.label_ids.try_emplace(constraints.label_colors[k], static_cast<int>(s.label_ids.size())).first;
    ids[k] = it->second;
  }
  s.update_valley_gates(constraints, ids);
  s.last = {};  // the previous probabilities (#V × K doubles) freed before the new ones exist
  s.last = s.propagator->solve(constraints.vertices, constraints.labels, ids);
  if (s.options.prior.strength > 0 || s.options.prior.reach > 0) {  // the random walker with prior models (prior_propagation.h)
    // The leave-one-out of the corrections (below) still solves without the prior: it is an update
    // of the plain factorization, and the prior's matrix depends on the strokes.
    LabelProbabilities prior = s.solve_with_prior(constraints, s.last);
    s.last = std::move(prior);
  }
  // The propagated values read with distance compensation strength g: colors and labels, the
  // uncertain vertices' labels by the maximum spanning forest (bottleneck_labels.h), the face
  // labels snapped to the best border in the fuzzy band (label_refinement.h).
  auto read = [&](LabelProbabilities& lp, double g) {
    DistanceCompensationOptions dc = s.options.distance_compensation;
    dc.strength = g;
    if (g > 0) compensate_distance(s.mesh, s.topo, constraints.vertices, constraints.labels, dc, lp);
    Coloring out = s.coloring(constraints, lp);
    const PropagationWeights& w = s.weights_for(s.active);
    if (s.options.bottleneck.band > 0 && w.symmetric && w.edge.size() == s.topo.edges.size()) {
      std::vector<double> flood = w.edge;
      if (s.options.bottleneck.without_cotan) {
        CotanOptions co;
        co.clamp_negative = true;
        const std::vector<double> gc = cotan_weights(s.mesh, s.topo, co);
        for (size_t e = 0; e < flood.size(); ++e) flood[e] = gc[e] > 1e-12 ? flood[e] / (gc[e] * gc[e]) : 0.0;
      }
      out.vertex_labels = bottleneck_vertex_labels(s.mesh, s.topo, flood, lp, s.options.bottleneck);
      out.face_labels = face_labels_from_vertex_labels(s.mesh, lp, out.vertex_labels);
    }
    if (s.options.refinement.enabled) {
      // Which strokes are corrections (correction_strokes.h), read as this reading reads: with g.
      const std::vector<char> corrections =
          needs_corrections(s.options.refinement)
              ? leave_one_out_corrections(s, constraints, lp, g, s.options.refinement.correction)
              : std::vector<char>{};
      out.face_labels = refine_face_labels(s.mesh, s.topo, lp, out.face_labels, s.options.refinement, s.cut_factors,
                                           &constraints, corrections);
    }
    return out;
  };
  const std::vector<double>& others = s.options.border_choice.compensation;
  if (others.empty()) {
    Coloring out = read(s.last, s.options.distance_compensation.strength);
    out.solve_seconds = seconds_since(t0);
    out.approximate = s.last.approximate;
    return out;
  }
  // Among readings with other strengths, the one whose borders cost least (border_cost.h).
  const LabelProbabilities raw = s.last;
  Coloring out = read(s.last, s.options.distance_compensation.strength);
  double best = border_crease_cost(s.mesh, s.topo, out.face_labels, s.options.border_choice.crease);
  for (double g : others) {
    LabelProbabilities lp = raw;
    Coloring c = read(lp, g);
    const double cost = border_crease_cost(s.mesh, s.topo, c.face_labels, s.options.border_choice.crease);
    if (cost < best) best = cost, out = std::move(c), s.last = std::move(lp);
  }
  out.solve_seconds = seconds_since(t0);
  out.approximate = s.last.approximate;
  return out;
}

std::vector<char> Colorizer::correction_strokes(const Constraints& constraints, const CorrectionOptions& options) {
  Impl& s = *impl_;
  return leave_one_out_corrections(s, constraints, s.last, s.options.distance_compensation.strength, options);
}

double Colorizer::rebase() {
  Impl& s = *impl_;
  return s.propagator ? s.propagator->rebase() : 0.0;
}

bool Colorizer::exact_pending() const { return impl_->propagator && impl_->propagator->exact_pending(); }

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
const std::vector<double>& Colorizer::cut_factors() const { return impl_->cut_factors; }
const std::vector<double>& Colorizer::shape_diameter() const { return impl_->cast_sdf; }
const std::vector<double>& Colorizer::similarity() const { return impl_->similarity; }
const std::vector<double>& Colorizer::penalty() const { return impl_->penalty; }
const std::vector<char>& Colorizer::valley_triangles() const { return impl_->valleys; }
const std::vector<Vec3>& Colorizer::field() const { return impl_->field; }
const PropagationWeights& Colorizer::weights(Method m) const { return impl_->weights_for(m); }

// ---------------------------------------------------------------- preprocessed state
//
// Layout (native byte order, doubles as stored): magic "PCHRPRE\0", u32 version, u64 mesh hash,
// u64 #V #E #T, u64 fingerprint of the options that shape the saved results, u8 full_ready, the
// timings, then length-prefixed arrays: normals, k1, k2, d1, d2, dcurv, H, median/min edge,
// s, detected valleys, feature triangles, valleys, field, P, the shape diameter the session cast
// (u64 shape_diameter_cast_hash of its options, #V values or none), the fill-reducing order, then
// the propagation system's factorization done at the end of preprocessing (u64 hash of the
// weights it was computed for, u64 supernode count, its values: empty when the state is saved
// after a solve). Weights are recomputed on load (milliseconds) from the options given then, with
// the saved shape diameter when its cast options are the same (else the rays are cast again);
// the saved factorization replaces the first one when they hash alike (same analysis: the saved
// order), read from the stream straight into the factor's memory (never resident twice).

namespace {

constexpr char kMagic[8] = {'P', 'C', 'H', 'R', 'P', 'R', 'E', '\0'};
// 2: the options hash covers valleys and field too; 3: the factorization; 4: the shape diameter.
constexpr uint32_t kVersion = 4;

template <class T>
void put(std::ostream& o, const T& x) {
  o.write(reinterpret_cast<const char*>(&x), sizeof(T));
}
template <class T>
void put_vec(std::ostream& o, const std::vector<T>& v) {
  put<uint64_t>(o, v.size());
  if (!v.empty()) o.write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * sizeof(T)));
}
template <class T>
T get(std::istream& in) {
  T x{};
  in.read(reinterpret_cast<char*>(&x), sizeof(T));
  if (!in) throw InputError(kWhere, "preprocessed state", "truncated");
  return x;
}
/// Reads an array whose length must be one of `allowed`, or at most `max` when allowed is empty
/// (guards against corrupt lengths).
template <class T>
std::vector<T> get_vec(std::istream& in, std::initializer_list<uint64_t> allowed, const char* what,
                       uint64_t max = 0) {
  const uint64_t n = get<uint64_t>(in);
  const bool ok = allowed.size() ? std::find(allowed.begin(), allowed.end(), n) != allowed.end() : n <= max;
  if (!ok)
    throw InputError(kWhere, std::string("preprocessed state: ") + what, "unexpected length " + std::to_string(n));
  std::vector<T> v(n);
  if (n) in.read(reinterpret_cast<char*>(v.data()), std::streamsize(n * sizeof(T)));
  if (!in) throw InputError(kWhere, std::string("preprocessed state: ") + what, "truncated");
  return v;
}

}  // namespace

void Colorizer::save_preprocessed(std::ostream& out) const {
  const Impl& s = *impl_;
  out.write(kMagic, sizeof kMagic);
  put<uint32_t>(out, kVersion);
  put<uint64_t>(out, mesh_content_hash(s.mesh));
  put<uint64_t>(out, s.mesh.positions.size());
  put<uint64_t>(out, s.topo.edges.size());
  put<uint64_t>(out, s.mesh.triangles.size());
  put<uint64_t>(out, preprocess_options_hash(s.options));
  put<uint8_t>(out, s.full_ready);
  put(out, s.timings);
  put_vec(out, s.normals);
  put_vec(out, s.curvature.k1);
  put_vec(out, s.curvature.k2);
  put_vec(out, s.curvature.d1);
  put_vec(out, s.curvature.d2);
  put_vec(out, s.curvature.dcurv);
  put_vec(out, s.H);
  put(out, s.median_edge);
  put(out, s.min_edge);
  put_vec(out, s.similarity);
  put_vec(out, s.detected_valleys);
  put_vec(out, s.feature_triangles);
  put_vec(out, s.valleys);
  put_vec(out, s.field);
  put_vec(out, s.penalty);
  put<uint64_t>(out, s.cast_sdf.empty() ? 0 : s.cast_sdf_key);
  put_vec(out, s.cast_sdf);
  put_vec(out, s.propagator ? s.propagator->ordering() : std::vector<int>{});
  const PrefactorValues f = s.propagator ? s.propagator->prefactor_values() : PrefactorValues{};
  put<uint64_t>(out, f.count ? s.weights_hash() : 0);
  put<uint64_t>(out, f.supernodes);
  put<uint64_t>(out, f.count);
  if (f.count) out.write(reinterpret_cast<const char*>(f.values), std::streamsize(f.count * sizeof(double)));
  if (!out) throw OutputError(std::string(kWhere) + ": could not write the preprocessed state");
}

Colorizer Colorizer::load_preprocessed(const Mesh& mesh, std::istream& in, const ColorizerOptions& options) {
  return load_preprocessed(Mesh(mesh), in, options);
}

Colorizer Colorizer::load_preprocessed(Mesh&& mesh, std::istream& in, const ColorizerOptions& options) {
  Colorizer c;
  c.impl_->mesh = std::move(mesh);
  try {
    c.load_state(in, options);
  } catch (...) {
    mesh = std::move(c.impl_->mesh);  // the caller's again (e.g. to preprocess it)
    throw;
  }
  return c;
}

void Colorizer::load_state(std::istream& in, const ColorizerOptions& options) {
  check_options(options);
  char magic[sizeof kMagic];
  in.read(magic, sizeof magic);
  if (!in || std::memcmp(magic, kMagic, sizeof kMagic) != 0)
    throw InputError(kWhere, "preprocessed state", "not a polychrome preprocessed state (bad magic)");
  if (const uint32_t version = get<uint32_t>(in); version != kVersion)
    throw InputError(kWhere, "preprocessed state",
                     "format version " + std::to_string(version) + ", this build reads version " + std::to_string(kVersion) +
                         " (the preprocessing cache computes it again)");
  Impl& s = *impl_;
  const auto start = std::chrono::steady_clock::now();
  s.options = options;
  s.topo = build_topology(s.mesh);
  const uint64_t nv = s.mesh.positions.size(), ne = s.topo.edges.size(), nt = s.mesh.triangles.size();
  if (get<uint64_t>(in) != mesh_content_hash(s.mesh))
    throw InputError(kWhere, "preprocessed state", "computed for another mesh (content hash differs)");
  if (get<uint64_t>(in) != nv || get<uint64_t>(in) != ne || get<uint64_t>(in) != nt)
    throw InputError(kWhere, "preprocessed state", "sizes do not match the mesh");
  if (get<uint64_t>(in) != preprocess_options_hash(options))
    throw InputError(kWhere, "preprocessed state", "computed with other descriptor, valley or field options");
  s.full_ready = get<uint8_t>(in) != 0;
  s.timings = get<PreprocessTimings>(in);
  // Empty normals and curvature: a state of more than 1M vertices, which keeps neither once used.
  s.normals = get_vec<Vec3>(in, {0, nv}, "normals");
  s.curvature.k1 = get_vec<double>(in, {0, nv}, "k1");
  s.curvature.k2 = get_vec<double>(in, {0, nv}, "k2");
  s.curvature.d1 = get_vec<Vec3>(in, {0, nv}, "d1");
  s.curvature.d2 = get_vec<Vec3>(in, {0, nv}, "d2");
  s.curvature.dcurv = get_vec<std::array<double, 4>>(in, {0, nv}, "dcurv");
  s.H = get_vec<double>(in, {nv}, "mean curvature");
  s.median_edge = get<double>(in);
  s.min_edge = get<double>(in);
  s.similarity = get_vec<double>(in, {ne}, "similarity");
  s.detected_valleys = get_vec<char>(in, {0, nt}, "valleys");
  s.feature_triangles = get_vec<int>(in, {}, "feature triangles", nt);
  for (int t : s.feature_triangles)
    if (t < 0 || uint64_t(t) >= nt) throw InputError(kWhere, "preprocessed state: feature triangles", "out of range");
  s.valleys = get_vec<char>(in, {nt}, "valley set");
  s.field = get_vec<Vec3>(in, {nv}, "field");
  s.penalty = get_vec<double>(in, {ne}, "penalties");
  s.cast_sdf_key = get<uint64_t>(in);
  s.cast_sdf = get_vec<double>(in, {0, nv}, "shape diameter");
  for (double x : s.cast_sdf)
    if (!(x >= 0 && std::isfinite(x))) throw InputError(kWhere, "preprocessed state: shape diameter", "negative or not finite");
  std::vector<int> order = get_vec<int>(in, {0, nv}, "ordering");
  const uint64_t factor_weights = get<uint64_t>(in), factor_supernodes = get<uint64_t>(in);
  // The factor's values come last: read below, after the analysis, straight into its memory. A
  // factor of n columns holds at most n(n+1)/2 values (guards against corrupt lengths).
  const uint64_t factor_count = get<uint64_t>(in);
  if (factor_count > nv * (nv + 1) / 2)
    throw InputError(kWhere, "preprocessed state: factorization", "unexpected length " + std::to_string(factor_count));
  for (double x : s.similarity)
    if (!(x >= 0 && x <= 1)) throw InputError(kWhere, "preprocessed state: similarity", "outside [0, 1]");
  for (double x : s.penalty)
    if (!(x >= 0 && x <= 1)) throw InputError(kWhere, "preprocessed state: penalties", "outside [0, 1]");
  const bool has_curvature = s.curvature.k1.size() == nv && s.curvature.k2.size() == nv &&
                             s.curvature.d1.size() == nv && s.curvature.d2.size() == nv;
  if (!s.full_ready && !has_curvature)
    throw InputError(kWhere, "preprocessed state", "basic method state without curvature");
  if (s.full_ready && has_curvature && s.curvature.dcurv.size() != nv)
    throw InputError(kWhere, "preprocessed state", "full method state without curvature derivatives");
  s.locator = std::make_unique<SurfaceLocator>(s.mesh);
  // Weights from the options given now; the saved order skips the ordering step.
  s.compute_geometric();
  s.basic_weights = propagation_weights(s.topo, s.similarity, s.options.weights, {}, s.geometric);
  if (s.full_ready) s.compute_full_weights();
  if (options.method == Method::Full && !s.full_ready) s.compute_full();
  if (!order.empty() && order.size() == nv) {
    s.options.solver.ordering = FillOrdering::Given;
    s.options.solver.permutation = std::move(order);
  }
  s.activate(options.method);
  s.options.solver = options.solver;
  PrefactorValues saved;
  bool factor_read = false;
  if (factor_count && factor_weights == s.weights_hash()) {
    saved.count = factor_count, saved.supernodes = factor_supernodes;
    saved.fill = [&in, &factor_read, factor_count](double* x) {
      factor_read = true;
      if (!in.read(reinterpret_cast<char*>(x), std::streamsize(factor_count * sizeof(double))))
        throw InputError(kWhere, "preprocessed state: factorization", "truncated");
    };
  }
  s.prefactor(saved);
  if (!factor_read && factor_count) {  // not taken: skipped, the stream left at the state's end
    if (!in.ignore(std::streamsize(factor_count * sizeof(double))) || in.gcount() != std::streamsize(factor_count * sizeof(double)))
      throw InputError(kWhere, "preprocessed state: factorization", "truncated");
  }
  s.timings.total = seconds_since(start);
}

}  // namespace polychrome
