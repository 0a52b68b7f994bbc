// The app's session through a proxy (SessionOptions::proxy_faces, `serve --proxy`): a change
// first shows the proxy's answer transferred to the mesh (a "preview" version), then the idle
// thread's band at input resolution (a later "full resolution" version), which is what
// `polychrome colorize --proxy` writes for the same strokes: colors and face labels, read
// back from the CLI's output files.
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <mutex>

#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

#include "polychrome/io/read_mesh.h"
#include "polychrome/io/write_mesh.h"
#include "polychrome/multires/proxy_colorizer.h"
#include "polychrome/propagation/label_margin.h"
#include "server_fixture.h"
#include "session.h"

namespace polychrome::test {
namespace {

using server::Session;
using server::SessionOptions;

constexpr int kProxyFaces = 1280;

/// An icosphere of 5120 triangles with a bumpy radius (so that the simplification moves
/// geometry and the band has valleys to follow).
Mesh bumpy_sphere() {
  Mesh m = icosphere(4);
  for (Vec3& p : m.positions) p *= 1.0 + 0.15 * std::sin(5 * p.x()) * std::cos(4 * p.y());
  return m;
}

/// Strokes of `n` face points each, on face `face` and the faces after it (ids are spread over
/// the sphere by the subdivision's order, so each stroke is a few nearby points).
nlohmann::json stroke(int face, const std::string& color, int n = 3) {
  nlohmann::json pts = nlohmann::json::array();
  for (int i = 0; i < n; ++i) pts.push_back({{"face", face + i}, {"bary", {0.4, 0.3, 0.3}}});
  return {{"color", color}, {"points", pts}};
}

std::string scribbles_json(const std::vector<nlohmann::json>& strokes) {
  return nlohmann::json{{"format", "polychrome-scribbles"}, {"version", 1}, {"strokes", strokes}}.dump();
}

struct CliResult {
  std::vector<std::uint8_t> rgb;  ///< 3 per vertex, as written to the PLY
  std::vector<int> face_labels;
};

/// `polychrome colorize MESH --scribbles S --proxy kProxyFaces` (the CLI's proxy path, band included).
CliResult run_cli(const Mesh& mesh, const std::string& scribbles) {
  const std::string dir = temp_dir();
  write_mesh(dir + "/mesh.off", mesh);
  write_text(dir + "/s.json", scribbles);
  const std::string cmd = binary() + " colorize -q " + dir + "/mesh.off --scribbles " + dir + "/s.json -o " + dir +
                          "/out.ply --face-labels " + dir + "/labels.txt --no-cache --proxy " +
                          std::to_string(kProxyFaces);
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  CliResult r;
  const Mesh out = read_mesh(dir + "/out.ply");
  EXPECT_TRUE(out.colors.has_value());
  if (out.colors)
    for (const Vec3& c : *out.colors)
      for (int k = 0; k < 3; ++k) r.rgb.push_back(static_cast<std::uint8_t>(std::lround(255 * c[k])));
  r.face_labels = read_ints(dir + "/labels.txt");
  return r;
}

/// Largest per-channel difference, in 1/255.
int max_difference(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  EXPECT_EQ(a.size(), b.size());
  int d = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) d = std::max(d, std::abs(int(a[i]) - int(b[i])));
  return d;
}

SessionOptions proxied_options() {
  SessionOptions o;
  o.mesh_name = "bumpy";
  o.proxy_faces = kProxyFaces;
  return o;
}

TEST(ProxySession, PreviewThenTheFullResolutionAnswerOfTheCli) {
  const Mesh mesh = bumpy_sphere();
  const std::string s = scribbles_json({stroke(0, "#ff0000"), stroke(2000, "#0000ff"), stroke(4000, "#00ff00")});
  Session session(mesh, {}, proxied_options());
  session.start();
  ASSERT_TRUE(session.wait_ready(120));
  const auto st0 = nlohmann::json::parse(session.status_json());
  EXPECT_EQ(st0["proxy"]["faces"], kProxyFaces);
  EXPECT_EQ(st0["resolution"], "full");  // no strokes: the default colors are final

  // The preview: the proxy's propagation transferred to every vertex, as ProxyColorizer::solve
  // gives it without the band.
  const long v1 = session.set_scribbles_json(s);
  long shown = 0, flag_version = 0;
  std::vector<std::uint8_t> preview = session.colors_rgb8(&shown);
  const bool full_now = session.full_resolution(&flag_version);
  if (flag_version == v1) {
    EXPECT_FALSE(full_now) << "the change's own version is the preview";
  }
  const bool got_preview = shown == v1;  // else the idle thread was done before the colors were read
  ColorizerOptions copt;
  ProxyPathOptions po;
  po.simplification.target_faces = kProxyFaces;
  ProxyColorizer reference(mesh, copt, po);
  const Coloring transferred = reference.solve(parse_scribbles(s));
  if (got_preview) {
    std::vector<std::uint8_t> want;
    for (const Vec3& c : transferred.vertex_colors)
      for (int k = 0; k < 3; ++k) want.push_back(static_cast<std::uint8_t>(std::lround(255 * c[k])));
    EXPECT_LE(max_difference(preview, want), 1);
  }

  // The full-resolution answer arrives as a later version and equals the CLI's output.
  ASSERT_TRUE(session.wait_full_resolution(120));
  long full_version = 0;
  EXPECT_TRUE(session.full_resolution(&full_version));
  EXPECT_GT(full_version, v1);
  const auto st = nlohmann::json::parse(session.status_json());
  EXPECT_EQ(st["resolution"], "full");
  EXPECT_GT(st["proxy"]["band_vertices"].get<int>(), 0);
  const CliResult cli = run_cli(mesh, s);
  EXPECT_LE(max_difference(session.colors_rgb8(), cli.rgb), 1);
  const auto labels = nlohmann::json::parse(session.labels_json());
  EXPECT_EQ(labels["version"], full_version);
  EXPECT_EQ(labels["face_labels"].get<std::vector<int>>(), cli.face_labels);
  // The band changed the preview somewhere (else this test would not tell the two apart).
  if (got_preview) {
    EXPECT_GT(max_difference(session.colors_rgb8(), preview), 1);
  }
}

TEST(ProxySession, ABandComputedForOlderStrokesIsDropped) {
  const Mesh mesh = bumpy_sphere();
  Session session(mesh, {}, proxied_options());
  session.start();
  ASSERT_TRUE(session.wait_ready(120));
  // Two changes in a row: the band of the first (if it started) must not be shown for the second.
  session.set_scribbles_json(scribbles_json({stroke(0, "#ff0000"), stroke(2000, "#0000ff")}));
  const std::string last = scribbles_json({stroke(0, "#ff0000"), stroke(2000, "#0000ff"), stroke(4000, "#00ff00")});
  const long v = session.set_scribbles_json(last);
  ASSERT_TRUE(session.wait_full_resolution(120));
  long fv = 0;
  session.full_resolution(&fv);
  EXPECT_GT(fv, v);
  EXPECT_LE(max_difference(session.colors_rgb8(), run_cli(mesh, last).rgb), 1);
  // Undo goes back through a preview to the first state's full answer.
  session.undo();
  ASSERT_TRUE(session.wait_full_resolution(120));
  EXPECT_LE(max_difference(session.colors_rgb8(),
                           run_cli(mesh, scribbles_json({stroke(0, "#ff0000"), stroke(2000, "#0000ff")})).rgb),
            1);
}

TEST(ProxySession, ValleysAndUncertaintyAreAtInputResolution) {
  const Mesh mesh = bumpy_sphere();
  Session session(mesh, {}, proxied_options());
  session.start();
  ASSERT_TRUE(session.wait_ready(120));
  session.set_scribbles_json(scribbles_json({stroke(0, "#ff0000"), stroke(2000, "#0000ff")}));
  ASSERT_TRUE(session.wait_full_resolution(120));
  for (int t : session.valley_triangles()) {
    ASSERT_GE(t, 0);
    ASSERT_LT(t, mesh.num_triangles());
  }
  const auto u = nlohmann::json::parse(session.uncertainty_json());
  EXPECT_EQ(u["margin"].size(), size_t(mesh.num_vertices()));
  const Session::RegionsInput r = session.regions_input();
  EXPECT_EQ(r.probabilities.p.size(), size_t(mesh.num_vertices()) * 2);
  EXPECT_EQ(r.face_labels.size(), size_t(mesh.num_faces()));
}

TEST(ProxySession, ThePreviewsUncertaintyAndFaceLabelsAreTheTransferredProposals) {
  // While the band is held the preview is shown: its margins and face labels are read from the
  // proxy's probabilities transferred to every vertex (outside the session's lock), i.e. those of
  // ProxyColorizer::solve without the band.
  const Mesh mesh = bumpy_sphere();
  std::mutex m;
  std::condition_variable cv;
  bool open = false;
  SessionOptions o = proxied_options();
  o.before_band = [&] {
    std::unique_lock<std::mutex> lock(m);
    cv.wait_for(lock, std::chrono::seconds(60), [&] { return open; });
  };
  const std::string s = scribbles_json({stroke(0, "#ff0000"), stroke(2000, "#0000ff"), stroke(4000, "#00ff00")});
  Session session(mesh, {}, o);
  struct Release {
    std::mutex& m;
    std::condition_variable& cv;
    bool& open;
    ~Release() {
      std::lock_guard<std::mutex> lock(m);
      open = true;
      cv.notify_all();
    }
  } release{m, cv, open};
  session.start();
  ASSERT_TRUE(session.wait_ready(120));
  const long v = session.set_scribbles_json(s);
  ASSERT_FALSE(session.full_resolution());
  ProxyPathOptions po;
  po.simplification.target_faces = kProxyFaces;
  ProxyColorizer reference(mesh, ColorizerOptions{}, po);
  const Coloring proxied = reference.solve(parse_scribbles(s));
  const std::vector<double> want = label_margins(reference.probabilities());
  const auto u = nlohmann::json::parse(session.uncertainty_json());
  EXPECT_EQ(u["version"], v);
  ASSERT_EQ(u["margin"].size(), want.size());
  int compared = 0;
  for (size_t i = 0; i < want.size(); ++i) {
    ASSERT_EQ(u["margin"][i].is_null(), std::isnan(want[i])) << i;
    if (u["margin"][i].is_null()) continue;
    ASSERT_NEAR(u["margin"][i].get<double>(), want[i], 1e-9) << i;
    ++compared;
  }
  EXPECT_GT(compared, mesh.num_vertices() / 2);
  // The face labels of the preview: the transferred probabilities' after the cut, as
  // ProxyColorizer::solve gives them (the session's solves skip the cut; the request runs it).
  const auto labels = nlohmann::json::parse(session.labels_json());
  EXPECT_EQ(labels["version"], v);
  EXPECT_EQ(labels["face_labels"].get<std::vector<int>>(), proxied.face_labels);
  EXPECT_FALSE(session.full_resolution()) << "the band was not held: the test read the full-resolution answer";
}

#ifdef __linux__
TEST(ProxySession, TheBandAndTheWorkItSpawnsRunAtALowPriority) {
  // The band yields the cores to the next stroke: its thread is at nice 10, and a parallel loop
  // started inside it (as the band's own stages do) runs only on threads at nice 10, never on
  // TBB's shared workers at normal priority. The session's other threads keep their priority.
  std::mutex m;
  std::vector<int> nice_values;
  int hook_nice = -100;
  SessionOptions o = proxied_options();
  o.before_band = [&] {
    hook_nice = getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)));
    tbb::parallel_for(tbb::blocked_range<int>(0, 64, 1), [&](const tbb::blocked_range<int>&) {
      const int n = getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)));
      std::this_thread::sleep_for(std::chrono::milliseconds(2));  // long enough for a worker to steal
      std::lock_guard<std::mutex> lock(m);
      nice_values.push_back(n);
    });
  };
  const int before = getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)));
  Session session(bumpy_sphere(), {}, o);
  session.start();
  ASSERT_TRUE(session.wait_ready(120));
  session.set_scribbles_json(scribbles_json({stroke(0, "#ff0000"), stroke(2000, "#0000ff")}));
  ASSERT_TRUE(session.wait_full_resolution(120));
  EXPECT_EQ(hook_nice, 10);
  ASSERT_EQ(nice_values.size(), 64u);
  for (int n : nice_values) EXPECT_EQ(n, 10);
  EXPECT_EQ(getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid))), before);
  // A stroke's own parallel loops (in this thread) are not lowered.
  std::vector<int> stroke_nice(16, -100);
  tbb::parallel_for(0, 16, [&](int i) { stroke_nice[i] = getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid))); });
  for (int n : stroke_nice) EXPECT_EQ(n, before);
}
#endif

}  // namespace
}  // namespace polychrome::test
