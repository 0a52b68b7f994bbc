// The border cost in the cut's crease metric (propagation/border_cost) on height fields of 10 × 4
// unit cells (area 40): a flat plate's border costs its length / sqrt(area); one on a concave
// kink costs less than one on a convex kink of the same angle, which costs less than one on the
// flat. And the choice it makes (ColorizerOptions::border_choice) on PSB 62, the airplane whose
// fuselage label, with one stroke per human segment, takes a band of the wings' (README,
// "Choosing among variants per mesh").
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "polychrome/error.h"
#include "polychrome/io/read_mesh.h"
#include "polychrome/propagation/border_cost.h"
#include "polychrome/propagation/colorizer.h"
#include "polychrome/scribbles.h"
#include "test_support.h"

using namespace polychrome;

namespace {

ConcavityOptions cut_crease() { return BorderChoiceOptions{}.crease; }

/// Face labels 0 left of x = c, 1 right of it (cells of the 10 × 4 height field).
std::vector<int> split_at(const Mesh& m, double c) {
  std::vector<int> labels(m.num_faces());
  for (int t = 0; t < m.num_triangles(); ++t) {
    double x = 0;
    for (int v : m.triangles[t]) x += m.positions[v].x() / 3;
    labels[m.triangle_face[t]] = x < c ? 0 : 1;
  }
  return labels;
}

TEST(BorderCost, FlatPlateCostsItsBorderLength) {
  const Mesh m = test::height_field(10, 4, 10.0, 4.0, [](double, double) { return 0.0; });
  const Topology topo = build_topology(m);
  // No crease anywhere: every edge's factor is 1, the border x = 3 is 4 unit edges.
  EXPECT_NEAR(border_crease_cost(m, topo, split_at(m, 3.0), cut_crease()), 4.0 / std::sqrt(40.0), 1e-12);
  EXPECT_EQ(border_crease_cost(m, topo, std::vector<int>(m.num_faces(), 2), cut_crease()), 0.0);
  // Two borders (x = 3 and x = 7) cost twice one.
  std::vector<int> three = split_at(m, 3.0);
  const std::vector<int> right = split_at(m, 7.0);
  for (size_t f = 0; f < three.size(); ++f) three[f] += right[f];
  EXPECT_NEAR(border_crease_cost(m, topo, three, cut_crease()), 8.0 / std::sqrt(40.0), 1e-12);
}

TEST(BorderCost, ConcaveKinkIsCheaperThanConvexThanFlat) {
  // Down to a concave kink at x = 3 (a valley seen from +z), flat, then down over a convex kink
  // at x = 7 (a ridge): the same angle at both.
  const Mesh m = test::height_field(10, 4, 10.0, 4.0, [](double x, double) {
    return 0.5 * std::max(0.0, 3.0 - x) - 0.5 * std::max(0.0, x - 7.0);
  });
  const Topology topo = build_topology(m);
  const double concave = border_crease_cost(m, topo, split_at(m, 3.0), cut_crease());
  const double convex = border_crease_cost(m, topo, split_at(m, 7.0), cut_crease());
  const double flat = border_crease_cost(m, topo, split_at(m, 5.0), cut_crease());
  // Area: 4 × (4 flat + 6 sloped × sqrt(1 + 0.5²)); the flat border's edges keep factor 1.
  EXPECT_NEAR(flat, 4.0 / std::sqrt(16.0 + 24.0 * std::sqrt(1.25)), 1e-9);
  EXPECT_LT(concave, convex);
  EXPECT_LT(convex, 0.5 * flat);
  EXPECT_GT(concave, 0.0);
}

TEST(BorderCost, RejectsLabelsNotOnePerFace) {
  const Mesh m = test::height_field(2, 2, 2.0, 2.0, [](double, double) { return 0.0; });
  const Topology topo = build_topology(m);
  EXPECT_THROW(border_crease_cost(m, topo, std::vector<int>(3, 0), cut_crease()), InputError);
  ColorizerOptions o;
  o.border_choice.compensation = {-1.0};
  EXPECT_THROW(check_options(o), InputError);
}

TEST(BorderChoice, PsbAirplane62TakesTheCheaperReading) {
  // One stroke per human segment, as ../shared/tools/psb_eval.py draws them; the score is its
  // own: the area-weighted share of faces labeled as the human did.
  const std::string mesh_path = test::shared_data("psb/off/62.off");
  const std::string tools = std::string(POLYCHROME_SHARED_DIR) + "/tools";
  if (mesh_path.empty() || !test::file_exists(tools + "/psb_eval.py"))
    GTEST_SKIP() << "../shared/data/psb (PSB mesh 62) or ../shared/tools is absent";
  const std::string dir = test::temp_dir();
  const std::string cmd = "/usr/bin/python3 -c \"import sys, json; sys.path.insert(0, '" + tools +
                          "'); import psb_eval as p; d = '" + test::shared_data("psb") +
                          "'; V, F = p.read_off(d + '/off/62.off'); gt = p.read_labels(p.first_seg(d, 62), len(F)); "
                          "js, labels = p.scribble_json(p.make_strokes(V, F, gt)); json.dump(js, open('" +
                          dir + "/62.json', 'w')); open('" + dir +
                          "/labels.txt', 'w').write(' '.join(map(str, labels))); open('" + dir +
                          "/truth.txt', 'w').write(' '.join(map(str, gt)))\"";
  if (test::run(cmd) != 0) GTEST_SKIP() << "psb_eval.py could not make the strokes (python3-numpy/scipy missing?)";
  const Mesh mesh = read_mesh(mesh_path);
  const Topology topo = build_topology(mesh);
  const Scribbles s = read_scribbles(dir + "/62.json");
  const std::vector<int> human = test::read_ints(dir + "/labels.txt"), truth = test::read_ints(dir + "/truth.txt");
  ASSERT_EQ(static_cast<int>(truth.size()), mesh.num_faces());
  std::vector<double> area(mesh.num_faces(), 0.0);
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    const Tri& x = mesh.triangles[t];
    area[mesh.triangle_face[t]] +=
        0.5 * (mesh.positions[x[1]] - mesh.positions[x[0]]).cross(mesh.positions[x[2]] - mesh.positions[x[0]]).norm();
  }
  auto score = [&](const std::vector<int>& labels) {
    double ok = 0, all = 0;
    for (int f = 0; f < mesh.num_faces(); ++f) {
      if (std::find(human.begin(), human.end(), truth[f]) == human.end()) continue;
      all += area[f];
      if (labels[f] >= 0 && human[labels[f]] == truth[f]) ok += area[f];
    }
    return ok / all;
  };
  auto run = [&](double compensation, const std::vector<double>& choice) {
    ColorizerOptions o;
    o.distance_compensation.strength = compensation;
    o.border_choice.compensation = choice;
    Colorizer c(mesh, o);
    return c.colorize(s).face_labels;
  };
  const std::vector<int> plain = run(0, {}), compensated = run(1, {}), chosen = run(0, {1.0});
  const double cost_plain = border_crease_cost(mesh, topo, plain, cut_crease());
  const double cost_compensated = border_crease_cost(mesh, topo, compensated, cut_crease());
  // The compensated reading's borders are cheaper here, so the choice takes it, and it is the
  // better one: the fuselage's border moves to the wing roots.
  ASSERT_LT(cost_compensated, cost_plain);
  EXPECT_EQ(chosen, compensated);
  EXPECT_GT(score(chosen), score(plain) + 0.02);
}

}  // namespace
