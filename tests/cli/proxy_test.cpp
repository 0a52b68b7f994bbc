// End-to-end runs of `polychrome colorize --proxy` on a real scan: the proxy path's labels
// agree with the full-resolution solve on most of the area, and the output keeps the input's
// vertices and faces.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "polychrome/io/read_mesh.h"
#include "polychrome/topology.h"
#include "test_support.h"

using namespace polychrome;
using polychrome::test::read_ints;
namespace fs = std::filesystem;

namespace {

double face_area(const Mesh& m, int f) {
  double a = 0;
  const int* v = &m.face_vertices[m.face_offsets[f]];
  for (int k = 1; k + 1 < m.face_size(f); ++k)
    a += 0.5 * (m.positions[v[k]] - m.positions[v[0]]).cross(m.positions[v[k + 1]] - m.positions[v[0]]).norm();
  return a;
}

/// Six strokes, one per extreme of the bounding box (±x, ±y, ±z): vertex paths from the extreme
/// vertex toward the centre, a tenth of the diagonal long, six colors.
std::string extreme_strokes(const Mesh& m) {
  const char* colors[] = {"#ff0000", "#00ff00", "#0000ff", "#ffff00", "#00ffff", "#ff00ff"};
  const Topology topo = build_topology(m);
  Vec3 centre = Vec3::Zero();
  for (const Vec3& p : m.positions) centre += p / m.num_vertices();
  const double length = 0.1 * bounding_box_diagonal(m);
  nlohmann::json strokes = nlohmann::json::array();
  for (int axis = 0; axis < 3; ++axis)
    for (int sign = -1; sign <= 1; sign += 2) {
      int v = 0;
      for (int w = 1; w < m.num_vertices(); ++w)
        if (sign * m.positions[w][axis] > sign * m.positions[v][axis]) v = w;
      nlohmann::json points = nlohmann::json::array();
      for (double walked = 0; walked < length && points.size() < 1000;) {
        points.push_back({{"vertex", v}});
        int next = -1;  // the neighbour closest to the centre
        for (int i = topo.ring_offset[v]; i < topo.ring_offset[v + 1]; ++i)
          if (next < 0 || (m.positions[topo.ring_vertex[i]] - centre).norm() < (m.positions[next] - centre).norm())
            next = topo.ring_vertex[i];
        if (next < 0 || (m.positions[next] - centre).norm() >= (m.positions[v] - centre).norm()) break;
        walked += (m.positions[next] - m.positions[v]).norm();
        v = next;
      }
      strokes.push_back({{"color", colors[2 * axis + (sign > 0)]}, {"points", points}});
    }
  return nlohmann::json{{"format", "polychrome-scribbles"}, {"version", 1}, {"strokes", strokes}}.dump();
}

/// colorize --proxy off against --proxy 0.25 (with and without the band), `extra` options on all three.
void expect_proxy_agrees_with_full_solve(const std::string& path, const std::string& extra) {
  const std::string dir = test::temp_dir();
  const Mesh m = read_mesh(path);
  test::write_text(dir + "/s.json", extreme_strokes(m));
  std::string out;
  const std::string base = test::binary() + " colorize -q '" + path + "' -s '" + dir + "/s.json' --no-cache " + extra + " ";
  ASSERT_EQ(test::run(base + "--proxy off -o " + dir + "/full.ply --face-labels " + dir + "/full.seg", &out), 0) << out;
  ASSERT_EQ(test::run(base + "--proxy 0.25 -o " + dir + "/proxy.ply --face-labels " + dir + "/proxy.seg --vertex-labels " +
                          dir + "/proxy.vseg --report " + dir + "/r.json",
                      &out),
            0)
      << out;
  const nlohmann::json report = nlohmann::json::parse(test::read_text(dir + "/r.json"));
  ASSERT_TRUE(report["proxy"].is_object());
  EXPECT_LE(report["proxy"]["faces"].get<int>(), m.num_faces() / 3);
  EXPECT_GT(report["proxy"]["band_vertices"].get<int>(), 0);

  ASSERT_EQ(test::run(base + "--proxy 0.25 --no-band -o " + dir + "/coarse.ply --face-labels " + dir + "/coarse.seg", &out), 0)
      << out;
  const std::vector<int> full = read_ints(dir + "/full.seg"), proxy = read_ints(dir + "/proxy.seg"),
                         coarse = read_ints(dir + "/coarse.seg");
  ASSERT_EQ(static_cast<int>(full.size()), m.num_faces());
  ASSERT_EQ(static_cast<int>(proxy.size()), m.num_faces());
  ASSERT_EQ(static_cast<int>(coarse.size()), m.num_faces());
  EXPECT_EQ(static_cast<int>(read_ints(dir + "/proxy.vseg").size()), m.num_vertices());
  double agree = 0, agree_coarse = 0, total = 0;
  for (int f = 0; f < m.num_faces(); ++f) {
    const double a = face_area(m, f);
    total += a;
    if (full[f] == proxy[f]) agree += a;
    if (full[f] == coarse[f]) agree_coarse += a;
  }
  // Measured 0.85 with the band, 0.80 without (these strokes leave weakly defined regions on the
  // bust: --basic agrees with the full method on 0.93). The band must not make it worse.
  EXPECT_GE(agree / total, 0.80) << "area agreement " << agree / total;
  EXPECT_GE(agree, agree_coarse) << "with the band " << agree / total << ", without " << agree_coarse / total;

  // The output mesh: the input's vertices (positions, order) and faces.
  const Mesh o = read_mesh(dir + "/proxy.ply");
  ASSERT_EQ(o.num_vertices(), m.num_vertices());
  ASSERT_EQ(o.num_faces(), m.num_faces());
  for (int v = 0; v < m.num_vertices(); ++v) ASSERT_LT((o.positions[v] - m.positions[v]).norm(), 1e-5) << "vertex " << v;
  ASSERT_EQ(o.face_vertices, m.face_vertices);
  std::error_code ec;
  fs::remove_all(dir, ec);
}

}  // namespace

TEST(CliProxy, LabelsAgreeWithTheFullSolveAndTheOutputKeepsTheInputOrder) {
  const std::string path = test::shared_data("meshes/nefertiti.obj");
  if (path.empty()) GTEST_SKIP() << "../shared/data/meshes/nefertiti.obj is absent";
  // Without the shape diameter (on by default): with it the agreement is 0.74 (0.81 without; the
  // diameters are the input's on all three paths), on strokes that leave a region weakly defined
  // (label 2 keeps a fifth of its area on the proxy; --shape-diameter alone moves 10% of the area
  // of the full solve). On the PSB dev set the proxy (0.25) gains from it as the full solve does:
  // 0.9306 → 0.9375 (full 0.9331 → 0.9455; README, "Quality, measured").
  expect_proxy_agrees_with_full_solve(path, "--shape-diameter 0");
}

TEST(CliProxy, RejectsABadProxyValue) {
  std::string out;
  EXPECT_EQ(test::run(test::binary() + " colorize --proxy many -o /tmp/x.ply", &out), 2) << out;
}
