// The shape diameter function on a thick cylinder joined to a thin one: the SDF is the local
// diameter, and the edge factor is low across the joint only.
#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "polychrome/descriptors/shape_diameter.h"
#include "polychrome/error.h"
#include "polychrome/geometry/normals.h"
#include "polychrome/propagation/colorizer.h"

using namespace polychrome;

namespace {

constexpr double kThick = 1.0, kThin = 0.4, kJoint = 4.0, kTop = 8.0;

/// A closed surface of revolution about z through the profile (r, z), from the bottom pole to
/// the top pole: a cylinder of radius 1 on z ∈ [0, 4], a flat step, radius 0.4 on z ∈ [4, 8].
Mesh stepped_cylinder(int segments = 48) {
  std::vector<std::pair<double, double>> profile;  // (r, z)
  for (int i = 0; i <= 4; ++i) profile.push_back({kThick * i / 4.0, 0.0});
  for (int i = 1; i <= 32; ++i) profile.push_back({kThick, kJoint * i / 32.0});
  for (int i = 1; i <= 4; ++i) profile.push_back({kThick + (kThin - kThick) * i / 4.0, kJoint});
  for (int i = 1; i <= 32; ++i) profile.push_back({kThin, kJoint + (kTop - kJoint) * i / 32.0});
  for (int i = 1; i <= 4; ++i) profile.push_back({kThin * (1.0 - i / 4.0), kTop});
  std::vector<Vec3> pos;
  std::vector<int> first(profile.size());
  for (size_t k = 0; k < profile.size(); ++k) {
    first[k] = static_cast<int>(pos.size());
    const auto [r, z] = profile[k];
    if (r == 0) {
      pos.emplace_back(0, 0, z);
      continue;
    }
    for (int j = 0; j < segments; ++j) {
      const double a = 2 * M_PI * j / segments;
      pos.emplace_back(r * std::cos(a), r * std::sin(a), z);
    }
  }
  std::vector<Tri> tris;
  for (size_t k = 0; k + 1 < profile.size(); ++k) {
    const bool pole_a = profile[k].first == 0, pole_b = profile[k + 1].first == 0;
    for (int j = 0; j < segments; ++j) {
      const int j1 = (j + 1) % segments;
      const int a0 = first[k] + (pole_a ? 0 : j), a1 = first[k] + (pole_a ? 0 : j1);
      const int b0 = first[k + 1] + (pole_b ? 0 : j), b1 = first[k + 1] + (pole_b ? 0 : j1);
      if (pole_a) tris.push_back({a0, b1, b0});
      else if (pole_b) tris.push_back({a0, a1, b0});
      else tris.push_back({a0, a1, b1}), tris.push_back({a0, b1, b0});
    }
  }
  return Mesh::from_triangles(std::move(pos), std::move(tris));
}

double radius(const Vec3& p) { return std::hypot(p.x(), p.y()); }

}  // namespace

TEST(ShapeDiameter, IsTheLocalDiameterOfEachCylinder) {
  const Mesh m = stepped_cylinder();
  const Topology t = build_topology(m);
  const std::vector<double> sdf = shape_diameter(m, t, vertex_normals(m, t), {});
  ASSERT_EQ(sdf.size(), m.positions.size());
  int thick = 0, thin = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    const Vec3& p = m.positions[v];
    if (std::abs(radius(p) - kThick) < 1e-9 && p.z() > 1.5 && p.z() < 2.5) {
      EXPECT_NEAR(sdf[v], 2 * kThick, 0.2 * 2 * kThick) << "z " << p.z();
      ++thick;
    }
    if (std::abs(radius(p) - kThin) < 1e-9 && p.z() > 5.5 && p.z() < 6.5) {
      EXPECT_NEAR(sdf[v], 2 * kThin, 0.2 * 2 * kThin) << "z " << p.z();
      ++thin;
    }
  }
  EXPECT_GT(thick, 0);
  EXPECT_GT(thin, 0);
}

TEST(ShapeDiameter, EveryRayFindsTheSpheresFarSide) {
  // On a sphere of radius R a ray from a surface point at angle θ to the inward normal leaves
  // through the far side after the chord 2R cos θ. The 16 rays have cos θ_i = 1 − (i + ½)/16 ·
  // (1 − cos 60°); their median (the 9th shortest) is the chord of i = 7: 2R · 0.765625. Every
  // vertex casts and nothing is smoothed, so each value is one vertex's own rays through the ray
  // tree: a triangle the tree lost would leave a ray without a hit or with a farther one.
  // An odd number of rings: no ring on the equator, whose vertices' first ray would run in the
  // equator's plane and leave exactly through an edge between two triangles (which both may miss).
  constexpr double R = 1.5;
  constexpr int rings = 63, segments = 128;
  std::vector<Vec3> pos = {Vec3(0, 0, R)};
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double th = M_PI * i / rings, ph = 2 * M_PI * j / segments;
      pos.emplace_back(R * std::sin(th) * std::cos(ph), R * std::sin(th) * std::sin(ph), R * std::cos(th));
    }
  pos.emplace_back(0, 0, -R);
  const int south = static_cast<int>(pos.size()) - 1;
  auto at = [&](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  std::vector<Tri> tris;
  for (int j = 0; j < segments; ++j) {
    tris.push_back({0, at(1, j), at(1, j + 1)});
    for (int i = 1; i + 1 < rings; ++i)
      tris.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)}), tris.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    tris.push_back({at(rings - 1, j), south, at(rings - 1, j + 1)});
  }
  const Mesh m = Mesh::from_triangles(std::move(pos), std::move(tris));
  const Topology t = build_topology(m);
  ShapeDiameterOptions o;
  o.max_samples = m.num_vertices();
  o.smoothing_passes = 0;
  const std::vector<double> sdf = shape_diameter(m, t, vertex_normals(m, t), o);
  ASSERT_EQ(sdf.size(), m.positions.size());
  const double expected = 2 * R * (1.0 - 7.5 / 16.0 * (1.0 - std::cos(M_PI / 3)));
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_NEAR(sdf[v], expected, 0.005 * expected) << "vertex " << v;
}

TEST(ShapeDiameter, SampledVerticesGiveTheSameDiameters) {
  const Mesh m = stepped_cylinder();
  const Topology t = build_topology(m);
  ShapeDiameterOptions o;
  o.max_samples = m.num_vertices() / 7;  // one vertex in 8 casts rays
  const std::vector<double> sdf = shape_diameter(m, t, vertex_normals(m, t), o);
  for (int v = 0; v < m.num_vertices(); ++v) {
    const Vec3& p = m.positions[v];
    if (std::abs(radius(p) - kThick) < 1e-9 && p.z() > 1.5 && p.z() < 2.5) {
      EXPECT_NEAR(sdf[v], 2 * kThick, 0.4);
    }
    if (std::abs(radius(p) - kThin) < 1e-9 && p.z() > 5.5 && p.z() < 6.5) {
      EXPECT_NEAR(sdf[v], 2 * kThin, 0.16);
    }
  }
}

TEST(ShapeDiameter, FactorsAreLowAcrossTheJointOnly) {
  const Mesh m = stepped_cylinder();
  const Topology t = build_topology(m);
  ShapeDiameterOptions o;
  o.strength = 1.0;
  o.threshold = 1.0;  // ray noise along each cylinder stays below the mean difference
  const std::vector<double> f = shape_diameter_factors(t, shape_diameter(m, t, vertex_normals(m, t), o), o);
  ASSERT_EQ(f.size(), t.edges.size());
  double joint = 0, far = 0;
  int nj = 0, nf = 0;
  for (size_t e = 0; e < f.size(); ++e) {
    EXPECT_GT(f[e], 0.0);
    EXPECT_LE(f[e], 1.0);
    const Vec3 mid = 0.5 * (m.positions[t.edges[e][0]] + m.positions[t.edges[e][1]]);
    if (std::abs(mid.z() - kJoint) < 0.5) joint += f[e], ++nj;
    else if ((mid.z() > 1 && mid.z() < 3) || (mid.z() > 5 && mid.z() < 7)) far += f[e], ++nf;
  }
  ASSERT_GT(nj, 0);
  ASSERT_GT(nf, 0);
  joint /= nj, far /= nf;
  EXPECT_GT(far, 0.95);  // the SDF is constant along each cylinder
  EXPECT_LT(joint, 0.5 * far);
  o.strength = 0;
  for (double x : shape_diameter_factors(t, {}, o)) EXPECT_EQ(x, 1.0);  // off: no SDF needed
}

TEST(ShapeDiameter, RejectsBadInput) {
  const Mesh m = stepped_cylinder(8);
  const Topology t = build_topology(m);
  ShapeDiameterOptions o;
  EXPECT_THROW(shape_diameter(m, t, {}, o), InputError);
  o.rays = 0;
  EXPECT_THROW(shape_diameter(m, t, vertex_normals(m, t), o), InputError);
  o = {};
  o.strength = -1;
  EXPECT_THROW(shape_diameter_factors(t, std::vector<double>(m.positions.size(), 1.0), o), InputError);
}

TEST(ShapeDiameter, GivenValuesAndMeanReplaceTheRaysAndTheMeshsOwnMean) {
  // The proxy path hands a session the input's diameters (given) and the band the input's mean
  // difference (given_mean). Twice the mesh's own mean at strength S gives the factors of S / 2
  // (threshold 0): exp(−S d / 2m) = sqrt(exp(−S d / m)).
  const Mesh m = stepped_cylinder();
  const Topology t = build_topology(m);
  ShapeDiameterOptions o;
  o.strength = 1.0;
  const std::vector<double> sdf = shape_diameter(m, t, vertex_normals(m, t), o);
  const double mean = shape_diameter_mean_difference(t, sdf);
  ASSERT_GT(mean, 0.0);
  const std::vector<double> own = shape_diameter_factors(t, sdf, o);
  o.given_mean = 2 * mean;
  const std::vector<double> halved = shape_diameter_factors(t, sdf, o);
  for (size_t e = 0; e < own.size(); ++e) EXPECT_NEAR(halved[e], std::sqrt(own[e]), 1e-12) << e;
  // A session given a constant diameter has no differences: its weights are those without the term.
  ColorizerOptions with, without;
  with.shape_diameter.strength = 1.0;
  with.shape_diameter.given = std::make_shared<const std::vector<double>>(m.positions.size(), 2.0);
  without.shape_diameter.strength = 0.0;
  EXPECT_EQ(Colorizer(m, with).weights(Method::Full).edge, Colorizer(m, without).weights(Method::Full).edge);
  // Cast on the mesh itself, the joint changes them.
  with.shape_diameter.given = nullptr;
  EXPECT_NE(Colorizer(m, with).weights(Method::Full).edge, Colorizer(m, without).weights(Method::Full).edge);
  // A given vector of the wrong size is refused where it enters.
  with.shape_diameter.given = std::make_shared<const std::vector<double>>(3, 2.0);
  EXPECT_THROW(Colorizer(m, with), InputError);
}
