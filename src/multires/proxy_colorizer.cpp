// polychrome — the multiresolution session (proxy_colorizer.h).
#include "polychrome/multires/proxy_colorizer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "polychrome/descriptors/shape_diameter.h"
#include "polychrome/geometry/normals.h"
#include "polychrome/propagation/label_refinement.h"
#include "polychrome/topology.h"

namespace polychrome {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

/// The proxy's probabilities at input resolution; the user's stroke vertices keep their label.
void transfer_with_strokes(const TransferMap& map, const LabelProbabilities& proxy, const Constraints& constraints,
                           LabelProbabilities& out) {
  transfer_probabilities(map, proxy, out);
  const int K = out.num_labels;
  for (size_t i = 0; i < constraints.vertices.size(); ++i) {
    const size_t v = size_t(constraints.vertices[i]);
    for (int k = 0; k < K; ++k) out.p[v * K + k] = constraints.labels[i] == k ? 1.0 : 0.0;
  }
}

/// Scribble points as positions on the input mesh, for locating them on the proxy.
std::vector<ScribblePoint> as_positions(const Mesh& mesh, const std::vector<ScribblePoint>& pts) {
  std::vector<ScribblePoint> out;
  out.reserve(pts.size());
  for (const ScribblePoint& p : pts) {
    ScribblePoint q;
    q.kind = ScribblePoint::Kind::Position;
    if (p.kind == ScribblePoint::Kind::Vertex) q.position = mesh.positions[p.vertex];
    else if (p.kind == ScribblePoint::Kind::Face) {
      const int* f = &mesh.face_vertices[mesh.face_offsets[p.face]];
      q.position = p.bary[0] * mesh.positions[f[0]] + p.bary[1] * mesh.positions[f[1]] + p.bary[2] * mesh.positions[f[2]];
    } else q.position = p.position;
    out.push_back(q);
  }
  return out;
}

}  // namespace

struct ProxyColorizer::Impl {
  const Mesh* mesh = nullptr;  // the caller's; must outlive the session
  ColorizerOptions options;
  ProxyPathOptions proxy_options;
  Proxy proxy;
  std::unique_ptr<Colorizer> colorizer;
  TransferMap map;
  ProxyTimings timings;
  BandStats band;
  // The input mesh's stroke location (built at the first solve from scribbles).
  std::unique_ptr<Topology> topo;
  std::unique_ptr<SurfaceLocator> locator;
  Constraints constraints;
  // The input-resolution probabilities of the last solve; after preview() they are transferred
  // when first asked for (probabilities()).
  mutable LabelProbabilities lp;
  mutable bool lp_pending = false;

  void transfer() const {
    transfer_with_strokes(map, colorizer->last_probabilities(), constraints, lp);
    lp_pending = false;
  }

  Coloring finish(double seconds, bool face_labels = true) {
    Coloring out = coloring_from_probabilities(*mesh, constraints, lp, face_labels);
    if (face_labels && options.refinement.enabled && topo)
      out.face_labels = refine_face_labels(*mesh, *topo, lp, out.face_labels, options.refinement, {}, &constraints);
    out.solve_seconds = seconds;
    return out;
  }
};

ProxyColorizer::ProxyColorizer(const Mesh& mesh, const ColorizerOptions& options, const ProxyPathOptions& proxy)
    : impl_(std::make_unique<Impl>()) {
  check_options(options);
  Impl& s = *impl_;
  s.mesh = &mesh;
  s.options = options;
  s.proxy_options = proxy;
  if (options.progress) options.progress("proxy: simplifying", 0);
  s.proxy = simplify_to_proxy(mesh, proxy.simplification);
  s.timings.simplify = s.proxy.seconds;
  auto t0 = std::chrono::steady_clock::now();
  ColorizerOptions on_proxy = options;
  on_proxy.refinement.enabled = false;  // the proxy's face labels are not used: the cut runs at input resolution
  ShapeDiameterOptions& sd = s.options.shape_diameter;
  if ((sd.strength > 0 || (options.refinement.enabled && options.refinement.shape_diameter > 0)) && !sd.given) {
    // The shape diameter is cast once, at input resolution: the proxy's session takes it at the
    // vertices it keeps, the band's sub-meshes (and the cut) at theirs, normalized by the input's mean.
    if (options.progress) options.progress("proxy: shape diameter", 0);
    const Topology& topo = input_topology();
    auto sdf = std::make_shared<const std::vector<double>>(shape_diameter(mesh, topo, vertex_normals(mesh, topo), sd));
    sd.given = sdf;
    sd.given_mean = shape_diameter_mean_difference(topo, *sdf);
    auto on = std::make_shared<std::vector<double>>(s.proxy.full_of.size());
    for (size_t i = 0; i < on->size(); ++i) (*on)[i] = (*sdf)[s.proxy.full_of[i]];
    on_proxy.shape_diameter.given = std::move(on);
    on_proxy.shape_diameter.given_mean = 0;  // the proxy's own edges, as a full-resolution session's
  }
  s.colorizer = std::make_unique<Colorizer>(s.proxy.mesh, on_proxy);
  s.timings.preprocess = seconds_since(t0);
  if (options.progress) options.progress("proxy: transfer map", 0);
  s.map = proxy_transfer_map(mesh, s.proxy, s.colorizer->locator());
  s.timings.transfer_map = s.map.seconds;
}

ProxyColorizer::~ProxyColorizer() = default;
ProxyColorizer::ProxyColorizer(ProxyColorizer&&) noexcept = default;
ProxyColorizer& ProxyColorizer::operator=(ProxyColorizer&&) noexcept = default;

const Topology& ProxyColorizer::input_topology() {
  Impl& s = *impl_;
  if (!s.topo) s.topo = std::make_unique<Topology>(build_topology(*s.mesh));
  return *s.topo;
}

const SurfaceLocator& ProxyColorizer::input_locator() {
  Impl& s = *impl_;
  if (!s.locator) s.locator = std::make_unique<SurfaceLocator>(*s.mesh);
  return *s.locator;
}

void ProxyColorizer::set_feature_lines(const Scribbles& scribbles) {
  Impl& s = *impl_;
  // Feature lines are located on the proxy (their triangles are the proxy's valleys).
  Scribbles fl;
  for (const FeatureLine& f : scribbles.feature_lines) fl.feature_lines.push_back({as_positions(*s.mesh, f.points)});
  std::vector<int> ft = feature_line_triangles(s.proxy.mesh, s.colorizer->topology(), s.colorizer->locator(), fl);
  s.colorizer->set_feature_triangles(ft);
}

void ProxyColorizer::set_method(Method m) {
  impl_->colorizer->set_method(m);
  impl_->options.method = m;
}

Coloring ProxyColorizer::solve(const Scribbles& scribbles, bool face_labels) {
  Impl& s = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
  validate_scribbles(scribbles, *s.mesh);
  Constraints c = scribble_constraints(*s.mesh, input_topology(), input_locator(), scribbles);
  set_feature_lines(scribbles);
  s.timings.constraints = seconds_since(t0);
  Coloring out = solve(c, face_labels);
  out.solve_seconds = seconds_since(t0);
  return out;
}

Coloring ProxyColorizer::solve(const Constraints& constraints, bool face_labels) {
  Impl& s = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
  s.constraints = constraints;
  const Constraints pc = proxy_constraints(*s.mesh, s.proxy, s.colorizer->locator(), constraints);
  auto t1 = std::chrono::steady_clock::now();
  s.colorizer->solve(pc);
  s.timings.proxy_solve = seconds_since(t1);
  t1 = std::chrono::steady_clock::now();
  s.transfer();
  Coloring out = s.finish(0, face_labels);
  s.timings.transfer = seconds_since(t1);
  out.solve_seconds = seconds_since(t0);
  return out;
}

Coloring ProxyColorizer::preview(const Scribbles& scribbles) {
  std::vector<Vec3> colors;
  Coloring out = preview(scribbles, colors);
  out.vertex_colors = std::move(colors);
  return out;
}

Coloring ProxyColorizer::preview(const Scribbles& scribbles, std::vector<Vec3>& colors) {
  Impl& s = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
  validate_scribbles(scribbles, *s.mesh);
  s.constraints = scribble_constraints(*s.mesh, input_topology(), input_locator(), scribbles);
  set_feature_lines(scribbles);
  const Constraints pc = proxy_constraints(*s.mesh, s.proxy, s.colorizer->locator(), s.constraints);
  s.timings.constraints = seconds_since(t0);
  auto t1 = std::chrono::steady_clock::now();
  s.colorizer->solve(pc);
  s.timings.proxy_solve = seconds_since(t1);
  t1 = std::chrono::steady_clock::now();
  s.lp_pending = true;
  // Colors are linear in the probabilities: each proxy vertex's color (unclamped), interpolated
  // by the transfer map over the colored corners, is the color of the transferred probabilities.
  const LabelProbabilities& plp = s.colorizer->last_probabilities();
  const int K = plp.num_labels, np = s.proxy.mesh.num_vertices(), nv = s.mesh->num_vertices();
  const std::vector<Vec3>& rgb = s.constraints.label_rgb;
  std::vector<Vec3> proxy_color(np, Vec3::Zero());
  tbb::parallel_for(tbb::blocked_range<int>(0, np, 16384), [&](const tbb::blocked_range<int>& r) {
    for (int p = r.begin(); p < r.end(); ++p)
      for (int k = 0; k < K; ++k) proxy_color[p] += plp.p[size_t(p) * K + k] * rgb[k];
  });
  Coloring out;
  colors.resize(nv);
  const bool has_colors = s.mesh->colors && static_cast<int>(s.mesh->colors->size()) == nv;
  std::atomic<int> uncolored{0};
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, 16384), [&](const tbb::blocked_range<int>& r) {
    int none = 0;
    for (int v = r.begin(); v < r.end(); ++v) {
      const auto& c = s.map.corners[v];
      const auto& w = s.map.weights[v];
      Vec3 col = Vec3::Zero();
      bool any = false;
      for (int k = 0; k < 3; ++k) {
        if (c[k] < 0 || w[k] == 0 || !plp.colored[c[k]]) continue;
        any = true;
        col += w[k] * proxy_color[c[k]];
      }
      if (!any) ++none;
      colors[v] =
          any ? Vec3(col.cwiseMax(0.0).cwiseMin(1.0)) : has_colors ? (*s.mesh->colors)[v] : Vec3::Constant(128.0 / 255.0);
    }
    uncolored += none;
  });
  for (size_t i = 0; i < s.constraints.vertices.size(); ++i)  // the user's stroke vertices keep their label
    colors[s.constraints.vertices[i]] = rgb[s.constraints.labels[i]].cwiseMax(0.0).cwiseMin(1.0);
  out.uncolored_vertices = uncolored;
  s.timings.transfer = seconds_since(t1);
  out.solve_seconds = seconds_since(t0);
  return out;
}

ProxyColorizer::BandInput ProxyColorizer::band_input() const {
  const Impl& s = *impl_;
  BandInput in;
  // The proxy's #Vp × K, not the input's #V × K (a copy of hundreds of MB at 6.4M faces, taken
  // under the app session's lock): refine(BandInput) transfers them outside it.
  in.proxy_probabilities = s.colorizer->last_probabilities();
  in.constraints = s.constraints;
  if (s.options.method == Method::Full) in.field = s.colorizer->field();
  in.options = s.options;
  return in;
}

namespace {

/// refine_band with the proxy's field, then colors and face labels (the cut when enabled).
Coloring refine_from(const Mesh& mesh, const Proxy& proxy, const TransferMap& map, const Topology* topo,
                     const BandOptions& band, const LabelProbabilities& transferred, const Constraints& constraints,
                     const std::vector<Vec3>& field, const ColorizerOptions& options, BandStats* stats,
                     LabelProbabilities* probabilities) {
  const auto t0 = std::chrono::steady_clock::now();
  const FieldAt field_at = [&field, &map](int v) {
    Vec3 f = Vec3::Zero();
    for (int k = 0; k < 3; ++k)
      if (map.corners[v][k] >= 0) f += map.weights[v][k] * field[map.corners[v][k]];
    return f;
  };
  const bool full = options.method == Method::Full && !field.empty();
  LabelProbabilities lp = refine_band(mesh, transferred, constraints, options, band, proxy.mesh.num_triangles(),
                                      full ? field_at : FieldAt{}, stats);
  Coloring out = coloring_from_probabilities(mesh, constraints, lp, true);
  if (options.refinement.enabled && topo)
    out.face_labels = refine_face_labels(mesh, *topo, lp, out.face_labels, options.refinement, {}, &constraints);
  out.solve_seconds = seconds_since(t0);
  *probabilities = std::move(lp);
  return out;
}

}  // namespace

Coloring ProxyColorizer::refine(const BandInput& in, BandStats* stats, LabelProbabilities* probabilities) const {
  const Impl& s = *impl_;
  const LabelProbabilities at_input = transferred(in.proxy_probabilities, in.constraints);
  LabelProbabilities lp;
  Coloring out = refine_from(*s.mesh, s.proxy, s.map, s.topo.get(), s.proxy_options.band, at_input, in.constraints,
                             in.field, in.options, stats, &lp);
  if (probabilities) *probabilities = std::move(lp);
  return out;
}

LabelProbabilities ProxyColorizer::transferred(const LabelProbabilities& proxy, const Constraints& constraints) const {
  LabelProbabilities out;
  transfer_with_strokes(impl_->map, proxy, constraints, out);
  return out;
}

Coloring ProxyColorizer::refine() {
  Impl& s = *impl_;
  if (s.lp_pending) s.transfer();
  LabelProbabilities lp;
  Coloring out = refine_from(*s.mesh, s.proxy, s.map, s.topo.get(), s.proxy_options.band, s.lp, s.constraints,
                             s.colorizer->field(), s.options, &s.band, &lp);
  s.lp = std::move(lp);
  s.timings.band_preprocess = s.band.preprocess_seconds;
  s.timings.band_solve = s.band.solve_seconds;
  return out;
}

Coloring ProxyColorizer::colorize(const Scribbles& scribbles) {
  solve(scribbles);
  return refine();
}

const Mesh& ProxyColorizer::mesh() const { return *impl_->mesh; }
const Proxy& ProxyColorizer::proxy() const { return impl_->proxy; }
Colorizer& ProxyColorizer::proxy_colorizer() { return *impl_->colorizer; }
const TransferMap& ProxyColorizer::transfer_map() const { return impl_->map; }
const ProxyTimings& ProxyColorizer::timings() const { return impl_->timings; }
const BandStats& ProxyColorizer::band_stats() const { return impl_->band; }
const LabelProbabilities& ProxyColorizer::probabilities() const {
  if (impl_->lp_pending) impl_->transfer();
  return impl_->lp;
}
const Constraints& ProxyColorizer::constraints() const { return impl_->constraints; }

}  // namespace polychrome
