// Invariants on the real meshes in ../shared/data, and a million-face file.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <unordered_set>

#include <gtest/gtest.h>

#include "polychrome/io/read_mesh.h"
#include "polychrome/io/write_mesh.h"
#include "test_support.h"

using namespace polychrome;

namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void expect_indices_in_range(const Mesh& m) {
  for (int id : m.face_vertices) {
    ASSERT_GE(id, 0);
    ASSERT_LT(id, m.num_vertices());
  }
  for (const Tri& t : m.triangles)
    for (int id : t) {
      ASSERT_GE(id, 0);
      ASSERT_LT(id, m.num_vertices());
    }
  ASSERT_EQ(m.triangle_face.size(), m.triangles.size());
  for (int f : m.triangle_face) ASSERT_TRUE(f >= 0 && f < m.num_faces());
}

}  // namespace

TEST(RealMeshes, IgeaTristrips) {
  POLYCHROME_REQUIRE_SHARED(path, "meshes/igea.ply");
  const auto t0 = std::chrono::steady_clock::now();
  const Mesh m = read_mesh(path);
  std::printf("[ igea.ply ] %d vertices, %d triangles, loaded in %.1f ms\n", m.num_vertices(), m.num_triangles(), ms_since(t0));
  EXPECT_EQ(m.num_vertices(), 134345);
  EXPECT_GT(m.num_triangles(), 268000);
  EXPECT_LT(m.num_triangles(), 270000);
  EXPECT_EQ(m.num_faces(), m.num_triangles());  // each strip triangle is one input face
  expect_indices_in_range(m);
  // Decoded with one winding: a consistently oriented surface uses each directed edge once,
  // while a parity slip would reverse every other triangle and repeat directed edges.
  std::unordered_set<uint64_t> directed;
  size_t repeats = 0, degenerate = 0;
  for (const Tri& t : m.triangles) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) ++degenerate;
    for (int k = 0; k < 3; ++k) {
      const uint64_t key = (static_cast<uint64_t>(t[k]) << 32) | static_cast<uint32_t>(t[(k + 1) % 3]);
      if (!directed.insert(key).second) ++repeats;
    }
  }
  EXPECT_EQ(degenerate, 0u);
  EXPECT_LT(repeats, 3 * m.triangles.size() / 1000) << repeats << " repeated directed edges";
}

TEST(RealMeshes, BeastPolygons) {
  POLYCHROME_REQUIRE_SHARED(path, "meshes/beast.obj");
  const auto t0 = std::chrono::steady_clock::now();
  const Mesh m = read_mesh(path);
  std::printf("[ beast.obj ] %d vertices, %d faces, loaded in %.1f ms\n", m.num_vertices(), m.num_faces(), ms_since(t0));
  EXPECT_EQ(m.num_vertices(), 32311);
  EXPECT_EQ(m.num_faces(), 32364);
  expect_indices_in_range(m);
  // Faces of 3..6 corners (counted from the file with awk: 124, 32228, 10, 2); a fan gives n - 2 triangles.
  std::map<int, int> sizes;
  for (int f = 0; f < m.num_faces(); ++f) ++sizes[m.face_size(f)];
  EXPECT_EQ(sizes, (std::map<int, int>{{3, 124}, {4, 32228}, {5, 10}, {6, 2}}));
  EXPECT_EQ(m.num_triangles(), 124 + 2 * 32228 + 3 * 10 + 4 * 2);
}

TEST(RealMeshes, EveryObjAndPsbOffMatchesItsOwnCounts) {
  POLYCHROME_REQUIRE_SHARED(dir, "meshes");
  int checked = 0;
  // OBJ: the number of "v " and "f " lines, counted here with plain string search.
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".obj") continue;
    std::ifstream in(e.path());
    std::string line;
    int nv = 0, nf = 0;
    while (std::getline(in, line)) {
      if (line.rfind("v ", 0) == 0) ++nv;
      if (line.rfind("f ", 0) == 0) ++nf;
    }
    const Mesh m = read_mesh(e.path().string());
    EXPECT_EQ(m.num_vertices(), nv) << e.path();
    EXPECT_EQ(m.num_faces(), nf) << e.path();
    expect_indices_in_range(m);
    ++checked;
  }
  const std::string psb = test::shared_data("psb/off");
  if (!psb.empty())
    for (const auto& e : std::filesystem::directory_iterator(psb)) {
      if (e.path().extension() != ".off") continue;
      std::ifstream in(e.path());
      std::string keyword;
      int nv = 0, nf = 0;
      in >> keyword >> nv >> nf;
      const Mesh m = read_mesh(e.path().string());
      EXPECT_EQ(m.num_vertices(), nv) << e.path();
      EXPECT_EQ(m.num_faces(), nf) << e.path();
      expect_indices_in_range(m);
      ++checked;
    }
  EXPECT_GT(checked, 5);
}

TEST(RealMeshes, MillionFacePlyRoundTrip) {
  // 708 × 708 cells, two triangles each: 1,002,528 triangles.
  const Mesh m = test::height_field(708, 708, 1.0, 1.0, [](double x, double y) { return x * y; });
  ASSERT_GT(m.num_faces(), 1000000);
  const std::string path = test::temp_dir() + "/million.ply";
  auto t0 = std::chrono::steady_clock::now();
  write_mesh(path, m);
  const double write_ms = ms_since(t0);
  t0 = std::chrono::steady_clock::now();
  const Mesh r = read_mesh(path);
  std::printf("[ million.ply ] %d faces: written in %.1f ms, read in %.1f ms\n", r.num_faces(), write_ms, ms_since(t0));
  ASSERT_EQ(r.num_faces(), m.num_faces());
  EXPECT_EQ(r.face_vertices, m.face_vertices);
  ASSERT_EQ(r.num_vertices(), m.num_vertices());
  for (int v = 0; v < m.num_vertices(); v += 997)
    EXPECT_EQ(r.positions[v].cast<float>(), m.positions[v].cast<float>());
}
