// crisp_borders: known answers on flat grids (linear probability fields, whose borders are
// straight lines), the propagation on a strip, and invariants on a real closed mesh.
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "polychrome/error.h"
#include "polychrome/io/read_mesh.h"
#include "polychrome/propagation/colorizer.h"
#include "polychrome/regions/crisp_borders.h"
#include "polychrome/topology.h"
#include "test_support.h"

using namespace polychrome;

namespace {

/// P from per-label functions of the position (one row per vertex).
LabelProbabilities field(const Mesh& m, int K, const std::function<double(const Vec3&, int)>& f) {
  LabelProbabilities p;
  p.num_labels = K;
  p.colored.assign(m.num_vertices(), 1);
  for (const Vec3& x : m.positions)
    for (int k = 0; k < K; ++k) p.p.push_back(f(x, k));
  return p;
}

double area(const Mesh& m, const Tri& t) {
  return 0.5 * (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]).norm();
}

double total_area(const Mesh& m) {
  double a = 0;
  for (const Tri& t : m.triangles) a += area(m, t);
  return a;
}

/// Every output triangle of label k: P_k is the largest at its three vertices (within tol).
void expect_vertices_agree(const CrispMesh& c, double tol) {
  const int K = c.num_labels;
  for (size_t t = 0; t < c.mesh.triangles.size(); ++t) {
    const int k = c.triangle_labels[t];
    ASSERT_GE(k, 0);
    for (int v : c.mesh.triangles[t]) {
      const double* row = &c.vertex_probabilities[static_cast<size_t>(v) * K];
      EXPECT_GE(row[k], *std::max_element(row, row + K) - tol) << "triangle " << t << " vertex " << v;
    }
  }
}

struct EdgeUse {
  int directed = 0, reversed = 0;
};

/// Every undirected edge has exactly two faces, using it once in each direction.
void expect_closed_oriented_manifold(const Mesh& m) {
  std::map<std::pair<int, int>, EdgeUse> edges;
  for (const Tri& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      ASSERT_NE(a, b);
      if (a < b) ++edges[{a, b}].directed;
      else ++edges[{b, a}].reversed;
    }
  int bad = 0;
  for (const auto& [e, u] : edges) bad += (u.directed == 1 && u.reversed == 1) ? 0 : 1;
  EXPECT_EQ(bad, 0) << "edges without exactly one face on each side";
}

int euler_characteristic(const Mesh& m) {
  std::set<std::pair<int, int>> edges;
  std::set<int> used;
  for (const Tri& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      edges.insert(std::minmax(t[k], t[(k + 1) % 3]));
      used.insert(t[k]);
    }
  return static_cast<int>(used.size()) - static_cast<int>(edges.size()) + m.num_triangles();
}

}  // namespace

TEST(CrispBorders, TwoLabelRampIsCutExactlyWhereItCrossesOneHalf) {
  // P_0 = 0.5 + 0.1 (x − x0), P_1 = 1 − P_0 on a flat 7 × 3 grid: the border is the line x = x0.
  const double x0 = 3.37;
  Mesh m = test::height_field(7, 3, 7.0, 3.0, [](double, double) { return 0.0; });
  LabelProbabilities p = field(m, 2, [&](const Vec3& x, int k) {
    const double p0 = 0.5 + 0.1 * (x.x() - x0);
    return k == 0 ? p0 : 1.0 - p0;
  });
  CrispMesh c = crisp_borders(m, p);
  ASSERT_EQ(c.num_input_vertices, m.num_vertices());
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_EQ(c.mesh.positions[v], m.positions[v]);
  ASSERT_GT(c.mesh.num_vertices(), m.num_vertices());
  for (int v = m.num_vertices(); v < c.mesh.num_vertices(); ++v) {
    EXPECT_NEAR(c.mesh.positions[v].x(), x0, 1e-12) << "cut vertex " << v;
    EXPECT_NEAR(c.vertex_probabilities[2 * v], 0.5, 1e-12);
  }
  for (size_t t = 0; t < c.mesh.triangles.size(); ++t) {
    const Tri& tri = c.mesh.triangles[t];
    const double cx = (c.mesh.positions[tri[0]].x() + c.mesh.positions[tri[1]].x() + c.mesh.positions[tri[2]].x()) / 3;
    EXPECT_EQ(c.triangle_labels[t], cx > x0 ? 0 : 1) << "triangle " << t;
  }
  expect_vertices_agree(c, 1e-12);
  EXPECT_NEAR(total_area(c.mesh), total_area(m), 1e-12);
  // The crisp border is the straight segment x = x0 across the strip: length 3.
  EXPECT_NEAR(region_border_length(c.mesh, c.triangle_labels), 3.0, 1e-12);
  // Whole-face labels follow the cells' edges: a staircase that is longer.
  std::vector<int> face_labels;
  for (const Tri& t : m.triangles) {
    double mean0 = 0;
    for (int v : t) mean0 += p.p[2 * v] / 3;
    face_labels.push_back(mean0 >= 0.5 ? 0 : 1);
  }
  EXPECT_GT(region_border_length(m, face_labels), 3.0 * 1.2);
  // Output sorted by label, each region one contiguous range.
  EXPECT_TRUE(std::is_sorted(c.triangle_labels.begin(), c.triangle_labels.end()));
}

TEST(CrispBorders, CutPointsNearAVertexSnapToIt) {
  // The border crosses each horizontal edge 5% of the way from x = 3 (within snap 0.1).
  const double x0 = 3.05;
  Mesh m = test::height_field(7, 1, 7.0, 1.0, [](double, double) { return 0.0; });
  LabelProbabilities p = field(m, 2, [&](const Vec3& x, int k) {
    const double p0 = 0.5 + 0.1 * (x.x() - x0);
    return k == 0 ? p0 : 1.0 - p0;
  });
  CrispMesh c = crisp_borders(m, p);
  // The vertical edge x = 3 becomes the border: no new vertex, no triangle cut.
  EXPECT_EQ(c.mesh.num_vertices(), m.num_vertices());
  EXPECT_NEAR(region_border_length(c.mesh, c.triangle_labels), 1.0, 1e-12);
  for (size_t t = 0; t < c.mesh.triangles.size(); ++t) EXPECT_GE(area(c.mesh, c.mesh.triangles[t]), 0.01 * 0.5 - 1e-15);
}

TEST(CrispBorders, ThreeRegionsMeetAtTheTriplePoint) {
  // Three linear fields on a flat grid: the borders are three straight lines meeting at the
  // point where P_0 = P_1 = P_2.
  Mesh m = test::height_field(9, 9, 1.0, 1.0, [](double, double) { return 0.0; });
  const auto f = [](const Vec3& x, int k) {
    if (k == 0) return x.x();
    if (k == 1) return 0.8 * x.y() + 0.05;
    return 0.7 - 0.5 * x.x() - 0.5 * x.y();
  };
  // Triple point: x = 0.8 y + 0.05 and x = 0.7 − 0.5 x − 0.5 y.
  // → 1.5 x + 0.5 y = 0.7, x − 0.8 y = 0.05 → y = (0.7 − 0.075) / 1.7, x = 0.8 y + 0.05.
  const double ty = (0.7 - 0.075) / 1.7, tx = 0.8 * ty + 0.05;
  LabelProbabilities p = field(m, 3, f);
  CrispMesh c = crisp_borders(m, p, CrispOptions{1e-6});
  double nearest = 1e9;
  for (int v = m.num_vertices(); v < c.mesh.num_vertices(); ++v)
    nearest = std::min(nearest, (c.mesh.positions[v] - Vec3(tx, ty, 0)).norm());
  EXPECT_LT(nearest, 1e-12) << "no vertex at the triple point (" << tx << ", " << ty << ")";
  // Every cut vertex lies on a border: its two leading labels are equal.
  for (int v = m.num_vertices(); v < c.mesh.num_vertices(); ++v) {
    std::vector<double> row(&c.vertex_probabilities[3 * v], &c.vertex_probabilities[3 * v] + 3);
    std::sort(row.begin(), row.end());
    EXPECT_NEAR(row[2], row[1], 1e-12) << "vertex " << v;
  }
  expect_vertices_agree(c, 1e-12);
  std::set<int> labels(c.triangle_labels.begin(), c.triangle_labels.end());
  EXPECT_EQ(labels, (std::set<int>{0, 1, 2}));
  EXPECT_NEAR(total_area(c.mesh), 1.0, 1e-12);
  // With the default snapping the junction stays inside its triangle and nothing is a sliver.
  CrispMesh d = crisp_borders(m, p);
  for (size_t t = 0; t < d.mesh.triangles.size(); ++t)
    EXPECT_GE(area(d.mesh, d.mesh.triangles[t]), 0.01 * area(m, m.triangles[d.source_triangle[t]]) * (1 - 1e-9));
  EXPECT_NEAR(total_area(d.mesh), 1.0, 1e-12);
}

TEST(CrispBorders, StripWithTwoStrokesIsCutWhereThePropagationCrossesOneHalf) {
  Mesh m = test::strip(9);
  ColorizerOptions o;
  o.method = Method::Basic;
  Colorizer col(m, o);
  Scribbles s;
  for (int end = 0; end < 2; ++end) {
    Stroke st;
    st.color = end == 0 ? "#ff0000" : "#0000ff";
    st.rgb = end == 0 ? Vec3(1, 0, 0) : Vec3(0, 0, 1);
    for (int v = 0; v < m.num_vertices(); ++v)
      if (m.positions[v].x() == (end == 0 ? 0.0 : 9.0)) {
        ScribblePoint q;
        q.kind = ScribblePoint::Kind::Vertex;
        q.vertex = v;
        st.points.push_back(q);
      }
    s.strokes.push_back(st);
  }
  Coloring col_out = col.colorize(s);
  const LabelProbabilities& p = col.last_probabilities();
  CrispMesh c = crisp_borders(m, p);
  ASSERT_GT(c.mesh.num_vertices(), m.num_vertices());
  // Each cut vertex sits on an input edge at the point where the interpolated P_0 is 1/2.
  for (int v = m.num_vertices(); v < c.mesh.num_vertices(); ++v) {
    EXPECT_NEAR(c.vertex_probabilities[2 * v], 0.5, 1e-9) << "vertex " << v;
    bool on_edge = false;
    for (const Tri& t : m.triangles)
      for (int k = 0; k < 3; ++k) {
        const int a = t[k], b = t[(k + 1) % 3];
        const double pa = p.p[2 * a] - 0.5, pb = p.p[2 * b] - 0.5;
        if (pa * pb >= 0) continue;
        const double u = pa / (pa - pb);
        on_edge = on_edge || (c.mesh.positions[v] - (m.positions[a] + u * (m.positions[b] - m.positions[a]))).norm() < 1e-9;
      }
    EXPECT_TRUE(on_edge) << "vertex " << v << " is not where an edge crosses 1/2";
  }
  // By the strip's point symmetry the border passes through its centre (4.5, 0.5).
  double d = 1e9;
  for (int v = m.num_vertices(); v < c.mesh.num_vertices(); ++v) d = std::min(d, std::abs(c.mesh.positions[v].x() - 4.5));
  EXPECT_LT(d, 0.5);
  expect_vertices_agree(c, 1e-9);
  EXPECT_EQ(col_out.face_labels.size(), static_cast<size_t>(m.num_faces()));
}

TEST(CrispBorders, RealClosedMeshStaysAClosedManifoldWithTheSameArea) {
  POLYCHROME_REQUIRE_SHARED(path, "meshes/spot.obj");
  Mesh m = read_mesh(path);
  expect_closed_oriented_manifold(m);
  // Four labels from smooth fields (softmax of distances to four points): many borders and
  // junctions, none aligned with the triangulation.
  const Vec3 lo = m.positions[0];
  Vec3 mn = lo, mx = lo;
  for (const Vec3& x : m.positions) mn = mn.cwiseMin(x), mx = mx.cwiseMax(x);
  const std::array<Vec3, 4> seeds{mn, mx, Vec3(mn.x(), mx.y(), mn.z()), Vec3(mx.x(), mn.y(), mx.z())};
  const double scale = (mx - mn).norm();
  LabelProbabilities p = field(m, 4, [&](const Vec3& x, int k) {
    double z = 0, e[4];
    for (int j = 0; j < 4; ++j) z += e[j] = std::exp(-4.0 * (x - seeds[j]).norm() / scale);
    return e[k] / z;
  });
  CrispMesh c = crisp_borders(m, p);
  ASSERT_GT(c.cut_triangles, 100);
  for (int v = 0; v < m.num_vertices(); ++v) ASSERT_EQ(c.mesh.positions[v], m.positions[v]);
  expect_closed_oriented_manifold(c.mesh);
  EXPECT_EQ(euler_characteristic(c.mesh), euler_characteristic(m));
  EXPECT_NEAR(total_area(c.mesh), total_area(m), 1e-9 * total_area(m));
  double min_ratio = 1e9;
  for (size_t t = 0; t < c.mesh.triangles.size(); ++t)
    min_ratio = std::min(min_ratio, area(c.mesh, c.mesh.triangles[t]) / area(m, m.triangles[c.source_triangle[t]]));
  EXPECT_GE(min_ratio, 0.01 * (1 - 1e-9));
  // Labels agree with the field: at every output triangle's centroid its label leads (up to
  // the documented snapping), by area ≥ 99%.
  double agree = 0, all = 0;
  for (size_t t = 0; t < c.mesh.triangles.size(); ++t) {
    const Tri& tri = c.mesh.triangles[t];
    double row[4] = {0, 0, 0, 0};
    for (int v : tri)
      for (int k = 0; k < 4; ++k) row[k] += c.vertex_probabilities[4 * v + k] / 3;
    const double a = area(c.mesh, tri);
    all += a;
    if (std::max_element(row, row + 4) - row == c.triangle_labels[t]) agree += a;
  }
  EXPECT_GT(agree / all, 0.99);
  // With snapping (almost) off the cut mesh is still closed and manifold.
  CrispMesh exact = crisp_borders(m, p, CrispOptions{1e-9});
  expect_closed_oriented_manifold(exact.mesh);
  EXPECT_EQ(euler_characteristic(exact.mesh), euler_characteristic(m));
}

TEST(CrispBorders, RefusesMismatchedProbabilities) {
  Mesh m = test::strip(2);
  LabelProbabilities p;
  p.num_labels = 2;
  p.p.assign(3, 0.5);
  p.colored.assign(m.num_vertices(), 1);
  EXPECT_THROW(crisp_borders(m, p), InputError);
}
