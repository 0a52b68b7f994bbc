// GET /api/face-labels and GET /api/uncertainty end to end: what a robot user or the app's "scribble
// here next" hint reads back after a PUT of the scribbles.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "polychrome/propagation/colorizer.h"
#include "polychrome/scribbles/scribble_constraints.h"
#include "polychrome/scribbles/scribbles_format.h"
#include "server_fixture.h"

namespace polychrome::test {
namespace {

using json = nlohmann::json;

Vec3 face_centroid(const Mesh& m, int f) {
  Vec3 c = Vec3::Zero();
  for (int q = m.face_offsets[f]; q < m.face_offsets[f + 1]; ++q) c += m.positions[m.face_vertices[q]];
  return c / (m.face_offsets[f + 1] - m.face_offsets[f]);
}

TEST(HttpLabels, FaceLabelsAndTheUncertainBandBetweenTwoStrokes) {
  // Red on face 0, blue on its antipode of a sphere: faces near either stroke take its label,
  // and the least sure band is the great circle halfway between them.
  RunningServer srv;
  ASSERT_TRUE(srv.ready());
  auto c = srv.client();
  const Mesh m = server_mesh();
  json before = parse_body(c.Get("/api/face-labels"));
  EXPECT_TRUE(before["face_labels"].empty());
  EXPECT_TRUE(parse_body(c.Get("/api/uncertainty"))["regions"].empty());

  auto r = c.Put("/api/scribbles", two_strokes_json(m), "application/json");
  ASSERT_EQ(r->status, 200) << r->body;
  const long version = parse_body(r)["version"].get<long>();
  json lab = parse_body(c.Get("/api/face-labels"));
  EXPECT_EQ(lab["version"].get<long>(), version);
  EXPECT_EQ(lab["labels"], json({"#ff0000", "#0000ff"}));
  ASSERT_EQ(lab["face_labels"].size(), size_t(m.num_faces()));
  const Vec3 a = face_centroid(m, 0).normalized();
  int near = 0;
  for (int f = 0; f < m.num_faces(); ++f) {
    const double d = face_centroid(m, f).normalized().dot(a);
    if (std::abs(d) <= 0.5) continue;
    EXPECT_EQ(lab["face_labels"][f], d > 0 ? 0 : 1) << f;
    ++near;
  }
  EXPECT_GT(near, m.num_faces() / 3);

  json u = parse_body(c.Get("/api/uncertainty"));
  ASSERT_EQ(u["margin"].size(), size_t(m.num_vertices()));
  EXPECT_NEAR(u["margin"][m.triangles[0][0]].get<double>(), 1.0, 1e-9);  // under the red stroke
  ASSERT_FALSE(u["regions"].empty());
  const json& g = u["regions"][0];
  const Vec3 center(g["center"][0].get<double>(), g["center"][1].get<double>(), g["center"][2].get<double>());
  EXPECT_LT(std::abs(center.normalized().dot(a)), 0.3) << g;  // on the band halfway
  EXPECT_LT(g["min_margin"].get<double>(), 0.2);
  EXPECT_GT(g["radius"].get<double>(), 0.0);
  // The band lies between the two strokes' colors; the status says the answer is exact.
  std::vector<std::string> between = g["labels"].get<std::vector<std::string>>();
  std::sort(between.begin(), between.end());
  EXPECT_EQ(between, (std::vector<std::string>{"#0000ff", "#ff0000"}));
  EXPECT_FALSE(parse_body(c.Get("/api/status"))["approximate"].get<bool>());
  EXPECT_EQ(u["threshold"].get<double>(), 0.2);
  EXPECT_FALSE(g.contains("vertices"));

  // ?vertices=1: the region's vertices, all uncertain, the centre among them, on the band.
  json uv = parse_body(c.Get("/api/uncertainty?vertices=1"));
  const std::vector<int> vs = uv["regions"][0]["vertices"].get<std::vector<int>>();
  ASSERT_FALSE(vs.empty());
  EXPECT_TRUE(std::find(vs.begin(), vs.end(), g["vertex"].get<int>()) != vs.end());
  for (int v : vs) {
    EXPECT_LT(uv["margin"][v].get<double>(), 0.2) << v;
    EXPECT_LT(std::abs(m.positions[v].normalized().dot(a)), 0.75) << v;  // away from both strokes
  }
}

TEST(HttpLabels, FaceLabelsAreTheCommandLinesAfterTheCut) {
  // The session's per-stroke solves skip label_refinement's cut (it costs more than an update);
  // /api/face-labels still answers what `colorize --face-labels` writes: the labels after the cut.
  RunningServer srv;
  ASSERT_TRUE(srv.ready());
  auto c = srv.client();
  const Mesh m = server_mesh();
  const std::string text = two_strokes_json(m);
  ASSERT_EQ(c.Put("/api/scribbles", text, "application/json")->status, 200);
  const std::vector<int> served = parse_body(c.Get("/api/face-labels"))["face_labels"].get<std::vector<int>>();

  ColorizerOptions with_cut, without_cut;
  without_cut.refinement.enabled = false;
  const Coloring cut = Colorizer(m, with_cut).colorize(parse_scribbles(text));
  const Coloring uncut = Colorizer(m, without_cut).colorize(parse_scribbles(text));
  ASSERT_NE(cut.face_labels, uncut.face_labels) << "the cut changes nothing on this mesh: the test could not tell";
  EXPECT_EQ(served, cut.face_labels);
}

TEST(HttpLabels, FaceLabelsKeepACorrectionsBordersAsTheCommandLine) {
  // Red and blue caps around the poles, and a red arc inside blue's half of the sphere, just past
  // the equator (without it blue:
  // a correction, correction_strokes.h): the served face labels are the command line's, whose cut
  // keeps the corrected region's borders (the default) — not those of the cut everywhere.
  RunningServer srv;
  ASSERT_TRUE(srv.ready());
  auto c = srv.client();
  const Mesh m = server_mesh();
  const Vec3 a = face_centroid(m, 0).normalized();
  const Vec3 b = a.unitOrthogonal();
  json j = {{"format", "polychrome-scribbles"}, {"version", 1}, {"strokes", json::array()}};
  json red = json::array(), blue = json::array();  // caps around either pole
  for (int f = 0; f < m.num_faces(); ++f) {
    const double d = face_centroid(m, f).normalized().dot(a);
    if (d > 0.9) red.push_back({{"face", f}, {"bary", {0.4, 0.3, 0.3}}});
    if (d < -0.9) blue.push_back({{"face", f}, {"bary", {0.4, 0.3, 0.3}}});
  }
  j["strokes"].push_back({{"color", "#ff0000"}, {"points", red}});
  j["strokes"].push_back({{"color", "#0000ff"}, {"points", blue}});
  json points = json::array();  // an arc along a meridian, from just past the equator into blue's half
  for (int f = 0; f < m.num_faces(); ++f) {
    const Vec3 p = face_centroid(m, f).normalized();
    if (std::abs(p.dot(b)) < 0.2 && p.dot(a.cross(b)) > 0 && p.dot(a) < -0.02 && p.dot(a) > -0.3)
      points.push_back({{"face", f}, {"bary", {0.4, 0.3, 0.3}}});
  }
  ASSERT_GE(points.size(), size_t(2));
  j["strokes"].push_back({{"color", "#ff0000"}, {"points", points}});
  const std::string text = j.dump();
  ASSERT_EQ(c.Put("/api/scribbles", text, "application/json")->status, 200);
  const std::vector<int> served = parse_body(c.Get("/api/face-labels"))["face_labels"].get<std::vector<int>>();

  ColorizerOptions kept, cut;
  cut.refinement.keep_corrections = RefinementOptions::Corrections::cut;
  Colorizer colorizer(m, kept);
  const Scribbles scribbles = parse_scribbles(text);
  const Coloring with = colorizer.colorize(scribbles);
  const Constraints constraints = scribble_constraints(m, colorizer.topology(), colorizer.locator(), scribbles);
  const std::vector<char> flags = colorizer.correction_strokes(constraints);
  ASSERT_EQ(std::count(flags.begin(), flags.end(), 1) > 0, true) << "the added stroke is no correction: the test could not tell";
  const Coloring without = Colorizer(m, cut).colorize(scribbles);
  ASSERT_NE(with.face_labels, without.face_labels) << "keeping the borders changes nothing: the test could not tell";
  EXPECT_EQ(served, with.face_labels);
}

}  // namespace
}  // namespace polychrome::test
