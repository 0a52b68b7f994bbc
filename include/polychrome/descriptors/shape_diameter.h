// polychrome — the shape diameter function (Shapira, Shamir & Cohen-Or 2008, "Consistent mesh
// partitioning and skeletonisation using the shape diameter function") and an edge factor from
// its changes: where a thin part joins a thick one (a limb and a torso, a handle and its head, a
// wing and a fuselage) the local diameter changes fast across a border that often follows no
// valley, so an edge across a large relative change of the SDF conducts less color.
#pragma once

#include <memory>
#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/topology.h"

namespace polychrome {

struct ShapeDiameterOptions {
  /// factor = exp(−strength · d_e / mean d), d_e = |Δ log SDF| across edge e (smoothed); 0 turns
  /// the term off (every factor 1, no rays cast). On by default at 0.25 with the minima rule: PSB
  /// dev 0.9331 → 0.9455, sweep 0.9152 → 0.9220 (0.5: 0.9478 / 0.9188; 1: 0.9446 / 0.9121; README,
  /// "Quality, measured"; it enters the geometric factor, which is squared).
  double strength = 0.25;
  /// factor = exp(−strength · max(0, d_e / mean d − threshold)): differences up to threshold ×
  /// the mean (ray noise, tapering parts) keep their full weight.
  double threshold = 0.0;
  int rays = 16;                 ///< rays per sampled vertex, spread over a cone around −n
  double cone_angle_deg = 60.0;  ///< the cone's half angle (Shapira et al.: a 120° cone)
  /// At most this many vertices cast rays (a regular stride over the vertex ids); the others
  /// take the value of the nearest sampled vertex (by edge hops) before smoothing. Keeps the
  /// cost within 15% of the preprocessing at 400K faces (README, "Quality, measured").
  int max_samples = 6000;
  /// One-ring averaging passes over log SDF (ray noise), plus min(2 × the sampling stride, 40)
  /// when only a sample of the vertices casts rays (the steps between their patches).
  int smoothing_passes = 8;
  /// Per-vertex SDF values supplied by the caller instead of casting rays on this mesh (null:
  /// cast). The proxy path casts once at input resolution and hands the values to the proxy's
  /// session (at the vertices it keeps) and to the full-resolution band's sub-meshes, so all three
  /// see the same diameters (rays cast on a simplified proxy or on a band strip see another shape).
  std::shared_ptr<const std::vector<double>> given;
  /// The mean |Δ log SDF| the factors are normalized by; 0: the mean over this mesh's edges. The
  /// band's sub-meshes take the input mesh's mean (a strip's own mean is not the shape's).
  double given_mean = 0.0;
};

/// Per vertex: the SDF, the median length of the rays cast from the vertex into the shape (a
/// cone around the inward normal −normals[v]) to the first triangle they hit other than the
/// vertex's own, smoothed in log space. Vertices whose rays hit nothing (open meshes, inward
/// normals) take their neighbours' values; 0 everywhere when no ray hits anything.
/// Throws InputError when normals.size() differs from the vertex count or an option is invalid.
std::vector<double> shape_diameter(const Mesh& mesh, const Topology& topo, const std::vector<Vec3>& normals,
                                   const ShapeDiameterOptions& options);

/// #E factors in (0, 1]: exp(−strength · max(0, d_e / mean d − threshold)), d_e = |log sdf_i −
/// log sdf_j|, the mean over all edges (all 1 when
/// strength is 0, every difference is 0, or the SDF is 0 somewhere on an edge).
std::vector<double> shape_diameter_factors(const Topology& topo, const std::vector<double>& sdf,
                                           const ShapeDiameterOptions& options);

/// The mean over the edges of |log sdf_i − log sdf_j| (0 where the SDF is 0 at an end): what
/// shape_diameter_factors normalizes by when options.given_mean is 0.
double shape_diameter_mean_difference(const Topology& topo, const std::vector<double>& sdf);

}  // namespace polychrome
