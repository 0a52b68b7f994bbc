#include <cmath>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "polychrome/error.h"
#include "polychrome/propagation/label_propagation.h"
#include "test_support.h"

using namespace polychrome;

namespace {

PropagationWeights symmetric(const std::vector<double>& w) {
  PropagationWeights p;
  p.symmetric = true;
  p.edge = w;
  return p;
}

std::vector<double> random_weights(size_t n, unsigned seed, double lo = 0.01) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(lo, 1);
  std::vector<double> w(n);
  for (double& x : w) x = u(rng);
  return w;
}

/// Dense reference: Levin's system with identity rows for constrained vertices, k_ij row-normalized.
Eigen::MatrixXd dense_reference(const Topology& t, int n, const std::vector<double>& w, const std::vector<int>& cv,
                                const std::vector<int>& cl, int K) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n), B = Eigen::MatrixXd::Zero(n, K);
  std::vector<int> lab(n, -1);
  for (size_t q = 0; q < cv.size(); ++q) lab[cv[q]] = cl[q];
  for (int i = 0; i < n; ++i) {
    A(i, i) = 1;
    if (lab[i] >= 0) {
      B(i, lab[i]) = 1;
      continue;
    }
    double sum = 0;
    for (int r = t.ring_offset[i]; r < t.ring_offset[i + 1]; ++r) sum += w[t.ring_edge[r]];
    for (int r = t.ring_offset[i]; r < t.ring_offset[i + 1]; ++r) A(i, t.ring_vertex[r]) -= w[t.ring_edge[r]] / sum;
  }
  return A.fullPivLu().solve(B);
}

double max_diff(const LabelProbabilities& a, const LabelProbabilities& b) {
  double d = 0;
  for (size_t i = 0; i < a.p.size(); ++i) d = std::max(d, std::abs(a.p[i] - b.p[i]));
  return d;
}

}  // namespace

TEST(LabelPropagation, MatchesADenseSolveOfLevinsSystem) {
  Mesh m = test::icosphere(2);  // 162 vertices
  Topology t = build_topology(m);
  auto w = random_weights(t.edges.size(), 2);
  std::vector<int> cv = {0, 5, 17, 40, 41, 100}, cl = {0, 1, 2, 0, 1, 2};
  LabelPropagator lp(t, m.num_vertices(), symmetric(w));
  auto r = lp.solve(cv, cl, 3);
  Eigen::MatrixXd ref = dense_reference(t, m.num_vertices(), w, cv, cl, 3);
  for (int v = 0; v < m.num_vertices(); ++v)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(r.p[v * 3 + k], ref(v, k), 1e-10);
  EXPECT_EQ(r.uncolored, 0);
}

TEST(LabelPropagation, ConstrainedKeepTheirLabelRowsSumToOne) {
  Mesh m = test::torus(2, 0.5, 30, 12);
  Topology t = build_topology(m);
  LabelPropagator lp(t, m.num_vertices(), symmetric(random_weights(t.edges.size(), 3, 1e-6)));
  std::vector<int> cv = {3, 50, 51, 52, 200, 300}, cl = {0, 1, 1, 1, 2, 3};
  auto r = lp.solve(cv, cl, 4);
  for (size_t q = 0; q < cv.size(); ++q)
    for (int k = 0; k < 4; ++k) EXPECT_EQ(r.p[cv[q] * 4 + k], k == cl[q] ? 1.0 : 0.0);
  for (int v = 0; v < m.num_vertices(); ++v) {
    double sum = 0;
    for (int k = 0; k < 4; ++k) {
      EXPECT_GE(r.p[v * 4 + k], 0.0);
      EXPECT_LE(r.p[v * 4 + k], 1.0);
      sum += r.p[v * 4 + k];
    }
    EXPECT_NEAR(sum, 1.0, 1e-9);
  }
}

TEST(LabelPropagation, StripRampIsMonotoneAndAntisymmetric) {
  // Left end label 0, right end label 1 on a strip of 20 quads with uniform weights. The strip
  // is invariant under the half-turn (x, y) → (20 − x, 1 − y), which swaps the labels, so
  // P1(x, y) + P1(20 − x, 1 − y) = 1; and P1 increases along x on both rows.
  const int n = 20;
  Mesh m = test::strip(n);
  Topology t = build_topology(m);
  for (bool literal : {false, true}) {
    PropagationWeights w;
    if (literal) {
      w.symmetric = false;
      w.ring.resize(t.ring_vertex.size());
      for (int v = 0; v < m.num_vertices(); ++v)
        for (int r = t.ring_offset[v]; r < t.ring_offset[v + 1]; ++r) w.ring[r] = 1.0 / t.degree(v);
    } else {
      w = symmetric(std::vector<double>(t.edges.size(), 1.0));
    }
    LabelPropagator lp(t, m.num_vertices(), w);
    auto id = [&](int i, int j) { return j * (n + 1) + i; };
    auto r = lp.solve({id(0, 0), id(0, 1), id(n, 0), id(n, 1)}, {0, 0, 1, 1}, 2);
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < n; ++i) EXPECT_LT(r.p[id(i, j) * 2 + 1], r.p[id(i + 1, j) * 2 + 1]) << i << "," << j;
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i <= n; ++i) EXPECT_NEAR(r.p[id(i, j) * 2 + 1] + r.p[id(n - i, 1 - j) * 2 + 1], 1.0, 1e-10);
    EXPECT_NEAR(r.p[id(n / 2, 0) * 2 + 1] + r.p[id(n / 2, 1) * 2 + 1], 1.0, 1e-10);
  }
}

TEST(LabelPropagation, OneLabelGivesOneEverywhere) {
  Mesh m = test::icosphere(3);
  Topology t = build_topology(m);
  LabelPropagator lp(t, m.num_vertices(), symmetric(random_weights(t.edges.size(), 5)));
  auto r = lp.solve({7, 8, 9}, {0, 0, 0}, 1);
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_NEAR(r.p[v], 1.0, 1e-12);
}

TEST(LabelPropagation, ComponentWithoutScribbleIsUncolored) {
  Mesh a = test::strip(4), b = test::strip(3);
  Mesh m = a;
  const int off = a.num_vertices();
  for (const Vec3& p : b.positions) m.positions.push_back(p + Vec3(0, 5, 0));
  for (const Tri& tri : b.triangles) m.add_face({tri[0] + off, tri[1] + off, tri[2] + off});
  m.positions.push_back({9, 9, 9});  // an isolated vertex
  Topology t = build_topology(m);
  LabelPropagator lp(t, m.num_vertices(), symmetric(std::vector<double>(t.edges.size(), 1.0)));
  auto r = lp.solve({0, 9}, {0, 1}, 2);
  EXPECT_EQ(r.uncolored, b.num_vertices() + 1);
  for (int v = 0; v < m.num_vertices(); ++v) {
    EXPECT_EQ(r.colored[v], v < off);
    if (v >= off) {
      EXPECT_EQ(r.p[v * 2] + r.p[v * 2 + 1], 0.0);
    }
  }
  // A scribble on the isolated vertex colors it alone.
  auto r2 = lp.solve({0, m.num_vertices() - 1}, {0, 1}, 2);
  EXPECT_EQ(r2.uncolored, b.num_vertices());
  EXPECT_EQ(r2.p[(m.num_vertices() - 1) * 2 + 1], 1.0);
}

TEST(LabelPropagation, IncrementalEqualsFromScratch) {
  Mesh m = test::torus(2, 0.6, 80, 30);  // 2400 vertices
  Topology t = build_topology(m);
  auto w = random_weights(t.edges.size(), 6, 1e-4);
  auto stroke = [&](int i0, int len) {
    std::vector<int> s;
    for (int j = 0; j < len; ++j) s.push_back(((i0 + j) % 80) * 30 + (j * 7) % 30);
    return s;
  };
  std::vector<std::vector<int>> strokes = {stroke(0, 10), stroke(20, 12), stroke(40, 8), stroke(60, 10)};
  auto constraints = [&](const std::vector<int>& which, std::vector<int>* cv, std::vector<int>* cl) {
    cv->clear(), cl->clear();
    std::vector<int> lab(m.num_vertices(), -1);
    for (int s : which)
      for (int v : strokes[s]) lab[v] = s % 3;
    for (int v = 0; v < m.num_vertices(); ++v)
      if (lab[v] >= 0) cv->push_back(v), cl->push_back(lab[v]);
  };
  std::vector<int> cv, cl;
  LabelPropagator session(t, m.num_vertices(), symmetric(w));
  constraints({0, 1, 2}, &cv, &cl);
  auto first = session.solve(cv, cl, 3);
  EXPECT_FALSE(first.incremental);
  // Add a stroke (rows deleted from the factor).
  constraints({0, 1, 2, 3}, &cv, &cl);
  auto added = session.solve(cv, cl, 3);
  EXPECT_TRUE(added.incremental);
  LabelPropagator fresh(t, m.num_vertices(), symmetric(w));
  EXPECT_LT(max_diff(added, fresh.solve(cv, cl, 3)), 1e-9);
  // Remove another stroke (rows added back), then change a label only.
  constraints({0, 2, 3}, &cv, &cl);
  auto removed = session.solve(cv, cl, 3);
  EXPECT_TRUE(removed.incremental);
  LabelPropagator fresh2(t, m.num_vertices(), symmetric(w));
  EXPECT_LT(max_diff(removed, fresh2.solve(cv, cl, 3)), 1e-9);
  cl[0] = (cl[0] + 1) % 3;
  auto relabeled = session.solve(cv, cl, 3);
  LabelPropagator fresh3(t, m.num_vertices(), symmetric(w));
  EXPECT_LT(max_diff(relabeled, fresh3.solve(cv, cl, 3)), 1e-9);
  // Back to an earlier set: same result.
  constraints({0, 1, 2}, &cv, &cl);
  EXPECT_LT(max_diff(session.solve(cv, cl, 3), first), 1e-9);
  // Non-incremental option gives the same too.
  PropagationOptions o;
  o.incremental = false;
  LabelPropagator plain(t, m.num_vertices(), symmetric(w), o);
  constraints({1, 3}, &cv, &cl);
  auto a = plain.solve(cv, cl, 3);
  EXPECT_FALSE(a.incremental);
  EXPECT_LT(max_diff(a, session.solve(cv, cl, 3)), 1e-9);
}

TEST(LabelPropagation, PrefactoredFirstSolveIsAnExactUpdate) {
  // Two disjoint tori and an isolated vertex. prefactor() factorizes before any stroke; the first
  // solve — strokes on one torus only, the other left out — and the next ones must be updates that
  // equal from-scratch solves, with the unscribbled torus uncolored.
  Mesh a = test::torus(2, 0.6, 40, 20), b = test::torus(1, 0.3, 30, 15);
  std::vector<Vec3> p = a.positions;
  std::vector<Tri> tris = a.triangles;
  const int off = a.num_vertices();
  for (const Vec3& q : b.positions) p.push_back(q + Vec3(10, 0, 0));
  for (Tri tri : b.triangles) tris.push_back({tri[0] + off, tri[1] + off, tri[2] + off});
  p.push_back(Vec3(0, 9, 0));
  Mesh m = Mesh::from_triangles(p, tris);
  Topology t = build_topology(m);
  const int nv = m.num_vertices();
  auto w = random_weights(t.edges.size(), 11, 1e-3);
  PropagationOptions scratch;
  scratch.incremental = false;
  LabelPropagator session(t, nv, symmetric(w));
  EXPECT_GE(session.prefactor(), 0.0);
  std::vector<int> cv, cl, ids = {5, 9};
  for (int j = 0; j < 12; ++j) cv.push_back(j * 20 + 3), cl.push_back(0);       // torus a, label 5
  for (int j = 0; j < 12; ++j) cv.push_back(j * 20 + 400 + 11), cl.push_back(1);  // torus a, label 9
  auto first = session.solve(cv, cl, ids);
  EXPECT_TRUE(first.incremental);
  auto ref = LabelPropagator(t, nv, symmetric(w), scratch).solve(cv, cl, ids);
  EXPECT_LT(max_diff(first, ref), 1e-9);
  EXPECT_EQ(first.colored, ref.colored);
  EXPECT_EQ(first.uncolored, b.num_vertices() + 1);
  for (int v = off; v < nv; ++v) EXPECT_EQ(first.colored[v], 0);
  // A stroke on the second torus now: its component joins, again an update.
  for (int j = 0; j < 8; ++j) cv.push_back(off + j * 15), cl.push_back(1);
  auto second = session.solve(cv, cl, ids);
  auto ref2 = LabelPropagator(t, nv, symmetric(w), scratch).solve(cv, cl, ids);
  EXPECT_LT(max_diff(second, ref2), 1e-9);
  EXPECT_EQ(second.colored, ref2.colored);
  EXPECT_EQ(second.uncolored, 1);
  // rebase(): the base becomes the last update's constraints; the next stroke changes only its rows.
  EXPECT_GT(session.rebase(), 0.0);
  EXPECT_EQ(session.rebase(), 0.0);  // nothing left to do
  for (int j = 0; j < 5; ++j) cv.push_back(j * 20 + 200 + 7), cl.push_back(0);
  auto third = session.solve(cv, cl, ids);
  EXPECT_TRUE(third.incremental);
  EXPECT_EQ(third.changed_rows, 5);
  EXPECT_LT(max_diff(third, LabelPropagator(t, nv, symmetric(w), scratch).solve(cv, cl, ids)), 1e-9);
}

TEST(LabelPropagation, LiteralSingularSystemIsReportedOrSolved) {
  // Each vertex puts (almost) all its weight on one neighbour that points back: 2-cycles the
  // walk can never leave. Either the trapped vertices are left uncolored, or a SolverError says why.
  Mesh m = test::strip(10);
  Topology t = build_topology(m);
  PropagationWeights w;
  w.symmetric = false;
  w.ring.assign(t.ring_vertex.size(), 0.0);
  for (int v = 0; v < m.num_vertices(); ++v) {
    // pair v with its partner across the strip (v ± 11) with weight 1 − δ, the rest δ.
    const int partner = v < 11 ? v + 11 : v - 11;
    const int deg = t.degree(v);
    for (int r = t.ring_offset[v]; r < t.ring_offset[v + 1]; ++r)
      w.ring[r] = t.ring_vertex[r] == partner ? 1.0 - 1e-300 * (deg - 1) : 1e-300;
  }
  LabelPropagator lp(t, m.num_vertices(), w);
  try {
    auto r = lp.solve({0, 10}, {0, 1}, 2);
    // Only the pairs of the scribbled vertices can reach a scribble.
    EXPECT_GT(r.uncolored, 0);
    for (int v = 0; v < m.num_vertices(); ++v) {
      double sum = 0;
      for (int k = 0; k < 2; ++k) sum += r.p[v * 2 + k];
      EXPECT_NEAR(sum, r.colored[v] ? 1.0 : 0.0, 1e-9);
    }
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("singular"), std::string::npos);
  }
  // Ill-conditioned but not exactly trapped (δ = 1e-15 leaks): must not return garbage.
  for (int v = 0; v < m.num_vertices(); ++v) {
    const int partner = v < 11 ? v + 11 : v - 11;
    for (int r = t.ring_offset[v]; r < t.ring_offset[v + 1]; ++r)
      w.ring[r] = t.ring_vertex[r] == partner ? 1.0 - 1e-15 * (t.degree(v) - 1) : 1e-15;
  }
  PropagationOptions o;
  o.literal_zero = 0;
  LabelPropagator lp2(t, m.num_vertices(), w, o);
  try {
    auto r = lp2.solve({0, 10}, {0, 1}, 2);
    for (int v = 0; v < m.num_vertices(); ++v) {
      double sum = 0;
      for (int k = 0; k < 2; ++k) sum += r.p[v * 2 + k];
      EXPECT_NEAR(sum, r.colored[v] ? 1.0 : 0.0, 1e-6);
    }
  } catch (const SolverError&) {
  }
}

TEST(LabelPropagation, LiteralMatchesDenseReference) {
  Mesh m = test::icosphere(2);
  Topology t = build_topology(m);
  PropagationWeights w;
  w.symmetric = false;
  w.ring = random_weights(t.ring_vertex.size(), 8, 0.05);
  for (int v = 0; v < m.num_vertices(); ++v) {
    double s = 0;
    for (int r = t.ring_offset[v]; r < t.ring_offset[v + 1]; ++r) s += w.ring[r];
    for (int r = t.ring_offset[v]; r < t.ring_offset[v + 1]; ++r) w.ring[r] /= s;
  }
  std::vector<int> cv = {1, 30, 90}, cl = {0, 1, 1};
  LabelPropagator lp(t, m.num_vertices(), w);
  auto r = lp.solve(cv, cl, 2);
  // Dense reference with the same non-symmetric k.
  const int n = m.num_vertices();
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(n, n), B = Eigen::MatrixXd::Zero(n, 2);
  std::vector<int> lab(n, -1);
  for (size_t q = 0; q < cv.size(); ++q) lab[cv[q]] = cl[q], B(cv[q], cl[q]) = 1;
  for (int i = 0; i < n; ++i)
    if (lab[i] < 0)
      for (int r = t.ring_offset[i]; r < t.ring_offset[i + 1]; ++r) A(i, t.ring_vertex[r]) -= w.ring[r];
  Eigen::MatrixXd X = A.fullPivLu().solve(B);
  for (int v = 0; v < n; ++v)
    for (int k = 0; k < 2; ++k) EXPECT_NEAR(r.p[v * 2 + k], X(v, k), 1e-10);
}

TEST(LabelPropagation, RejectsBadInput) {
  Mesh m = test::strip(2);
  Topology t = build_topology(m);
  EXPECT_THROW(LabelPropagator(t, m.num_vertices(), symmetric({1.0})), InputError);
  std::vector<double> w(t.edges.size(), 1.0);
  w[1] = -1;
  EXPECT_THROW(LabelPropagator(t, m.num_vertices(), symmetric(w)), InputError);
  w[1] = std::nan("");
  EXPECT_THROW(LabelPropagator(t, m.num_vertices(), symmetric(w)), InputError);
  LabelPropagator lp(t, m.num_vertices(), symmetric(std::vector<double>(t.edges.size(), 1.0)));
  EXPECT_THROW(lp.solve({0}, {2}, 2), InputError);
  EXPECT_THROW(lp.solve({99}, {0}, 1), InputError);
  EXPECT_THROW(lp.solve({1, 1}, {0, 0}, 1), InputError);
  EXPECT_THROW(lp.solve({1}, {0, 0}, 1), InputError);
  auto none = lp.solve({}, {}, 0);
  EXPECT_EQ(none.uncolored, m.num_vertices());
}

TEST(LabelPropagation, IncrementalWithLabelsAppearingAndDisappearing) {
  Mesh m = test::icosphere(4);  // 2562 vertices
  Topology t = build_topology(m);
  auto w = random_weights(t.edges.size(), 12, 1e-3);
  LabelPropagator session(t, m.num_vertices(), symmetric(w));
  // ids name the labels: 10 = red, 20 = green, 30 = blue.
  auto r0 = session.solve({1, 2, 3, 500, 501, 1500}, {0, 0, 0, 1, 1, 0}, std::vector<int>{10, 20});
  EXPECT_FALSE(r0.incremental);
  // Red disappears (its vertices removed), blue appears; the columns are now (green, blue).
  std::vector<int> cv = {500, 501, 900, 901, 902, 1500}, cl = {0, 0, 1, 1, 1, 1};
  auto r1 = session.solve(cv, cl, std::vector<int>{20, 30});
  EXPECT_TRUE(r1.incremental);
  LabelPropagator fresh(t, m.num_vertices(), symmetric(w));
  EXPECT_LT(max_diff(r1, fresh.solve(cv, cl, 2)), 1e-9);
  // Too many changes for the capacitance update: a refactorization, same answer.
  PropagationOptions o;
  o.max_incremental_rows = 2;
  LabelPropagator small(t, m.num_vertices(), symmetric(w), o);
  small.solve({1, 2, 3}, {0, 0, 0}, 1);
  auto r2 = small.solve({1, 2, 3, 4, 5, 6, 7}, {0, 0, 0, 0, 0, 0, 0}, 1);
  EXPECT_FALSE(r2.incremental);
  auto r3 = small.solve({1, 2, 3, 4, 5, 6}, {0, 0, 0, 0, 0, 0}, 1);
  EXPECT_TRUE(r3.incremental);
  EXPECT_THROW(session.solve({1}, {0}, std::vector<int>{4, 4}), InputError);
}

TEST(LabelPropagation, ChangeTooLargeForAnUpdateIsApproximateThenExact) {
  // 10 strokes of 61 vertices as the first solve after prefactor(), then one stroke of 700: both
  // beyond max_incremental_rows (600). The first answer is approximate (no refactorization):
  // every stroke vertex holds its label; rebase() computes the exact result, which the same
  // solve() then returns, equal to a from-scratch solve.
  Mesh m = test::torus(2, 0.6, 120, 60);
  Topology t = build_topology(m);
  const int nv = m.num_vertices();
  const auto w = random_weights(t.edges.size(), 5, 1e-3);
  PropagationOptions scratch, opts;
  scratch.incremental = false;
  opts.max_incremental_cost = 1e9;  // only the row limit (on a mesh this small a factorization costs less)
  opts.approximate_large_updates = true;  // as the server's session
  LabelPropagator session(t, nv, symmetric(w), opts);
  session.prefactor();
  std::vector<int> cv, cl;
  const std::vector<int> ids = {3, 8, 13};
  for (int s = 0; s < 10; ++s)
    for (int i = 0; i < 61; ++i) cv.push_back(i * 60 + 6 * s), cl.push_back(s % 3);  // 61 ring vertices each
  auto check_round = [&](const char* what) {
    SCOPED_TRACE(what);
    const auto first = session.solve(cv, cl, ids);
    EXPECT_TRUE(first.approximate);
    EXPECT_TRUE(session.exact_pending());
    for (size_t q = 0; q < cv.size(); ++q) EXPECT_EQ(first.p[size_t(cv[q]) * 3 + cl[q]], 1.0);
    const auto ref = LabelPropagator(t, nv, symmetric(w), scratch).solve(cv, cl, ids);
    EXPECT_GT(max_diff(first, ref), 1e-6);  // an approximation indeed
    EXPECT_LT(max_diff(first, ref), 0.9);
    EXPECT_GT(session.rebase(), 0.0);
    EXPECT_FALSE(session.exact_pending());
    const auto exact = session.solve(cv, cl, ids);
    EXPECT_FALSE(exact.approximate);
    EXPECT_LT(max_diff(exact, ref), 1e-9);
    EXPECT_EQ(exact.colored, ref.colored);
  };
  check_round("10 strokes of 61 vertices");
  for (int i = 0; i < 700; ++i) cv.push_back(7200 - 1 - i * 3), cl.push_back(1);  // one stroke over 600 vertices
  std::vector<char> seen(nv, 0);
  for (int v : cv) ASSERT_FALSE(seen[v]++) << v;
  check_round("a stroke of 700 vertices");
  // Without approximate answers, the same change is a refactorization, exact at once.
  PropagationOptions exact_only = opts;
  exact_only.approximate_large_updates = false;
  LabelPropagator direct(t, nv, symmetric(w), exact_only);
  direct.prefactor();
  const auto d = direct.solve(cv, cl, ids);
  EXPECT_FALSE(d.approximate);
  EXPECT_LT(max_diff(d, LabelPropagator(t, nv, symmetric(w), scratch).solve(cv, cl, ids)), 1e-9);
}

TEST(LabelPropagation, ErasingALargeStrokeIsApproximateThenExact) {
  // A torus (120 × 60 vertices, id = 60 i + j) with 10 strokes of 31 vertices and two bands of
  // 80 × 9 = 720 vertices (thick strokes, beyond max_incremental_rows = 600). Erasing a band, and
  // erasing one while drawing the other, are answered at once without a refactorization
  // (approximate: the released vertices tied in groups), the drawn stroke's vertices exact, the
  // answer most of the way from the previous colors to the exact ones; rebase() then gives the
  // exact result, equal to a from-scratch solve.
  Mesh m = test::torus(2, 0.6, 120, 60);
  Topology t = build_topology(m);
  const int nv = m.num_vertices();
  const auto w = random_weights(t.edges.size(), 7, 1e-3);
  PropagationOptions scratch, opts;
  scratch.incremental = false;
  opts.max_incremental_cost = 1e9;  // only the row limit (on a mesh this small a factorization costs less)
  opts.approximate_large_updates = true;  // as the server's session
  const std::vector<int> ids = {3, 8, 13};
  std::vector<int> small_v, small_l;
  for (int s = 0; s < 10; ++s)
    for (int i = 0; i <= 30; ++i) small_v.push_back(i * 60 + 6 * s), small_l.push_back(s % 3);
  auto band = [](int j0) {
    std::vector<int> b;
    for (int i = 40; i < 120; ++i)
      for (int j = j0; j < j0 + 9; ++j) b.push_back(i * 60 + j);
    return b;
  };
  const std::vector<int> band_a = band(1), band_b = band(30);
  auto with = [&](const std::vector<int>& extra, int label, std::vector<int>* cv, std::vector<int>* cl) {
    *cv = small_v, *cl = small_l;
    for (int v : extra) cv->push_back(v), cl->push_back(label);
  };
  // Rings from the band (breadth-first), to tell near from far.
  auto rings_from = [&](const std::vector<int>& seeds) {
    std::vector<int> d(nv, -1), queue = seeds;
    for (int v : seeds) d[v] = 0;
    for (size_t h = 0; h < queue.size(); ++h)
      for (int r = t.ring_offset[queue[h]]; r < t.ring_offset[queue[h] + 1]; ++r)
        if (d[t.ring_vertex[r]] < 0) d[t.ring_vertex[r]] = d[queue[h]] + 1, queue.push_back(t.ring_vertex[r]);
    return d;
  };
  struct Case {
    const char* what;
    std::vector<int> before;  // the band present in the base (label 1)
    std::vector<int> after;   // the band drawn instead (label 2), or none
  };
  for (const Case& c : {Case{"erase a band", band_a, {}}, Case{"erase a band, draw another", band_a, band_b}}) {
    SCOPED_TRACE(c.what);
    LabelPropagator session(t, nv, symmetric(w), opts);
    session.prefactor();
    std::vector<int> cv, cl;
    with(c.before, 1, &cv, &cl);
    const auto before = session.solve(cv, cl, ids);
    session.rebase();  // the base now holds the band (as after the idle thread's refactorization)
    ASSERT_FALSE(session.exact_pending());
    with(c.after, 2, &cv, &cl);
    const auto first = session.solve(cv, cl, ids);
    EXPECT_TRUE(first.approximate);
    EXPECT_TRUE(session.exact_pending());
    for (size_t q = 0; q < cv.size(); ++q) EXPECT_EQ(first.p[size_t(cv[q]) * 3 + cl[q]], 1.0);  // strokes exact
    for (int v = 0; v < nv; ++v) {  // a convex combination of the labels
      double sum = 0;
      for (int k = 0; k < 3; ++k) {
        EXPECT_GE(first.p[size_t(v) * 3 + k], 0.0);
        sum += first.p[size_t(v) * 3 + k];
      }
      EXPECT_NEAR(sum, 1.0, 1e-9);
    }
    const auto ref = LabelPropagator(t, nv, symmetric(w), scratch).solve(cv, cl, ids);
    EXPECT_GT(max_diff(first, ref), 1e-9);  // an approximation indeed
    std::vector<int> changed = c.before;  // far from both bands (the drawn one is thinned)
    changed.insert(changed.end(), c.after.begin(), c.after.end());
    const std::vector<int> d = rings_from(changed);
    double far = 0, moved = 0, near = 0, near_moved = 0;
    for (int v = 0; v < nv; ++v)
      for (int k = 0; k < 3; ++k) {
        const double e = std::abs(first.p[size_t(v) * 3 + k] - ref.p[size_t(v) * 3 + k]);
        const double dm = std::abs(before.p[size_t(v) * 3 + k] - ref.p[size_t(v) * 3 + k]);
        if (d[v] > 10) far = std::max(far, e), moved = std::max(moved, dm);
        else near = std::max(near, e), near_moved = std::max(near_moved, dm);
      }
    // The first answer moves most of the way from the previous colors to the exact ones.
    EXPECT_LT(far, 0.2 * moved) << "far from the changed bands";
    EXPECT_LT(near, 0.2 * near_moved) << "within 10 rings of the changed bands";
    EXPECT_GT(session.rebase(), 0.0);
    EXPECT_FALSE(session.exact_pending());
    const auto exact = session.solve(cv, cl, ids);
    EXPECT_FALSE(exact.approximate);
    EXPECT_LT(max_diff(exact, ref), 1e-9);
    // Without approximate answers (the default), the same change is exact at once.
    PropagationOptions exact_only = opts;
    exact_only.approximate_large_updates = false;
    LabelPropagator direct(t, nv, symmetric(w), exact_only);
    direct.prefactor();
    with(c.before, 1, &cv, &cl);
    direct.solve(cv, cl, ids);
    direct.rebase();
    with(c.after, 2, &cv, &cl);
    const auto d2 = direct.solve(cv, cl, ids);
    EXPECT_FALSE(d2.approximate);
    EXPECT_LT(max_diff(d2, ref), 1e-9);
  }
}
