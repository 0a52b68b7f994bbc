// The face labels' cut (label_refinement) runs when a client asks for face labels, outside the
// session's lock: other requests are answered while it runs, and what it returns belongs to the
// version it was asked at, even when a stroke arrives meanwhile. The same for the uncertainty's
// margins (GET /api/uncertainty).
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "polychrome/propagation/colorizer.h"
#include "polychrome/propagation/label_margin.h"
#include "polychrome/scribbles/scribbles_format.h"
#include "server_fixture.h"

namespace polychrome::test {
namespace {

using json = nlohmann::json;

/// Holds each cut (in the session's before_face_label_cut hook) until released; records the
/// versions cut. A cut held under the session's lock would block every other request: the test
/// then fails (after 60 s) instead of hanging.
struct Gate {
  std::mutex m;
  std::condition_variable cv;
  std::vector<long> cut_versions;
  bool open = false, timed_out = false;

  void hold(long version) {
    std::unique_lock<std::mutex> lock(m);
    cut_versions.push_back(version);
    cv.notify_all();
    if (!cv.wait_for(lock, std::chrono::seconds(60), [&] { return open; })) timed_out = true;
  }
  bool wait_for_cuts(size_t n) {
    std::unique_lock<std::mutex> lock(m);
    return cv.wait_for(lock, std::chrono::seconds(60), [&] { return cut_versions.size() >= n; });
  }
  void release() {
    std::lock_guard<std::mutex> lock(m);
    open = true;
    cv.notify_all();
  }
};

/// Red on face 0, blue on the face nearest to 90° from it: a border elsewhere than two_strokes_json's.
std::string quarter_strokes_json(const Mesh& m) {
  auto centroid = [&](int f) {
    Vec3 c = Vec3::Zero();
    for (int q = m.face_offsets[f]; q < m.face_offsets[f + 1]; ++q) c += m.positions[m.face_vertices[q]];
    return Vec3(c.normalized());
  };
  int best = 0;
  for (int f = 0; f < m.num_faces(); ++f)
    if (std::abs(centroid(f).dot(centroid(0))) < std::abs(centroid(best).dot(centroid(0)))) best = f;
  json j = {{"format", "polychrome-scribbles"},
            {"version", 1},
            {"strokes",
             {{{"color", "#ff0000"}, {"points", {{{"face", 0}, {"bary", {0.4, 0.3, 0.3}}}}}},
              {{"color", "#0000ff"}, {"points", {{{"face", best}, {"bary", {0.3, 0.4, 0.3}}}}}}}}};
  return j.dump();
}

std::vector<int> command_line_face_labels(const Mesh& m, const std::string& scribbles) {
  return Colorizer(m, ColorizerOptions{}).colorize(parse_scribbles(scribbles)).face_labels;  // colorize --face-labels
}

/// What both tests share: the sphere served with `so` (whose hook holds its work at `gate`),
/// the first strokes put (version `v1`), `path` asked in another thread and held there; while it
/// is held the colors are read and the second strokes put (version `v2`), both answered; then the
/// hold is released. `held` is what the held request got; `after(client)` runs while the server
/// still serves.
struct HeldRequest {
  json held;
  long v1 = -1, v2 = -1;
};
void run_held_request(server::SessionOptions so, Gate& gate, const std::string& path, const std::string& first,
                      const std::string& second, HeldRequest& out, const std::function<void(httplib::Client&)>& after) {
  so.mesh_name = "sphere";
  server::Session session(server_mesh(), Scribbles{}, so);
  session.start();
  ASSERT_TRUE(session.wait_ready(60));
  server::HttpOptions ho;
  ho.port = 0;
  ho.web_dir = temp_dir();
  server::HttpServer http(session, ho);
  http.start();
  auto client = [&] {
    httplib::Client c("127.0.0.1", http.port());
    c.set_read_timeout(120, 0);
    return c;
  };
  auto c = client();
  auto put = c.Put("/api/scribbles", first, "application/json");
  ASSERT_EQ(put->status, 200) << put->body;
  out.v1 = parse_body(put)["version"].get<long>();

  std::thread asker([&] {
    auto a = client();
    auto r = a.Get(path);
    if (r && r->status == 200) out.held = parse_body(r);
  });
  struct Finally {  // a failed assertion still releases the hold and joins the asker
    Gate& gate;
    std::thread& asker;
    ~Finally() {
      gate.release();
      if (asker.joinable()) asker.join();
    }
  } finally{gate, asker};
  ASSERT_TRUE(gate.wait_for_cuts(1));
  EXPECT_EQ(gate.cut_versions[0], out.v1);
  // Meanwhile: the colors are read and a new stroke set is put, both answered.
  auto colors = c.Get("/api/colors");
  ASSERT_TRUE(colors);
  EXPECT_EQ(colors->status, 200);
  EXPECT_EQ(colors->get_header_value("X-Polychrome-Version"), std::to_string(out.v1));
  auto put2 = c.Put("/api/scribbles", second, "application/json");
  ASSERT_TRUE(put2);
  ASSERT_EQ(put2->status, 200) << put2->body;
  out.v2 = parse_body(put2)["version"].get<long>();
  EXPECT_GT(out.v2, out.v1);
  gate.release();
  asker.join();
  EXPECT_FALSE(gate.timed_out) << "the other requests waited for " << path;
  after(c);
  http.stop();
}

TEST(HttpLazyCut, OtherRequestsAreAnsweredWhileTheCutRunsAndItsLabelsKeepTheirVersion) {
  Gate gate;
  server::SessionOptions so;
  so.before_face_label_cut = [&gate](long version) { gate.hold(version); };
  const Mesh m = server_mesh();
  const std::string first = two_strokes_json(m), second = quarter_strokes_json(m);
  const std::vector<int> cli1 = command_line_face_labels(m, first), cli2 = command_line_face_labels(m, second);
  ASSERT_NE(cli1, cli2) << "both stroke sets give the same labels: the test could not tell them apart";
  HeldRequest r;
  run_held_request(so, gate, "/api/face-labels", first, second, r, [&](httplib::Client& c) {
    // The held answer is version 1's, equal to the command line's labels for the first strokes.
    ASSERT_FALSE(r.held.is_null()) << "the held face-labels request failed";
    EXPECT_EQ(r.held["version"].get<long>(), r.v1);
    EXPECT_EQ(r.held["face_labels"].get<std::vector<int>>(), cli1);
    // Asked again, the labels are version 2's (a new cut, not the one that finished late).
    const json now = parse_body(c.Get("/api/face-labels"));
    EXPECT_EQ(now["version"].get<long>(), r.v2);
    EXPECT_EQ(now["face_labels"].get<std::vector<int>>(), cli2);
    ASSERT_EQ(gate.cut_versions.size(), 2u);
    EXPECT_EQ(gate.cut_versions[1], r.v2);
    // A third request for the same version reuses that cut.
    EXPECT_EQ(parse_body(c.Get("/api/face-labels"))["face_labels"].get<std::vector<int>>(), cli2);
    EXPECT_EQ(gate.cut_versions.size(), 2u);
  });
  ASSERT_GE(r.v2, 0) << "the requests did not get through";
}

/// label_margins of what `colorize` propagates for `scribbles` (before the cut, which the
/// margins do not read).
std::vector<double> command_line_margins(const Mesh& m, const std::string& scribbles) {
  Colorizer c(m, ColorizerOptions{});
  c.colorize(parse_scribbles(scribbles));
  return label_margins(c.last_probabilities());
}

/// Largest difference between served margins (null = NaN) and expected ones; +inf when a NaN
/// stands against a number or the sizes differ.
double margin_difference(const json& served, const std::vector<double>& want) {
  if (served.size() != want.size()) return INFINITY;
  double d = 0;
  for (size_t v = 0; v < want.size(); ++v) {
    if (served[v].is_null() != std::isnan(want[v])) return INFINITY;
    if (!served[v].is_null()) d = std::max(d, std::abs(served[v].get<double>() - want[v]));
  }
  return d;
}

TEST(HttpLazyCut, TheUncertaintyIsComputedOutsideTheLockForTheVersionAsked) {
  Gate gate;
  server::SessionOptions so;
  so.before_uncertainty = [&gate](long version) { gate.hold(version); };
  const Mesh m = server_mesh();
  const std::string first = two_strokes_json(m), second = quarter_strokes_json(m);
  // Version 1's margins are those of the command line's propagation of the first strokes.
  const std::vector<double> cli1 = command_line_margins(m, first), cli2 = command_line_margins(m, second);
  ASSERT_EQ(cli1.size(), cli2.size());
  double apart = 0;
  for (size_t v = 0; v < cli1.size(); ++v) apart = std::max(apart, std::abs(cli1[v] - cli2[v]));
  ASSERT_GT(apart, 0.1) << "both stroke sets give the same margins: the test could not tell them apart";
  HeldRequest r;
  run_held_request(so, gate, "/api/uncertainty", first, second, r, [&](httplib::Client& c) {
    ASSERT_FALSE(r.held.is_null()) << "the held uncertainty request failed";
    EXPECT_EQ(r.held["version"].get<long>(), r.v1);
    EXPECT_LT(margin_difference(r.held["margin"], cli1), 1e-6);
    ASSERT_FALSE(r.held["regions"].empty());
    // Asked again: version 2's.
    const json now = parse_body(c.Get("/api/uncertainty"));
    EXPECT_EQ(now["version"].get<long>(), r.v2);
    EXPECT_LT(margin_difference(now["margin"], cli2), 1e-6);
  });
  ASSERT_GE(r.v2, 0) << "the requests did not get through";
}

}  // namespace
}  // namespace polychrome::test
