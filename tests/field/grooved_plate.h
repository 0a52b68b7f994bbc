// The grooved plate shared by the field tests: z = −depth·max(0, 1 − |x − x0| / w) over the unit
// square, its groove's bottom line x = x0 off the grid lines.
#pragma once

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "polychrome/mesh.h"
#include "test_support.h"

namespace polychrome::test {

struct GroovedPlate {
  int n = 100;          // cells per side
  double x0 = 0, depth = 0.05, w = 0.08;
  Mesh mesh;
  std::vector<Vec3> clean;  // positions before noise
  double h() const { return 1.0 / n; }

  /// 1 for the triangles the bottom line x = x0 passes through (their x-range contains x0).
  std::vector<char> groove_faces() const {
    std::vector<char> in(mesh.num_triangles(), 0);
    for (int t = 0; t < mesh.num_triangles(); ++t) {
      double lo = 1e9, hi = -1e9;
      for (int v : mesh.triangles[t]) lo = std::min(lo, clean[v].x()), hi = std::max(hi, clean[v].x());
      in[t] = lo <= x0 && x0 <= hi;
    }
    return in;
  }
  double centroid_distance(int t) const {
    double x = 0;
    for (int v : mesh.triangles[t]) x += clean[v].x() / 3;
    return std::fabs(x - x0);
  }
};

/// noise: Gaussian σ per coordinate as a fraction of the bounding-box diagonal (seeded).
inline GroovedPlate grooved_plate(int n, double noise = 0, unsigned seed = 42, double sign = -1) {
  GroovedPlate g;
  g.n = n;
  g.x0 = 0.5 + 0.3 / n;
  const double x0 = g.x0, depth = g.depth, w = g.w;
  g.mesh = height_field(n, n, 1.0, 1.0, [&](double x, double) { return sign * depth * std::max(0.0, 1 - std::fabs(x - x0) / w); });
  g.clean = g.mesh.positions;
  if (noise > 0) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> gauss(0, noise * bounding_box_diagonal(g.mesh));
    for (Vec3& p : g.mesh.positions) p += Vec3(gauss(rng), gauss(rng), gauss(rng));
  }
  return g;
}

}  // namespace polychrome::test
