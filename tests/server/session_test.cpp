// The server's session without HTTP: history, solving, saving, resuming, the binary geometry.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>

#include "polychrome/error.h"
#include "polychrome/propagation/colorizer.h"
#include "server_fixture.h"
#include "session.h"
#include "session_store.h"
#include "static_files.h"

namespace polychrome::test {
namespace {

namespace fs = std::filesystem;
using server::Session;
using server::SessionOptions;

SessionOptions options_in(const std::string& dir) {
  SessionOptions o;
  o.mesh_name = "sphere";
  o.session_dir = dir;
  return o;
}

// Every color of a red/blue propagation is a convex combination of the two (algorithm notes:
// the weights are a random walk's absorption probabilities): g = 0 and r + b = 255 (±1 rounding).
void expect_red_blue_mixture(const std::vector<std::uint8_t>& rgb) {
  for (size_t v = 0; 3 * v < rgb.size(); ++v) {
    ASSERT_EQ(rgb[3 * v + 1], 0) << "vertex " << v;
    ASSERT_NEAR(rgb[3 * v] + rgb[3 * v + 2], 255, 1) << "vertex " << v;
  }
}

TEST(Session, StartsWithTheDefaultColorAndNoHistory) {
  const std::string dir = temp_dir();
  Session s(server_mesh(), {}, options_in(dir));
  const auto rgb = s.colors_rgb8();
  ASSERT_EQ(rgb.size(), 3u * 642u);
  for (auto c : rgb) EXPECT_EQ(c, 128);
  EXPECT_THROW(s.undo(), server::HistoryError);
  EXPECT_THROW(s.redo(), server::HistoryError);
  EXPECT_THROW(s.valley_triangles(), server::NotReadyError);
  const auto st = nlohmann::json::parse(s.status_json());
  EXPECT_EQ(st["state"], "preprocessing");
  EXPECT_EQ(st["mesh"]["vertices"], 642);
  EXPECT_EQ(st["mesh"]["faces"], 1280);
  EXPECT_EQ(st["strokes"], 0);
  EXPECT_FALSE(st["can_undo"].get<bool>());
  // The empty initial state is saved at once.
  EXPECT_TRUE(file_exists(dir + "/scribbles.json"));
}

TEST(Session, StrokesColorTheVerticesUnderThem) {
  const Mesh m = server_mesh();
  Session s(m, {}, options_in(temp_dir()));
  s.preprocess();
  ASSERT_EQ(s.state(), server::SessionState::Ready);
  s.set_scribbles_json(two_strokes_json(m));
  const auto rgb = s.colors_rgb8();
  expect_red_blue_mixture(rgb);
  // One vertex of face 0 is constrained to pure red, one of the far face to pure blue.
  auto has_pure = [&](int face, int r, int b) {
    for (int k = m.face_offsets[face]; k < m.face_offsets[face + 1]; ++k) {
      const int v = m.face_vertices[k];
      if (rgb[3 * v] == r && rgb[3 * v + 2] == b) return true;
    }
    return false;
  };
  EXPECT_TRUE(has_pure(0, 255, 0));
  EXPECT_TRUE(has_pure(far_face(m), 0, 255));
  const auto st = nlohmann::json::parse(s.status_json());
  EXPECT_EQ(st["strokes"], 2);
  EXPECT_EQ(st["labels"], 2);
  EXPECT_TRUE(st["colored"].get<bool>());
  EXPECT_EQ(st["uncolored_vertices"], 0);
  EXPECT_GE(st["constrained_vertices"].get<int>(), 2);
}

TEST(Session, InvalidScribblesKeepThePreviousState) {
  const Mesh m = server_mesh();
  const std::string dir = temp_dir();
  Session s(m, {}, options_in(dir));
  s.preprocess();
  s.set_scribbles_json(two_strokes_json(m));
  const std::string before = s.scribbles_json();
  const auto colors_before = s.colors_rgb8();
  const long version = s.version();
  EXPECT_THROW(s.set_scribbles_json("{not json"), InputError);
  EXPECT_THROW(s.set_scribbles_json(R"({"format": "something-else", "version": 1, "strokes": []})"), InputError);
  EXPECT_THROW(s.set_scribbles_json(one_stroke_json(1280, "#00ff00")), InputError);  // face out of range
  EXPECT_THROW(s.set_scribbles_json(one_stroke_json(-1, "#00ff00")), InputError);
  EXPECT_EQ(s.scribbles_json(), before);
  EXPECT_EQ(s.colors_rgb8(), colors_before);
  EXPECT_EQ(s.version(), version);
  EXPECT_EQ(parse_scribbles(read_text(dir + "/scribbles.json")).strokes.size(), 2u);
}

TEST(Session, UndoRedoWalkTheHistoryAndSaveEachStep) {
  const Mesh m = server_mesh();
  const std::string dir = temp_dir();
  Session s(m, {}, options_in(dir));
  s.preprocess();
  s.set_scribbles_json(one_stroke_json(0, "#ff0000"));
  const auto one = s.colors_rgb8();
  s.set_scribbles_json(two_strokes_json(m));
  const auto two = s.colors_rgb8();
  EXPECT_NE(one, two);
  auto saved_strokes = [&] { return parse_scribbles(read_text(dir + "/scribbles.json")).strokes.size(); };
  EXPECT_EQ(saved_strokes(), 2u);
  s.undo();
  EXPECT_EQ(s.scribbles().strokes.size(), 1u);
  EXPECT_EQ(s.colors_rgb8(), one);
  EXPECT_EQ(saved_strokes(), 1u);
  s.undo();
  EXPECT_EQ(s.scribbles().strokes.size(), 0u);
  for (auto c : s.colors_rgb8()) ASSERT_EQ(c, 128);
  EXPECT_EQ(saved_strokes(), 0u);
  EXPECT_THROW(s.undo(), server::HistoryError);
  s.redo();
  s.redo();
  EXPECT_EQ(s.colors_rgb8(), two);
  EXPECT_THROW(s.redo(), server::HistoryError);
  // A new state after an undo drops the redo states.
  s.undo();
  s.set_scribbles_json(one_stroke_json(5, "#00ff00"));
  EXPECT_THROW(s.redo(), server::HistoryError);
}

TEST(Session, HistoryKeepsAtMostTheLimit) {
  SessionOptions o = options_in("");
  o.history_limit = 3;
  Session s(server_mesh(), {}, o);
  s.preprocess();
  for (int k = 0; k < 6; ++k) s.set_scribbles_json(one_stroke_json(k, "#ff0000"));
  for (int k = 0; k < 3; ++k) s.undo();
  EXPECT_EQ(s.scribbles().strokes[0].points[0].face, 2);  // three steps back from face 5
  EXPECT_THROW(s.undo(), server::HistoryError);
  for (int k = 0; k < 3; ++k) s.redo();
  EXPECT_EQ(s.scribbles().strokes[0].points[0].face, 5);
}

TEST(Session, HistoryStatesKeepTheirOwnStrokes) {
  // Shared storage between states must not leak changes from one state into another.
  const Mesh m = server_mesh();
  Session s(m, {}, options_in(""));
  s.preprocess();
  Scribbles a = parse_scribbles(two_strokes_json(m));
  s.set_scribbles(a);
  Scribbles b = a;
  b.strokes[0].color = "#00ff00";
  b.strokes[0].rgb = Vec3(0, 1, 0);
  b.strokes.push_back(a.strokes[1]);
  s.set_scribbles(b);
  Scribbles c = b;
  c.strokes.erase(c.strokes.begin());
  s.set_scribbles(c);
  s.undo();
  EXPECT_EQ(s.scribbles_json(), scribbles_to_json(b));
  s.undo();
  EXPECT_EQ(s.scribbles_json(), scribbles_to_json(a));
  s.redo();
  s.redo();
  EXPECT_EQ(s.scribbles_json(), scribbles_to_json(c));
}

TEST(Session, ScribblesSentDuringPreprocessingAreColoredWhenReady) {
  const Mesh m = server_mesh();
  Session s(m, {}, options_in(temp_dir()));
  s.set_scribbles_json(two_strokes_json(m));  // before the preprocessing ran
  EXPECT_FALSE(nlohmann::json::parse(s.status_json())["colored"].get<bool>());
  for (auto c : s.colors_rgb8()) ASSERT_EQ(c, 128);
  s.start();
  ASSERT_TRUE(s.wait_ready(120));
  EXPECT_TRUE(nlohmann::json::parse(s.status_json())["colored"].get<bool>());
  expect_red_blue_mixture(s.colors_rgb8());
}

TEST(Session, MethodSwitchKeepsScribblesAndStaysInGamut) {
  const Mesh m = server_mesh();
  Session s(m, {}, options_in(temp_dir()));
  s.preprocess();
  s.set_scribbles_json(two_strokes_json(m));
  s.set_method(Method::Basic);
  EXPECT_EQ(s.method(), Method::Basic);
  expect_red_blue_mixture(s.colors_rgb8());
  EXPECT_EQ(nlohmann::json::parse(s.status_json())["method"], "basic");
  s.set_method(Method::Full);
  expect_red_blue_mixture(s.colors_rgb8());
}

TEST(Session, FeatureLinesReachTheValleyTriangles) {
  const Mesh m = server_mesh();
  Session s(m, {}, options_in(temp_dir()));
  s.preprocess();
  const auto before = s.valley_triangles();
  nlohmann::json j = nlohmann::json::parse(two_strokes_json(m));
  j["feature_lines"] = {{{"points", {{{"face", 100}, {"bary", {0.2, 0.3, 0.5}}}, {{"face", 130}, {"bary", {0.2, 0.3, 0.5}}}}}}};
  s.set_scribbles_json(j.dump());
  const auto after = s.valley_triangles();
  // The triangles of faces 100 and 130 (one triangle per face here) are valley triangles now.
  EXPECT_TRUE(std::binary_search(after.begin(), after.end(), 100));
  EXPECT_TRUE(std::binary_search(after.begin(), after.end(), 130));
  EXPECT_GT(after.size(), before.size());
  s.undo();
  EXPECT_EQ(s.valley_triangles(), before);
}

TEST(Session, GeometryBinaryHasTheDocumentedLayout) {
  const Mesh m = server_mesh();
  Session s(m, {}, options_in(""));
  const std::string g = s.geometry_binary();
  const size_t V = 642, T = 1280;
  ASSERT_EQ(g.size(), 24 + 4 * (3 * V + 3 * T + T));
  std::uint32_t h[6];
  std::memcpy(h, g.data(), sizeof h);
  EXPECT_EQ(h[0], 0x4D4F4547u);
  EXPECT_EQ(std::string(g.data(), 4), "GEOM");  // little-endian magic reads as text
  EXPECT_EQ(h[1], 1u);
  EXPECT_EQ(h[2], V);
  EXPECT_EQ(h[3], T);
  EXPECT_EQ(h[4], T);
  float p[3];
  std::memcpy(p, g.data() + 24 + 12 * 7, 12);
  for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(p[k], static_cast<float>(m.positions[7][k]));
  std::uint32_t t[3];
  std::memcpy(t, g.data() + 24 + 12 * V + 12 * 9, 12);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(t[k], static_cast<std::uint32_t>(m.triangles[9][k]));
  std::uint32_t f;
  std::memcpy(&f, g.data() + 24 + 12 * V + 12 * T + 4 * 11, 4);
  EXPECT_EQ(f, 11u);
}

TEST(Session, NoSessionFolderMeansNothingIsWritten) {
  Session s(server_mesh(), {}, options_in(""));
  EXPECT_EQ(s.scribbles_path(), "");
  s.set_scribbles_json(one_stroke_json(0, "#ff0000"));
  EXPECT_EQ(nlohmann::json::parse(s.status_json())["session"]["file"], "");
}

TEST(Session, RefusesInitialScribblesThatDoNotFitTheMesh) {
  EXPECT_THROW(Session(server_mesh(), parse_scribbles(one_stroke_json(5000, "#ff0000")), options_in("")), InputError);
}

TEST(Session, ConcurrentChangesAndReadsStayConsistent) {
  const Mesh m = server_mesh();
  Session s(m, {}, options_in(temp_dir()));
  s.preprocess();
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i)
    threads.emplace_back([&, i] {
      for (int k = 0; k < 5; ++k) {
        s.set_scribbles_json(one_stroke_json((i * 97 + k * 13) % 1280, i % 2 ? "#ff0000" : "#00ff00"));
        (void)s.colors_rgb8();
        EXPECT_TRUE(nlohmann::json::parse(s.status_json()).is_object());
      }
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(s.version(), 21);  // 20 changes + the solve of the initial state once ready
  EXPECT_EQ(s.scribbles().strokes.size(), 1u);
}

TEST(Session, ErasingALargeStrokeAnswersAtOnceThenPublishesTheExactColors) {
  // A 700-vertex cap stroke (beyond an update: an approximate first answer) beside two small
  // strokes; once its exact colors are published, the cap is erased: the session answers with a
  // new version at once (no refactorization in the request), and its idle thread publishes the
  // exact colors as the next version, equal to a from-scratch colorization.
  const Mesh m = icosphere(5);
  std::vector<int> by_z(m.num_vertices());
  for (int v = 0; v < m.num_vertices(); ++v) by_z[v] = v;
  std::sort(by_z.begin(), by_z.end(), [&](int a, int b) { return m.positions[a].z() > m.positions[b].z(); });
  nlohmann::json cap = nlohmann::json::array(), low = nlohmann::json::array(), side = nlohmann::json::array();
  for (int i = 0; i < 700; ++i) cap.push_back({{"vertex", by_z[i]}});
  low.push_back({{"vertex", by_z.back()}});
  side.push_back({{"vertex", by_z[m.num_vertices() / 2]}});
  auto scribbles = [&](bool with_cap) {
    nlohmann::json strokes = {{{"color", "#ff0000"}, {"points", low}}, {{"color", "#0000ff"}, {"points", side}}};
    if (with_cap) strokes.push_back({{"color", "#00ff00"}, {"points", cap}});
    return nlohmann::json{{"format", "polychrome-scribbles"}, {"version", 1}, {"strokes", strokes}}.dump();
  };
  SessionOptions o = options_in(temp_dir());
  // Only the row limit (600 changed vertices): on a mesh this small a refactorization costs less
  // than a large update, so the cost limit alone would refactorize at once.
  o.colorizer.solver.max_incremental_cost = 1e9;
  Session s(m, {}, o);
  s.start();
  ASSERT_TRUE(s.wait_ready(600));
  auto wait_for_version = [&](long v) {
    for (int i = 0; i < 6000 && s.version() < v; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return s.version();
  };
  const long drawn = s.set_scribbles_json(scribbles(true));
  EXPECT_EQ(wait_for_version(drawn + 1), drawn + 1) << "the cap's exact colors were not published";
  const long erased = s.set_scribbles_json(scribbles(false));
  EXPECT_EQ(erased, drawn + 2);
  EXPECT_EQ(wait_for_version(erased + 1), erased + 1) << "the exact colors after the erase were not published";
  long version = 0;
  const auto rgb = s.colors_rgb8(&version);
  EXPECT_EQ(version, erased + 1);
  Colorizer ref(m, ColorizerOptions{});  // the library's default: exact at once
  const Coloring c = ref.colorize(parse_scribbles(scribbles(false)));
  for (int v = 0; v < m.num_vertices(); ++v)
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(rgb[3 * v + k], std::lround(255 * c.vertex_colors[v][k]), 1) << "vertex " << v;
}

// ---------------------------------------------------------------- session folders

TEST(SessionStore, FingerprintFollowsPathAndBytes) {
  const std::string dir = temp_dir();
  write_text(dir + "/a.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  write_text(dir + "/b.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  const std::string a = server::mesh_fingerprint(dir + "/a.off");
  EXPECT_EQ(a.size(), 16u);
  EXPECT_EQ(a, server::mesh_fingerprint(dir + "/a.off"));
  EXPECT_NE(a, server::mesh_fingerprint(dir + "/b.off"));  // same bytes, other path
  write_text(dir + "/a.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 2 0\n3 0 1 2\n");
  EXPECT_NE(a, server::mesh_fingerprint(dir + "/a.off"));  // same path, other bytes
  EXPECT_THROW(server::mesh_fingerprint(dir + "/missing.off"), InputError);
}

TEST(SessionStore, DefaultFolderHonorsXdgStateHome) {
  const std::string dir = temp_dir();
  write_text(dir + "/a.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  const char* old = std::getenv("XDG_STATE_HOME");
  const std::string saved = old ? old : "";
  setenv("XDG_STATE_HOME", (dir + "/state").c_str(), 1);
  EXPECT_EQ(server::default_session_dir(dir + "/a.off"),
            dir + "/state/polychrome/sessions/" + server::mesh_fingerprint(dir + "/a.off"));
  setenv("XDG_STATE_HOME", "relative/path", 1);  // the spec ignores relative values
  EXPECT_NE(server::sessions_root().find("/.local/state/polychrome/sessions"), std::string::npos);
  if (old) setenv("XDG_STATE_HOME", saved.c_str(), 1);
  else unsetenv("XDG_STATE_HOME");
}

TEST(SessionStore, ResumesValidScribblesAndSetsBadOnesAside) {
  const Mesh m = server_mesh();
  const std::string dir = temp_dir();
  std::string warning;
  EXPECT_FALSE(server::resume_scribbles(dir, m, &warning));
  EXPECT_EQ(warning, "");
  write_text(dir + "/scribbles.json", two_strokes_json(m));
  auto s = server::resume_scribbles(dir, m, &warning);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->strokes.size(), 2u);
  // Out of range for this mesh: not resumed, kept beside.
  write_text(dir + "/scribbles.json", one_stroke_json(99999, "#ff0000"));
  EXPECT_FALSE(server::resume_scribbles(dir, m, &warning));
  EXPECT_NE(warning.find("unusable"), std::string::npos) << warning;
  EXPECT_FALSE(file_exists(dir + "/scribbles.json"));
  EXPECT_TRUE(file_exists(dir + "/scribbles.json.unusable"));
  // Given other scribbles, the session's are copied aside first.
  write_text(dir + "/scribbles.json", two_strokes_json(m));
  EXPECT_EQ(server::keep_previous_scribbles(dir), dir + "/scribbles.previous.json");
  EXPECT_EQ(read_text(dir + "/scribbles.previous.json"), two_strokes_json(m));
}

TEST(Session, ProgressMovesWithinTheLongStages) {
  std::vector<std::pair<std::string, double>> seen;
  SessionOptions o = options_in("");
  o.colorizer.progress = [&seen](const std::string& stage, double f) { seen.emplace_back(stage, f); };
  Session s(server_mesh(), Scribbles{}, o);
  s.preprocess();
  for (const char* stage : {"curvature", "descriptors", "distances", "valleys", "field"}) {
    double last = -1;
    bool inside = false;
    for (const auto& [name, f] : seen)
      if (name == stage) {
        inside = inside || (f > 0 && f < 1);
        if (last >= 0 && f > 0) {
          EXPECT_GE(f, last) << stage;  // never backwards (0 restarts a stage)
        }
        last = f;
      }
    EXPECT_TRUE(inside) << stage << " reports no progress between 0 and 1";
  }
}

TEST(SessionStore, AnotherMeshsScribblesAreNotResumed) {
  const std::string dir = temp_dir();
  const Mesh a = server_mesh();
  {
    Session s(a, parse_scribbles(two_strokes_json(a)), options_in(dir));
    EXPECT_EQ(s.mesh_hash().size(), 16u);
    EXPECT_EQ(server::recorded_mesh_hash(dir), s.mesh_hash());
  }
  // Same mesh: resumed.
  std::string warning;
  ASSERT_TRUE(server::resume_scribbles(dir, a, &warning));
  // A different mesh with as many faces (the ids would all be in range): not resumed, kept.
  Mesh b = a;
  for (Vec3& p : b.positions) p *= 2.0;
  EXPECT_FALSE(server::resume_scribbles(dir, b, &warning));
  EXPECT_NE(warning.find("another mesh"), std::string::npos) << warning;
  EXPECT_FALSE(file_exists(dir + "/scribbles.json"));
  const std::string aside = dir + "/scribbles.mesh-" + server::recorded_mesh_hash(dir) + ".json";
  EXPECT_TRUE(file_exists(aside)) << aside;
  EXPECT_EQ(parse_scribbles(read_text(aside)).strokes.size(), 2u);
  // The new mesh's session then records its own hash.
  Session s(b, Scribbles{}, options_in(dir));
  EXPECT_EQ(server::recorded_mesh_hash(dir), s.mesh_hash());
  EXPECT_NE(server::recorded_mesh_hash(dir), "");
}

// ---------------------------------------------------------------- static files

TEST(StaticFiles, ResolvesOnlyRegularFilesInsideTheFolder) {
  const std::string root = temp_dir();
  const std::string web = root + "/web";
  fs::create_directories(web + "/sub");
  write_text(web + "/index.html", "x");
  write_text(web + "/sub/a.js", "x");
  write_text(web + "/.hidden", "x");
  write_text(root + "/secret.txt", "x");
  write_text(root + "/web-evil.txt", "x");  // shares the folder's name as a prefix
  fs::create_symlink(root + "/secret.txt", web + "/link.txt");
  const std::string canon = fs::canonical(web).string();
  EXPECT_EQ(server::resolve_static_path(web, "/"), canon + "/index.html");
  EXPECT_EQ(server::resolve_static_path(web, "/index.html"), canon + "/index.html");
  EXPECT_EQ(server::resolve_static_path(web, "/sub/a.js"), canon + "/sub/a.js");
  for (const char* bad : {"/../secret.txt", "/sub/../../secret.txt", "/sub/../index.html", "/./index.html",
                          "//etc/passwd", "/sub//a.js", "/.hidden", "/link.txt", "/sub", "/missing.js",
                          "/..\\secret.txt", "/%2e%2e/secret.txt", "/../web-evil.txt", "index.html", "",
                          "/sub/a.js\n", "/C:/x"})
    EXPECT_EQ(server::resolve_static_path(web, bad), "") << bad;
  EXPECT_EQ(server::resolve_static_path("", "/index.html"), "");
}

TEST(StaticFiles, FindsTheFolderFromTheArgumentOrTheEnvironment) {
  const std::string web = temp_dir();
  write_text(web + "/index.html", "x");
  EXPECT_EQ(server::find_web_dir(web), fs::canonical(web).string());
  setenv("POLYCHROME_WEB_DIR", web.c_str(), 1);
  EXPECT_EQ(server::find_web_dir(temp_dir()), fs::canonical(web).string());  // empty folder skipped
  unsetenv("POLYCHROME_WEB_DIR");
  EXPECT_EQ(server::mime_type("a/b.JS"), "application/javascript; charset=utf-8");
  EXPECT_EQ(server::mime_type("index.html"), "text/html; charset=utf-8");
  EXPECT_EQ(server::mime_type("x.bin"), "application/octet-stream");
}

}  // namespace
}  // namespace polychrome::test
