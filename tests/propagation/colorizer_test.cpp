#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "polychrome/cache.h"
#include "polychrome/error.h"
#include "polychrome/propagation/colorizer.h"
#include "polychrome/propagation/preprocess_cache.h"
#include "test_support.h"

using namespace polychrome;

namespace {

Stroke vertex_stroke(const std::string& color, const Vec3& rgb, const std::vector<int>& vertices) {
  Stroke s;
  s.color = color;
  s.rgb = rgb;
  for (int v : vertices) {
    ScribblePoint p;
    p.kind = ScribblePoint::Kind::Vertex;
    p.vertex = v;
    s.points.push_back(p);
  }
  return s;
}

Constraints constraints_of(const Colorizer& c, const Scribbles& s) {
  return scribble_constraints(c.mesh(), c.topology(), c.locator(), s);
}

ColorizerOptions basic() {
  ColorizerOptions o;
  o.method = Method::Basic;
  return o;
}

/// A bumpy sphere: non-constant curvature so that similarities differ.
Mesh bumpy_sphere(int levels) {
  Mesh m = test::icosphere(levels);
  for (Vec3& p : m.positions) p *= 1.0 + 0.15 * std::sin(4 * p.x()) * std::cos(3 * p.y());
  return m;
}

const Vec3 kRed(1, 0, 0), kGreen(0, 1, 0), kBlue(0, 0, 1);

}  // namespace

TEST(Colorizer, ScribbledVerticesKeepTheirColorsAndColorsStayInTheHull) {
  Mesh m = bumpy_sphere(3);
  Colorizer c(m, basic());
  Scribbles s;
  s.strokes.push_back(vertex_stroke("#ff0000", kRed, {0, 1, 2, 3}));
  s.strokes.push_back(vertex_stroke("#00ff00", kGreen, {100, 101, 102}));
  s.strokes.push_back(vertex_stroke("#0000ff", kBlue, {400, 401, 500}));
  s.strokes[0].color = "#334466", s.strokes[1].color = "#e61a80", s.strokes[2].color = "#4dcc1a";
  Constraints k = constraints_of(c, s);
  ASSERT_EQ(k.num_labels(), 3);
  const Vec3 a = k.label_rgb[0], b = k.label_rgb[1], d = k.label_rgb[2];
  EXPECT_NEAR(a.z(), 0x66 / 255.0, 1e-12);
  Coloring out = c.solve(k);
  for (size_t q = 0; q < k.vertices.size(); ++q) EXPECT_EQ(out.vertex_colors[k.vertices[q]], k.label_rgb[k.labels[q]]);
  // Every color is a convex combination of a, b, d: barycentric coordinates in their plane >= 0.
  Eigen::Matrix3d M;
  M.col(0) = a, M.col(1) = b, M.col(2) = d;
  for (int v = 0; v < m.num_vertices(); ++v) {
    Vec3 w = M.colPivHouseholderQr().solve(out.vertex_colors[v]);
    EXPECT_GE(w.minCoeff(), -1e-9) << v;
    EXPECT_NEAR(w.sum(), 1.0, 1e-9) << v;
  }
  EXPECT_EQ(out.uncolored_vertices, 0);
  ASSERT_EQ(static_cast<int>(out.face_labels.size()), m.num_faces());
  for (int l : out.face_labels) EXPECT_TRUE(l >= 0 && l < 3);
  for (int l : out.vertex_labels) EXPECT_TRUE(l >= 0 && l < 3);
  for (size_t q = 0; q < k.vertices.size(); ++q) EXPECT_EQ(out.vertex_labels[k.vertices[q]], k.labels[q]);
}

TEST(Colorizer, OneColorIsConstant) {
  Mesh m = bumpy_sphere(2);
  Colorizer c(m, basic());
  Scribbles s;
  s.strokes.push_back(vertex_stroke("#336699", Vec3(0.2, 0.4, 0.6), {5, 6, 7}));
  Coloring out = c.solve(constraints_of(c, s));
  for (const Vec3& col : out.vertex_colors) EXPECT_LT((col - Vec3(0.2, 0.4, 0.6)).norm(), 1e-12);
  for (int l : out.face_labels) EXPECT_EQ(l, 0);
}

TEST(Colorizer, StripScribbledAtBothEndsIsAMonotoneRamp) {
  const int n = 30;
  Mesh m = test::strip(n);
  Colorizer c(m, basic());
  auto id = [&](int i, int j) { return j * (n + 1) + i; };
  Scribbles s;
  s.strokes.push_back(vertex_stroke("#000000", Vec3(0, 0, 0), {id(0, 0), id(0, 1)}));
  s.strokes.push_back(vertex_stroke("#ffffff", Vec3(1, 1, 1), {id(n, 0), id(n, 1)}));
  Coloring out = c.solve(constraints_of(c, s));
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < n; ++i) EXPECT_LT(out.vertex_colors[id(i, j)].x(), out.vertex_colors[id(i + 1, j)].x());
  // The two halves get the two labels.
  for (int f = 0; f < m.num_faces(); ++f) {
    const double x = m.positions[m.face_vertices[m.face_offsets[f]]].x();
    if (x < n / 2 - 1) {
      EXPECT_EQ(out.face_labels[f], 0);
    }
    if (x > n / 2 + 1) {
      EXPECT_EQ(out.face_labels[f], 1);
    }
  }
}

TEST(Colorizer, FaceLabelsFollowInputPolygons) {
  // A grid of quads: one label per input face (not per triangle).
  Mesh m;
  const int n = 8;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.positions.push_back(Vec3(i, j, 0.1 * std::sin(i + 2.0 * j)));
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) m.add_face({j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i + 1, (j + 1) * (n + 1) + i});
  Colorizer c(m, basic());
  Scribbles s;
  s.strokes.push_back(vertex_stroke("#ff0000", kRed, {0, 1, 9}));
  s.strokes.push_back(vertex_stroke("#0000ff", kBlue, {80, 79, 71}));
  Coloring out = c.solve(constraints_of(c, s));
  ASSERT_EQ(static_cast<int>(out.face_labels.size()), n * n);
  EXPECT_EQ(out.face_labels[0], 0);
  EXPECT_EQ(out.face_labels[n * n - 1], 1);
}

TEST(Colorizer, ComponentWithoutScribbleKeepsItsColor) {
  Mesh a = test::icosphere(2), b = test::icosphere(1);
  Mesh m = a;
  const int off = a.num_vertices();
  for (const Vec3& p : b.positions) m.positions.push_back(p + Vec3(5, 0, 0));
  for (const Tri& t : b.triangles) m.add_face({t[0] + off, t[1] + off, t[2] + off});
  for (int with_colors = 0; with_colors < 2; ++with_colors) {
    if (with_colors) m.colors = std::vector<Vec3>(m.num_vertices(), Vec3(0.1, 0.2, 0.3));
    Colorizer c(m, basic());
    Scribbles s;
    s.strokes.push_back(vertex_stroke("#ff0000", kRed, {0}));
    s.strokes.push_back(vertex_stroke("#00ff00", kGreen, {50}));
    Coloring out = c.solve(constraints_of(c, s));
    EXPECT_EQ(out.uncolored_vertices, b.num_vertices());
    const Vec3 expect = with_colors ? Vec3(0.1, 0.2, 0.3) : Vec3::Constant(128.0 / 255.0);
    for (int v = off; v < m.num_vertices(); ++v) {
      EXPECT_EQ(out.vertex_labels[v], -1);
      EXPECT_EQ(out.vertex_colors[v], expect);
    }
    for (int f = a.num_faces(); f < m.num_faces(); ++f) EXPECT_EQ(out.face_labels[f], -1);
    for (int f = 0; f < a.num_faces(); ++f) EXPECT_GE(out.face_labels[f], 0);
  }
}

TEST(Colorizer, IncrementalStrokesMatchFromScratch) {
  Mesh m = bumpy_sphere(4);  // 2562 vertices
  Colorizer session(m, basic());
  Scribbles s;
  s.strokes.push_back(vertex_stroke("#ff0000", kRed, {0, 12, 13, 14}));
  s.strokes.push_back(vertex_stroke("#00ff00", kGreen, {300, 301, 302, 303}));
  s.strokes.push_back(vertex_stroke("#0000ff", kBlue, {1000, 1001, 1002}));
  Scribbles more = s;
  more.strokes.push_back(vertex_stroke("#00ff00", kGreen, {2000, 2001, 2002, 2003, 2004}));
  Scribbles fewer = s;
  fewer.strokes.erase(fewer.strokes.begin() + 1);
  auto max_diff = [](const Coloring& x, const Coloring& y) {
    double d = 0;
    for (size_t v = 0; v < x.vertex_colors.size(); ++v) d = std::max(d, (x.vertex_colors[v] - y.vertex_colors[v]).cwiseAbs().maxCoeff());
    return d;
  };
  session.solve(constraints_of(session, s));
  Coloring added = session.solve(constraints_of(session, more));
  EXPECT_TRUE(session.last_probabilities().incremental);
  Coloring removed = session.solve(constraints_of(session, fewer));
  EXPECT_TRUE(session.last_probabilities().incremental);
  ColorizerOptions scratch = basic();  // references: a numeric factorization for every solve
  scratch.prefactor = false;
  scratch.solver.incremental = false;
  Colorizer fresh1(m, scratch), fresh2(m, scratch);
  EXPECT_LT(max_diff(added, fresh1.solve(constraints_of(fresh1, more))), 1.0 / 255);
  EXPECT_LT(max_diff(removed, fresh2.solve(constraints_of(fresh2, fewer))), 1.0 / 255);
  // colorize() gives the same as solve().
  EXPECT_LT(max_diff(session.colorize(more), added), 1e-12);
  // Removing the first stroke renumbers the labels (green becomes label 0): still incremental.
  Scribbles shifted = more;
  shifted.strokes.erase(shifted.strokes.begin());
  Coloring sh = session.solve(constraints_of(session, shifted));
  EXPECT_TRUE(session.last_probabilities().incremental);
  Colorizer fresh3(m, scratch);
  EXPECT_LT(max_diff(sh, fresh3.solve(constraints_of(fresh3, shifted))), 1.0 / 255);
  EXPECT_FALSE(fresh3.last_probabilities().incremental);
}

TEST(Colorizer, PrefactoredFirstSolveAndRebase) {
  // The default factorizes at the end of preprocessing: the first solve is an update of it and
  // equals a from-scratch solve; rebase() then makes the next stroke a small update.
  Mesh m = bumpy_sphere(4);
  Colorizer session(m);  // full method, defaults
  EXPECT_GT(session.timings().factor, 0.0);
  ColorizerOptions scratch;
  scratch.prefactor = false;
  scratch.solver.incremental = false;
  Colorizer ref(m, scratch);
  EXPECT_EQ(ref.timings().factor, 0.0);
  Scribbles s;
  s.strokes.push_back(vertex_stroke("#ff0000", kRed, {0, 12, 13, 14}));
  s.strokes.push_back(vertex_stroke("#0000ff", kBlue, {1000, 1001, 1002}));
  auto max_diff = [](const Coloring& x, const Coloring& y) {
    double d = 0;
    for (size_t v = 0; v < x.vertex_colors.size(); ++v) d = std::max(d, (x.vertex_colors[v] - y.vertex_colors[v]).cwiseAbs().maxCoeff());
    return d;
  };
  const Constraints c2 = constraints_of(session, s);
  Coloring first = session.solve(c2);
  EXPECT_TRUE(session.last_probabilities().incremental);
  EXPECT_LT(max_diff(first, ref.solve(constraints_of(ref, s))), 1e-9);
  EXPECT_GT(session.rebase(), 0.0);
  s.strokes.push_back(vertex_stroke("#00ff00", kGreen, {2000, 2001, 2002}));
  const Constraints c3 = constraints_of(session, s);
  Coloring next = session.solve(c3);
  EXPECT_TRUE(session.last_probabilities().incremental);
  // Only the new stroke's vertices differ from the rebased factorization.
  EXPECT_EQ(session.last_probabilities().changed_rows, static_cast<int>(c3.vertices.size() - c2.vertices.size()));
  EXPECT_LT(max_diff(next, ref.solve(constraints_of(ref, s))), 1e-9);
}

TEST(Colorizer, ALargeFirstChangeIsExactByDefault) {
  // Strokes of over 600 vertices are beyond an update of the preprocessing's factorization; by
  // default (what `colorize` and Python use) the answer is still exact, never the session's
  // approximate first answer.
  Mesh m = bumpy_sphere(4);
  Colorizer session(m);
  ColorizerOptions scratch;
  scratch.prefactor = false;
  scratch.solver.incremental = false;
  Colorizer ref(m, scratch);
  std::vector<int> red, blue;
  for (int v = 0; v < 700; ++v) red.push_back(v);
  for (int v = m.num_vertices() - 700; v < m.num_vertices(); ++v) blue.push_back(v);
  Scribbles s;
  s.strokes.push_back(vertex_stroke("#ff0000", kRed, red));
  s.strokes.push_back(vertex_stroke("#0000ff", kBlue, blue));
  const Coloring got = session.solve(constraints_of(session, s));
  EXPECT_FALSE(got.approximate);
  const Coloring want = ref.solve(constraints_of(ref, s));
  double d = 0;
  for (size_t v = 0; v < got.vertex_colors.size(); ++v)
    d = std::max(d, (got.vertex_colors[v] - want.vertex_colors[v]).cwiseAbs().maxCoeff());
  EXPECT_LT(d, 1e-9);
}

TEST(Colorizer, LiteralWeightsRunOrFailWithSolverError) {
  Mesh m = bumpy_sphere(3);
  ColorizerOptions o = basic();
  o.weights.mode = WeightMode::Literal;
  Colorizer c(m, o);
  Scribbles s;
  s.strokes.push_back(vertex_stroke("#ff0000", kRed, {0, 1, 2}));
  s.strokes.push_back(vertex_stroke("#0000ff", kBlue, {600, 601}));
  try {
    Coloring out = c.solve(constraints_of(c, s));
    for (int v = 0; v < m.num_vertices(); ++v) {
      if (out.vertex_labels[v] < 0) continue;
      const Vec3& col = out.vertex_colors[v];
      EXPECT_NEAR(col.x() + col.z(), 1.0, 1e-9);  // inside the red–blue segment
      EXPECT_EQ(col.y(), 0.0);
    }
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("literal"), std::string::npos);
  }
}

TEST(Colorizer, ExposesWhatTheAlgorithmSees) {
  Mesh m = bumpy_sphere(2);
  std::vector<std::string> stages;
  ColorizerOptions o = basic();
  o.progress = [&](const std::string& st, double) { stages.push_back(st); };
  Colorizer c(m, o);
  EXPECT_EQ(c.mean_curvature().size(), size_t(m.num_vertices()));
  EXPECT_EQ(c.similarity().size(), size_t(c.topology().num_edges()));
  EXPECT_EQ(c.penalty().size(), size_t(c.topology().num_edges()));
  EXPECT_EQ(c.valley_triangles().size(), size_t(m.num_triangles()));
  EXPECT_EQ(c.field().size(), size_t(m.num_vertices()));
  double lo = 1, hi = 0;
  for (double x : c.similarity()) lo = std::min(lo, x), hi = std::max(hi, x);
  EXPECT_EQ(lo, 0.0);  // Eq. 2: the least similar edge gets 0
  EXPECT_LE(hi, 1.0);
  EXPECT_GT(c.timings().total, 0.0);
  EXPECT_FALSE(stages.empty());
  c.set_feature_triangles({0, 5, 5});
  EXPECT_EQ(c.valley_triangles()[5], 1);
  EXPECT_THROW(c.set_feature_triangles({-1}), InputError);
  Constraints bad;
  bad.vertices = {0};
  bad.labels = {0};
  EXPECT_THROW(c.solve(bad), InputError);  // no label color
}

TEST(Colorizer, CachedFactorizationGivesTheSameColors) {
  // Saved right after preprocessing, the state holds the factorization; a cached start takes it
  // when its weights are the same and computes its own otherwise: either way the colors are those
  // of a fresh session.
  Mesh m = bumpy_sphere(3);
  ColorizerOptions o;
  Colorizer c(m, o);
  std::stringstream with_factor, without;
  c.save_preprocessed(with_factor);
  ColorizerOptions no_prefactor = o;
  no_prefactor.prefactor = false;
  Colorizer(m, no_prefactor).save_preprocessed(without);
  EXPECT_GT(with_factor.str().size(), without.str().size() + 8 * size_t(m.num_vertices()));
  Scribbles s;
  s.strokes.push_back(vertex_stroke("#ff0000", kRed, {0, 1, 2}));
  s.strokes.push_back(vertex_stroke("#0000ff", kBlue, {300, 301}));
  const Coloring a = c.solve(constraints_of(c, s));
  Colorizer d = Colorizer::load_preprocessed(m, with_factor, o);
  const Coloring b = d.solve(constraints_of(d, s));
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_LT((a.vertex_colors[v] - b.vertex_colors[v]).norm(), 1e-12);
  // Other weights: the saved factorization does not fit them.
  ColorizerOptions o2 = o;
  o2.weights.global_scale = 0.5;
  std::stringstream again(with_factor.str());
  Colorizer e = Colorizer::load_preprocessed(m, again, o2);
  Colorizer f(m, o2);
  const Coloring x = e.solve(constraints_of(e, s)), y = f.solve(constraints_of(f, s));
  double moved = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    EXPECT_LT((x.vertex_colors[v] - y.vertex_colors[v]).norm(), 1e-9);
    moved = std::max(moved, (x.vertex_colors[v] - a.vertex_colors[v]).norm());
  }
  EXPECT_GT(moved, 1e-3);  // the weights matter
}

TEST(Colorizer, CachedStartTakesTheSavedShapeDiameter) {
  // The shape diameter (on by default) is saved with the state: a cached start takes it instead of
  // casting the rays again, with the weights, the cut's cues and the colors of a fresh session.
  const Mesh m = bumpy_sphere(3);
  const size_t nv = m.num_vertices();
  ColorizerOptions o;
  o.refinement.shape_diameter = 1;  // the cut's cue too
  Colorizer c(m, o);
  ASSERT_EQ(c.shape_diameter().size(), nv);
  std::stringstream ss;
  c.save_preprocessed(ss);
  const std::string blob = ss.str();
  Scribbles s;
  s.strokes.push_back(vertex_stroke("#ff0000", kRed, {0, 1, 2}));
  s.strokes.push_back(vertex_stroke("#0000ff", kBlue, {300, 301}));
  Colorizer d = Colorizer::load_preprocessed(m, ss, o);
  EXPECT_EQ(d.shape_diameter(), c.shape_diameter());
  EXPECT_EQ(d.weights(Method::Basic).edge, c.weights(Method::Basic).edge);
  EXPECT_EQ(d.weights(Method::Full).edge, c.weights(Method::Full).edge);
  ASSERT_FALSE(c.cut_factors().empty());
  EXPECT_EQ(d.cut_factors(), c.cut_factors());
  const Coloring a = c.solve(constraints_of(c, s)), b = d.solve(constraints_of(d, s));
  EXPECT_EQ(a.vertex_colors, b.vertex_colors);
  EXPECT_EQ(a.face_labels, b.face_labels);

  // No rays on load: the saved values replaced by a constant (no change of diameter anywhere, so
  // every shape-diameter factor is 1) come back as they are, and the weights and cues are those of
  // a session without the shape diameter. A load that cast again would have the first session's.
  std::string tampered = blob;
  const std::string saved(reinterpret_cast<const char*>(c.shape_diameter().data()), nv * sizeof(double));
  const size_t at = tampered.find(saved);
  ASSERT_NE(at, std::string::npos);
  ASSERT_EQ(tampered.find(saved, at + 1), std::string::npos);
  const std::vector<double> constant(nv, 2.5);
  std::memcpy(&tampered[at], constant.data(), saved.size());
  std::stringstream ts(tampered);
  Colorizer e = Colorizer::load_preprocessed(m, ts, o);
  EXPECT_EQ(e.shape_diameter(), constant);
  ColorizerOptions off = o;
  off.shape_diameter.strength = 0;
  off.refinement.shape_diameter = 0;
  Colorizer f(m, off);
  EXPECT_TRUE(f.shape_diameter().empty());  // nothing cast
  EXPECT_EQ(e.weights(Method::Basic).edge, f.weights(Method::Basic).edge);
  EXPECT_EQ(e.weights(Method::Full).edge, f.weights(Method::Full).edge);
  EXPECT_EQ(e.cut_factors(), std::vector<double>(c.cut_factors().size(), 1.0));  // f has none: the cue is off
  EXPECT_NE(e.weights(Method::Full).edge, c.weights(Method::Full).edge);

  // Options that change the cast itself: the rays are cast again with them.
  ColorizerOptions rays = o;
  rays.shape_diameter.rays = 5;
  std::stringstream again(blob);
  Colorizer g = Colorizer::load_preprocessed(m, again, rays);
  Colorizer h(m, rays);
  EXPECT_EQ(g.shape_diameter(), h.shape_diameter());
  EXPECT_NE(g.shape_diameter(), c.shape_diameter());
  EXPECT_EQ(g.weights(Method::Full).edge, h.weights(Method::Full).edge);
}

TEST(Colorizer, AStateOfAnotherFormatVersionIsRecomputed) {
  // A state saved by another format version (3: before the shape diameter was saved) is refused
  // with both versions named; through the cache it is preprocessed again and replaced.
  const Mesh m = bumpy_sphere(2);
  const ColorizerOptions o;
  std::stringstream ss;
  Colorizer(m, o).save_preprocessed(ss);
  std::string old = ss.str();
  const uint32_t v3 = 3;
  std::memcpy(&old[8], &v3, sizeof v3);  // after the 8-byte magic
  std::stringstream in(old);
  try {
    Colorizer::load_preprocessed(m, in, o);
    ADD_FAILURE() << "loaded a state of format version 3";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("format version 3, this build reads version 4"), std::string::npos) << e.what();
  }
  const std::string dir = test::temp_dir();
  CacheOptions cache;
  cache.dir = dir;
  const std::string path = cache_entry_path(dir, preprocess_key(m, o));
  cache_store(path, preprocess_key(m, o), old);
  CacheOutcome first, second;
  open_colorizer(m, o, cache, &first);
  EXPECT_FALSE(first.hit);
  EXPECT_TRUE(first.stored);
  EXPECT_NE(first.note.find("format version 3"), std::string::npos) << first.note;
  open_colorizer(m, o, cache, &second);
  EXPECT_TRUE(second.hit) << second.note;
  // The entry's last byte (of the saved factorization) flipped: the state loads, the checksum after
  // it fails; a mesh given by value went into that session and comes back to be preprocessed.
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(-1, std::ios::end);
    const char last = static_cast<char>(f.get());
    f.seekp(-1, std::ios::end);
    f.put(static_cast<char>(last ^ 1));
  }
  CacheOutcome third;
  Colorizer r = open_colorizer(Mesh(m), o, cache, &third);
  EXPECT_FALSE(third.hit);
  EXPECT_NE(third.note.find("checksum"), std::string::npos) << third.note;
  EXPECT_EQ(r.mesh().positions, m.positions);
  EXPECT_EQ(r.mesh().triangles, m.triangles);
  std::filesystem::remove_all(dir);
}

TEST(Colorizer, SavedPreprocessedStateGivesTheSameColors) {
  Mesh m = bumpy_sphere(3);
  for (Method method : {Method::Basic, Method::Full}) {
    ColorizerOptions o;
    o.method = method;
    Colorizer c(m, o);
    c.set_feature_triangles({1, 2, 3});
    std::stringstream ss;
    c.save_preprocessed(ss);
    Colorizer d = Colorizer::load_preprocessed(m, ss, o);
    Scribbles s;
    s.strokes.push_back(vertex_stroke("#ff0000", kRed, {0, 1, 2}));
    s.strokes.push_back(vertex_stroke("#0000ff", kBlue, {300, 301}));
    Coloring a = c.solve(constraints_of(c, s)), b = d.solve(constraints_of(d, s));
    for (int v = 0; v < m.num_vertices(); ++v) EXPECT_LT((a.vertex_colors[v] - b.vertex_colors[v]).norm(), 1e-12);
    EXPECT_EQ(c.similarity(), d.similarity());
    EXPECT_EQ(c.penalty(), d.penalty());
    EXPECT_EQ(c.valley_triangles(), d.valley_triangles());
  }
  // Another mesh, a truncated stream, garbage: InputError.
  Colorizer c(m, basic());
  std::stringstream ss;
  c.save_preprocessed(ss);
  const std::string blob = ss.str();
  Mesh other = m;
  other.positions[0].x() += 1e-9;
  std::stringstream s1(blob), s2(blob.substr(0, blob.size() / 2)), s3("not a state");
  EXPECT_THROW(Colorizer::load_preprocessed(other, s1, basic()), InputError);
  EXPECT_THROW(Colorizer::load_preprocessed(m, s2, basic()), InputError);
  EXPECT_THROW(Colorizer::load_preprocessed(m, s3, basic()), InputError);
  ColorizerOptions spin2 = basic();
  spin2.spin.bin_width_scale = 2;
  std::stringstream s4(blob);
  EXPECT_THROW(Colorizer::load_preprocessed(m, s4, spin2), InputError);
}

TEST(Colorizer, ALeanStateGivesTheColorsOfAFullOne) {
  // Above ColorizerOptions::lean_above_vertices (1M) the normals, the curvature and the field's
  // solver are freed once used and recomputed where needed (the part cues, a feature line, a
  // cached start). Lowered to 0, a small mesh takes that path: every answer must be the one of a
  // state that keeps everything, and the saved lean state must lack the normals and curvature.
  Mesh m = bumpy_sphere(3);
  ColorizerOptions keep, lean;  // full method with the default part cues (shape diameter, minima rule)
  lean.lean_above_vertices = 0;
  ASSERT_GT(keep.shape_diameter.strength, 0.0);
  ASSERT_GT(keep.minima.strength, 0.0);
  Colorizer a(m, keep), b(m, lean);
  Scribbles s;
  s.strokes.push_back(vertex_stroke("#ff0000", kRed, {0, 1, 2}));
  s.strokes.push_back(vertex_stroke("#0000ff", kBlue, {300, 301}));
  auto max_diff = [&](const Coloring& x, const Coloring& y) {
    double d = 0;
    for (int v = 0; v < m.num_vertices(); ++v) d = std::max(d, (x.vertex_colors[v] - y.vertex_colors[v]).cwiseAbs().maxCoeff());
    return d;
  };
  EXPECT_EQ(a.weights(Method::Full).edge, b.weights(Method::Full).edge);
  EXPECT_LT(max_diff(a.solve(constraints_of(a, s)), b.solve(constraints_of(b, s))), 1e-12);
  std::stringstream kept, leaned;
  a.save_preprocessed(kept);
  b.save_preprocessed(leaned);
  // normals (24 B) and k1, k2, d1, d2, dcurv (96 B) per vertex are not in the lean state
  EXPECT_GE(kept.str().size(), leaned.str().size() + 120 * size_t(m.num_vertices()));
  // A hand-drawn feature line: the lean state rebuilds the field's solver it dropped.
  const std::vector<int> line = {10, 11, 12, 40, 41};
  a.set_feature_triangles(line);
  b.set_feature_triangles(line);
  EXPECT_EQ(a.field(), b.field());
  EXPECT_EQ(a.penalty(), b.penalty());
  const Coloring after_line = a.solve(constraints_of(a, s));
  EXPECT_LT(max_diff(after_line, b.solve(constraints_of(b, s))), 1e-9);
  // A cached start of the lean state (no normals, no curvature saved): the part cues recompute them.
  Colorizer c = Colorizer::load_preprocessed(m, leaned, lean);
  Colorizer fresh(m, keep);
  EXPECT_EQ(c.weights(Method::Full).edge, fresh.weights(Method::Full).edge);
  EXPECT_LT(max_diff(c.solve(constraints_of(c, s)), fresh.solve(constraints_of(fresh, s))), 1e-9);
  // The lean option is checked where it enters.
  ColorizerOptions bad;
  bad.lean_above_vertices = -1;
  EXPECT_THROW(Colorizer(m, bad), InputError);
}

TEST(Colorizer, TheLargeMeshesOrdersGiveTheColorsOfMetis) {
  // Above PropagationOptions::fast_metis_vertices (1M) METIS is called with cheaper settings;
  // ColorizerOptions::geometric_ordering_vertices (off by default) takes the geometric nested
  // dissection. Lowered to 0, a small mesh takes either path: another order of the same SPD
  // systems, so the same colors up to rounding, and the saved order a permutation the cached start takes.
  Mesh m = bumpy_sphere(3);
  ColorizerOptions metis, fast, geometric;
  metis.solver.fast_metis_vertices = std::numeric_limits<int>::max();
  fast.solver.fast_metis_vertices = 0;
  geometric.geometric_ordering_vertices = 0;
  Scribbles s;
  s.strokes.push_back(vertex_stroke("#ff0000", kRed, {0, 1, 2}));
  s.strokes.push_back(vertex_stroke("#0000ff", kBlue, {300, 301}));
  Colorizer a(m, metis);
  const Coloring ref = a.solve(constraints_of(a, s));
  for (const ColorizerOptions& o : {fast, geometric}) {
    Colorizer b(m, o);
    const Coloring x = b.solve(constraints_of(b, s));
    double d = 0;
    for (int v = 0; v < m.num_vertices(); ++v) d = std::max(d, (x.vertex_colors[v] - ref.vertex_colors[v]).cwiseAbs().maxCoeff());
    EXPECT_LT(d, 1e-9);
    std::stringstream saved;
    b.save_preprocessed(saved);
    Colorizer c = Colorizer::load_preprocessed(m, saved, o);
    const Coloring y = c.solve(constraints_of(c, s));
    for (int v = 0; v < m.num_vertices(); ++v) EXPECT_LT((y.vertex_colors[v] - ref.vertex_colors[v]).cwiseAbs().maxCoeff(), 1e-9);
  }
  ColorizerOptions bad;
  bad.geometric_ordering_vertices = -1;
  EXPECT_THROW(Colorizer(m, bad), InputError);
}

TEST(Colorizer, RejectsMeaninglessOptions) {
  Mesh m = test::icosphere(1);
  ColorizerOptions o;
  o.penalty_strength = 1.5;
  EXPECT_THROW(Colorizer(m, o), InputError);
  o = ColorizerOptions{};
  o.weights.global_scale = 0;
  EXPECT_THROW(Colorizer(m, o), InputError);
  o = ColorizerOptions{};
  o.spin.bin_width_scale = -1;
  EXPECT_THROW(Colorizer(m, o), InputError);
}
