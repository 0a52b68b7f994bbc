// polychrome — the multiresolution path as one session: preprocess and solve on a proxy
// (proxy_simplification.h), transfer to the input mesh (probability_transfer.h), re-solve a
// band around the borders at input resolution (band_refinement.h).
//
//   ProxyColorizer c(mesh, options, proxy_options);   // simplification + preprocessing of the proxy
//   Coloring quick = c.solve(scribbles);              // strokes on the input mesh; proxy result, transferred
//   Coloring sharp = c.refine();                      // the band re-solved at input resolution
//
// The strokes, given on the input mesh, become input-vertex constraints (scribble_constraints)
// and those become proxy constraints (proxy_constraints); hand-drawn feature lines are located
// on the proxy. One thread at a time.
#pragma once

#include <memory>

#include "polychrome/multires/band_refinement.h"
#include "polychrome/multires/probability_transfer.h"
#include "polychrome/multires/proxy_simplification.h"
#include "polychrome/propagation/colorizer.h"
#include "polychrome/topology.h"

namespace polychrome {

struct ProxyPathOptions {
  ProxyOptions simplification;
  BandOptions band;
};

struct ProxyTimings {
  double simplify = 0, preprocess = 0, transfer_map = 0;  ///< once
  double constraints = 0, proxy_solve = 0, transfer = 0;  ///< last solve(); transfer includes the colors
  double band_preprocess = 0, band_solve = 0;             ///< last refine()
};

class ProxyColorizer {
 public:
  ProxyColorizer(const Mesh& mesh, const ColorizerOptions& options = {}, const ProxyPathOptions& proxy = {});
  ~ProxyColorizer();
  ProxyColorizer(ProxyColorizer&&) noexcept;
  ProxyColorizer& operator=(ProxyColorizer&&) noexcept;

  /// Strokes on the input mesh → the proxy solve, transferred to every input vertex (face_labels
  /// as below).
  Coloring solve(const Scribbles& scribbles, bool face_labels = true);
  /// The app's per-stroke answer: solve() with vertex colors only (no vertex or face labels),
  /// computed from the proxy's colors through the transfer map — the same colors, without writing
  /// #V × K probabilities; those are transferred when first asked for (probabilities(), refine()).
  Coloring preview(const Scribbles& scribbles);
  /// The same with the vertex colors written into `colors` (resized to #V; its storage reused, so
  /// that a session writing each stroke's colors over the last ones does not fault in #V × 24
  /// fresh bytes per stroke: 77 MB at 6.4M faces). The returned Coloring has no vertex_colors.
  /// `colors` is unchanged when this throws.
  Coloring preview(const Scribbles& scribbles, std::vector<Vec3>& colors);
  /// The scribbles' hand-drawn feature lines, located on the proxy (solve(Scribbles) does this).
  void set_feature_lines(const Scribbles& scribbles);
  /// Section 3 or the full method, for the proxy's solves and the band.
  void set_method(Method m);
  /// The same from constraints on the input mesh (no feature lines). face_labels = false skips
  /// the face labels (a pass over every face: the app's per-stroke display needs vertex colors only).
  Coloring solve(const Constraints& constraints, bool face_labels = true);
  /// The last solve with the band around its borders re-solved at input resolution.
  Coloring refine();
  /// solve() then refine().
  Coloring colorize(const Scribbles& scribbles);

  /// What refine() reads, copied: the app's session computes the band in its idle thread, outside
  /// its lock, while strokes go on changing this session (server/session.cpp).
  struct BandInput {
    LabelProbabilities proxy_probabilities;  ///< the last solve's, on the proxy (#Vp × K), transferred by refine()
    Constraints constraints;
    std::vector<Vec3> field;  ///< the proxy's feature-line field (#Vp; empty for the basic method)
    ColorizerOptions options;
  };
  BandInput band_input() const;
  /// refine() on a copy: reads nothing of this session but what never changes after construction
  /// (the mesh, the proxy, the transfer map), so it may run beside solve(). The refined
  /// probabilities go to *probabilities when given.
  Coloring refine(const BandInput& in, BandStats* stats = nullptr, LabelProbabilities* probabilities = nullptr) const;
  /// The proxy's probabilities `proxy` (a copy of proxy_colorizer().last_probabilities()) at input
  /// resolution, the vertices of `constraints` keeping their label: what probabilities() holds
  /// after a solve. Reads only what never changes after construction, so it may run beside solve().
  LabelProbabilities transferred(const LabelProbabilities& proxy, const Constraints& constraints) const;

  /// The input mesh's topology and surface locator (stroke location), built on first use.
  const Topology& input_topology();
  const SurfaceLocator& input_locator();

  const Mesh& mesh() const;
  const Proxy& proxy() const;
  Colorizer& proxy_colorizer();
  const TransferMap& transfer_map() const;
  const ProxyTimings& timings() const;
  const BandStats& band_stats() const;
  /// The last solve's probabilities at input resolution (transferred, or refined after refine());
  /// after preview() the first call transfers them (not thread-safe beside solve()).
  const LabelProbabilities& probabilities() const;
  /// The last solve's constraints on the input mesh.
  const Constraints& constraints() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace polychrome
