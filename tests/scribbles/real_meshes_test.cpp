// Invariants of locating and walking strokes on real meshes from ../shared/data.
#include <random>

#include <gtest/gtest.h>

#include "polychrome/io/read_mesh.h"
#include "polychrome/scribbles.h"
#include "polychrome/topology.h"
#include "test_support.h"

using namespace polychrome;

namespace {

Vec3 random_surface_point(const Mesh& m, std::mt19937& rng, int* tri = nullptr) {
  std::uniform_int_distribution<int> pick(0, m.num_triangles() - 1);
  std::uniform_real_distribution<double> u(0, 1);
  const int t = pick(rng);
  double a = u(rng), b = u(rng);
  if (a + b > 1) a = 1 - a, b = 1 - b;
  if (tri) *tri = t;
  const Tri& f = m.triangles[t];
  return (1 - a - b) * m.positions[f[0]] + a * m.positions[f[1]] + b * m.positions[f[2]];
}

}  // namespace

TEST(RealMeshes, LocatorIsExactOnTheBunny) {
  POLYCHROME_REQUIRE_SHARED(path, "meshes/stanford-bunny.obj");
  const Mesh m = read_mesh(path);
  SurfaceLocator loc(m);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0, 0.002);  // the bunny is ~0.15 across
  for (int q = 0; q < 100; ++q) {
    const Vec3 p = random_surface_point(m, rng) + Vec3(noise(rng), noise(rng), noise(rng));
    double best = std::numeric_limits<double>::infinity();
    for (const Tri& t : m.triangles) {
      Vec3 bary;
      const Vec3 c = closest_point_on_triangle(p, m.positions[t[0]], m.positions[t[1]], m.positions[t[2]], &bary);
      best = std::min(best, (c - p).norm());
    }
    EXPECT_NEAR(loc.closest(p).distance, best, 1e-12);
  }
}

TEST(RealMeshes, PolygonFacePointsLandInTheirFace) {
  POLYCHROME_REQUIRE_SHARED(path, "meshes/beast.obj");  // quads, pentagons, hexagons
  const Mesh m = read_mesh(path);
  const Topology topo = build_topology(m);
  SurfaceLocator loc(m);
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> pick(0, m.num_faces() - 1);
  std::uniform_real_distribution<double> u(0, 1);
  int polygons = 0;
  for (int q = 0; q < 300; ++q) {
    ScribblePoint p;
    p.kind = ScribblePoint::Kind::Face;
    p.face = pick(rng);
    if (m.face_size(p.face) < 3) continue;
    polygons += m.face_size(p.face) > 3;
    double a = u(rng), b = u(rng);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    p.bary = {1 - a - b, a, b};
    const auto tris = stroke_triangles(m, topo, loc, {p});
    if (loc.num_face_triangles(p.face) == 0) continue;  // the reader kept a face without triangles
    ASSERT_EQ(tris.size(), 1u);
    EXPECT_EQ(m.triangle_face[tris[0]], p.face);
    // The point on the face's first three vertices lies on the triangle found.
    const int* fv = &m.face_vertices[m.face_offsets[p.face]];
    const Vec3 x = p.bary[0] * m.positions[fv[0]] + p.bary[1] * m.positions[fv[1]] + p.bary[2] * m.positions[fv[2]];
    const Tri& t = m.triangles[tris[0]];
    Vec3 bary;
    const Vec3 c = closest_point_on_triangle(x, m.positions[t[0]], m.positions[t[1]], m.positions[t[2]], &bary);
    EXPECT_LT((c - x).norm(), 1e-9 * (1 + x.norm()));
  }
  EXPECT_GT(polygons, 50);
}

TEST(RealMeshes, StrokesAreChainsWithinEachComponent) {
  POLYCHROME_REQUIRE_SHARED(path, "meshes/rocker-arm.obj");  // genus > 0
  const Mesh m = read_mesh(path);
  const Topology topo = build_topology(m);
  SurfaceLocator loc(m);
  int ncomp = 0;
  const auto comp = connected_components(m, topo, &ncomp);
  std::mt19937 rng(3);
  for (int s = 0; s < 20; ++s) {
    std::vector<ScribblePoint> pts;
    for (int k = 0; k < 6; ++k) {  // far apart: the chords cut through the part
      ScribblePoint p;
      p.kind = ScribblePoint::Kind::Position;
      p.position = random_surface_point(m, rng);
      pts.push_back(p);
    }
    const auto tris = stroke_triangles(m, topo, loc, pts);
    ASSERT_FALSE(tris.empty());
    for (std::size_t i = 0; i + 1 < tris.size(); ++i) {
      const Tri &a = m.triangles[tris[i]], &b = m.triangles[tris[i + 1]];
      bool shared = false;
      for (int x : a)
        for (int y : b) shared |= x == y;
      EXPECT_TRUE(shared || comp[a[0]] != comp[b[0]]) << "gap between " << tris[i] << " and " << tris[i + 1];
    }
  }
}
