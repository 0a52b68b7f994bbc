// polychrome — the multiresolution session (proxy_colorizer.h).
#include "polychrome/multires/proxy_colorizer.h"

#include <algorithm>
#include <chrono>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "polychrome/propagation/label_refinement.h"
#include "polychrome/topology.h"

namespace polychrome {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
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
  LabelProbabilities lp;

  Coloring finish(double seconds, bool face_labels = true) {
    Coloring out = coloring_from_probabilities(*mesh, constraints, lp, face_labels);
    if (face_labels && options.refinement.enabled && topo)
      out.face_labels = refine_face_labels(*mesh, *topo, lp, out.face_labels, options.refinement);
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
  s.proxy = simplify_to_proxy(mesh, proxy.simplification);
  s.timings.simplify = s.proxy.seconds;
  auto t0 = std::chrono::steady_clock::now();
  ColorizerOptions on_proxy = options;
  on_proxy.refinement.enabled = false;  // the proxy's face labels are not used: the cut runs at input resolution
  s.colorizer = std::make_unique<Colorizer>(s.proxy.mesh, on_proxy);
  s.timings.preprocess = seconds_since(t0);
  s.map = proxy_transfer_map(mesh, s.proxy, s.colorizer->locator());
  s.timings.transfer_map = s.map.seconds;
}

ProxyColorizer::~ProxyColorizer() = default;
ProxyColorizer::ProxyColorizer(ProxyColorizer&&) noexcept = default;
ProxyColorizer& ProxyColorizer::operator=(ProxyColorizer&&) noexcept = default;

Coloring ProxyColorizer::solve(const Scribbles& scribbles) {
  Impl& s = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
  validate_scribbles(scribbles, *s.mesh);
  if (!s.topo) s.topo = std::make_unique<Topology>(build_topology(*s.mesh));
  if (!s.locator) s.locator = std::make_unique<SurfaceLocator>(*s.mesh);
  Constraints c = scribble_constraints(*s.mesh, *s.topo, *s.locator, scribbles);
  // Feature lines are located on the proxy (their triangles are the proxy's valleys).
  Scribbles fl;
  for (const FeatureLine& f : scribbles.feature_lines) fl.feature_lines.push_back({as_positions(*s.mesh, f.points)});
  std::vector<int> ft = feature_line_triangles(s.proxy.mesh, s.colorizer->topology(), s.colorizer->locator(), fl);
  s.colorizer->set_feature_triangles(ft);
  s.timings.constraints = seconds_since(t0);
  Coloring out = solve(c);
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
  transfer_probabilities(s.map, s.colorizer->last_probabilities(), s.lp);
  const int K = s.lp.num_labels;
  for (size_t i = 0; i < constraints.vertices.size(); ++i) {  // the user's stroke vertices keep their label
    const size_t v = size_t(constraints.vertices[i]);
    for (int k = 0; k < K; ++k) s.lp.p[v * K + k] = constraints.labels[i] == k ? 1.0 : 0.0;
  }
  Coloring out = s.finish(0, face_labels);
  s.timings.transfer = seconds_since(t1);
  out.solve_seconds = seconds_since(t0);
  return out;
}

Coloring ProxyColorizer::refine() {
  Impl& s = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Vec3>& field = s.colorizer->field();
  const TransferMap& map = s.map;
  const FieldAt field_at = [&field, &map](int v) {
    Vec3 f = Vec3::Zero();
    for (int k = 0; k < 3; ++k)
      if (map.corners[v][k] >= 0) f += map.weights[v][k] * field[map.corners[v][k]];
    return f;
  };
  s.lp = refine_band(*s.mesh, s.lp, s.constraints, s.options, s.proxy_options.band, s.proxy.mesh.num_triangles(),
                     s.options.method == Method::Full ? field_at : FieldAt{}, &s.band);
  s.timings.band_preprocess = s.band.preprocess_seconds;
  s.timings.band_solve = s.band.solve_seconds;
  return s.finish(seconds_since(t0));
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
const LabelProbabilities& ProxyColorizer::probabilities() const { return impl_->lp; }
const Constraints& ProxyColorizer::constraints() const { return impl_->constraints; }

}  // namespace polychrome
