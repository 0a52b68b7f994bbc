// The HTTP API end to end: a server on port 0 in this process, every endpoint through
// httplib::Client, the errors, the static files and the limits.
#include <atomic>
#include <cstring>
#include <thread>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "polychrome/error.h"
#include "polychrome/io/read_mesh.h"
#include "server_fixture.h"

namespace polychrome::test {
namespace {

using json = nlohmann::json;

constexpr const char* kJson = "application/json";

TEST(Http, StatusReportsPreprocessingThenReady) {
  RunningServer srv;
  auto c = srv.client();
  auto r = c.Get("/api/status");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), kJson);
  json st = parse_body(r);
  EXPECT_TRUE(st["state"] == "preprocessing" || st["state"] == "ready") << st;
  EXPECT_EQ(st["mesh"]["vertices"], 642);
  ASSERT_TRUE(srv.ready());
  st = parse_body(c.Get("/api/status"));
  EXPECT_EQ(st["state"], "ready");
  EXPECT_EQ(st["progress"], 1.0);
  EXPECT_TRUE(st["timings"].contains("preprocess"));
  EXPECT_EQ(st["session"]["file"], srv.sessions + "/scribbles.json");
}

TEST(Http, PutScribblesColorsTheMeshAndGetReturnsThem) {
  RunningServer srv;
  ASSERT_TRUE(srv.ready());
  auto c = srv.client();
  const Mesh m = server_mesh();
  auto before = c.Get("/api/colors");
  ASSERT_TRUE(before);
  ASSERT_EQ(before->body.size(), 3u * 642u);
  EXPECT_EQ(before->get_header_value("Content-Type"), "application/octet-stream");

  auto r = c.Put("/api/scribbles", two_strokes_json(m), kJson);
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  json reply = parse_body(r);
  EXPECT_EQ(reply["strokes"], 2);
  EXPECT_TRUE(reply["colored"].get<bool>());
  EXPECT_EQ(reply["scribbles"]["strokes"].size(), 2u);
  EXPECT_TRUE(reply["can_undo"].get<bool>());

  auto got = c.Get("/api/scribbles");
  ASSERT_EQ(got->status, 200);
  const Scribbles s = parse_scribbles(got->body);
  ASSERT_EQ(s.strokes.size(), 2u);
  EXPECT_EQ(s.strokes[0].color, "#ff0000");
  EXPECT_EQ(s.strokes[1].points[0].face, far_face(m));

  auto after = c.Get("/api/colors");
  ASSERT_EQ(after->body.size(), 3u * 642u);
  EXPECT_NE(after->body, before->body);
  EXPECT_EQ(after->get_header_value("X-Polychrome-Version"), std::to_string(reply["version"].get<long>()));
  for (size_t v = 0; v < 642; ++v) {
    ASSERT_EQ(static_cast<unsigned char>(after->body[3 * v + 1]), 0);  // red/blue mixtures only
    ASSERT_NEAR(static_cast<unsigned char>(after->body[3 * v]) + static_cast<unsigned char>(after->body[3 * v + 2]),
                255, 1);
  }
  // The session file holds the same scribbles.
  EXPECT_EQ(parse_scribbles(read_text(srv.sessions + "/scribbles.json")).strokes.size(), 2u);
}

TEST(Http, BadBodiesGet400AndLeaveTheSessionAlone) {
  RunningServer srv;
  ASSERT_TRUE(srv.ready());
  auto c = srv.client();
  const Mesh m = server_mesh();
  ASSERT_EQ(c.Put("/api/scribbles", two_strokes_json(m), kJson)->status, 200);
  const std::string scribbles = c.Get("/api/scribbles")->body;
  const std::string colors = c.Get("/api/colors")->body;
  const long version = parse_body(c.Get("/api/status"))["version"];

  const std::vector<std::pair<std::string, std::string>> bad = {
      {"malformed JSON", "{\"format\": \"polychrome-scribbles\", "},
      {"not an object", "[1, 2, 3]"},
      {"empty", ""},
      {"wrong format", R"({"format": "other", "version": 1, "strokes": []})"},
      {"future version", R"({"format": "polychrome-scribbles", "version": 99, "strokes": []})"},
      {"bad color", R"({"format": "polychrome-scribbles", "version": 1, "strokes": [{"color": "red", "points": [{"vertex": 1}]}]})"},
      {"face out of range", one_stroke_json(1280, "#00ff00")},
      {"negative face", one_stroke_json(-3, "#00ff00")},
      {"vertex out of range", R"({"format": "polychrome-scribbles", "version": 1, "strokes": [{"color": "#00ff00", "points": [{"vertex": 642}]}]})"},
      {"bary not summing to 1", R"({"format": "polychrome-scribbles", "version": 1, "strokes": [{"color": "#00ff00", "points": [{"face": 1, "bary": [0.9, 0.9, 0.9]}]}]})"},
      {"deep nesting", std::string(100000, '[') + std::string(100000, ']')},
  };
  for (const auto& [what, body] : bad) {
    auto r = c.Put("/api/scribbles", body, kJson);
    ASSERT_TRUE(r) << what;
    EXPECT_EQ(r->status, 400) << what << ": " << r->body;
    json e = parse_body(r);
    ASSERT_TRUE(e.contains("error")) << what;
    EXPECT_FALSE(e["error"].get<std::string>().empty()) << what;
  }
  // The face error names the place.
  EXPECT_NE(parse_body(c.Put("/api/scribbles", one_stroke_json(1280, "#00ff00"), kJson))["error"]
                .get<std::string>()
                .find("strokes[0]"),
            std::string::npos);
  EXPECT_EQ(c.Get("/api/scribbles")->body, scribbles);
  EXPECT_EQ(c.Get("/api/colors")->body, colors);
  EXPECT_EQ(parse_body(c.Get("/api/status"))["version"], version);

  // Not JSON by its Content-Type: 415 (a cross-site form cannot send application/json).
  EXPECT_EQ(c.Put("/api/scribbles", two_strokes_json(m), "text/plain")->status, 415);
}

TEST(Http, UndoRedoThroughTheApi) {
  RunningServer srv;
  ASSERT_TRUE(srv.ready());
  auto c = srv.client();
  auto r = c.Post("/api/undo");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 409);
  EXPECT_TRUE(parse_body(r).contains("error"));
  const std::string grey = c.Get("/api/colors")->body;
  ASSERT_EQ(c.Put("/api/scribbles", one_stroke_json(3, "#ff0000"), kJson)->status, 200);
  const std::string red = c.Get("/api/colors")->body;
  EXPECT_NE(red, grey);
  r = c.Post("/api/undo");
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(parse_body(r)["scribbles"]["strokes"].size(), 0u);
  EXPECT_EQ(c.Get("/api/colors")->body, grey);
  EXPECT_EQ(parse_scribbles(read_text(srv.sessions + "/scribbles.json")).strokes.size(), 0u);
  r = c.Post("/api/redo");
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(parse_body(r)["scribbles"]["strokes"].size(), 1u);
  EXPECT_EQ(c.Get("/api/colors")->body, red);
  EXPECT_EQ(c.Post("/api/redo")->status, 409);
}

TEST(Http, ChangesAgainstAStaleVersionAreRefusedWith409) {
  RunningServer srv;
  ASSERT_TRUE(srv.ready());
  auto c = srv.client();
  const long v0 = parse_body(c.Get("/api/status"))["version"].get<long>();
  // Page A adds a stroke against v0.
  auto r = c.Put(("/api/scribbles?version=" + std::to_string(v0)).c_str(), one_stroke_json(3, "#ff0000"), kJson);
  ASSERT_EQ(r->status, 200) << r->body;
  const long v1 = parse_body(r)["version"].get<long>();
  EXPECT_GT(v1, v0);
  // Page B, still at v0, would overwrite it: refused, nothing changes.
  r = c.Put(("/api/scribbles?version=" + std::to_string(v0)).c_str(), one_stroke_json(9, "#00ff00"), kJson);
  ASSERT_EQ(r->status, 409) << r->body;
  EXPECT_NE(parse_body(r)["error"].get<std::string>().find("changed elsewhere"), std::string::npos);
  const Scribbles now = parse_scribbles(c.Get("/api/scribbles")->body);
  ASSERT_EQ(now.strokes.size(), 1u);
  EXPECT_EQ(now.strokes[0].color, "#ff0000");
  EXPECT_EQ(parse_body(c.Get("/api/status"))["version"].get<long>(), v1);
  // Undo and redo against a stale version too.
  EXPECT_EQ(c.Post(("/api/undo?version=" + std::to_string(v0)).c_str())->status, 409);
  EXPECT_EQ(parse_scribbles(c.Get("/api/scribbles")->body).strokes.size(), 1u);
  r = c.Post(("/api/undo?version=" + std::to_string(v1)).c_str());
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(parse_body(r)["strokes"], 0);
  EXPECT_EQ(c.Post("/api/redo?version=x")->status, 400);
  // Without ?version a change applies to whatever is current (scripts, curl).
  EXPECT_EQ(c.Put("/api/scribbles", one_stroke_json(5, "#0000ff"), kJson)->status, 200);
}

TEST(Http, ErrorsNameTheSourceOfTheBody) {
  RunningServer srv;
  ASSERT_TRUE(srv.ready());
  auto c = srv.client();
  auto r = c.Put("/api/scribbles?source=my%20strokes.json", one_stroke_json(99999, "#ff0000"), kJson);
  ASSERT_EQ(r->status, 400);
  const std::string e = parse_body(r)["error"];
  EXPECT_EQ(e.rfind("my strokes.json", 0), 0u) << e;
  EXPECT_EQ(e.find("request body"), std::string::npos) << e;
}

TEST(Http, LabelsAreTheLeadingLabelPerVertex) {
  RunningServer srv;
  ASSERT_TRUE(srv.ready());
  auto c = srv.client();
  const Mesh m = server_mesh();
  auto none = c.Get("/api/labels");
  ASSERT_EQ(none->status, 200);
  ASSERT_EQ(none->body.size(), 4u * 642u);
  for (size_t v = 0; v < 642; ++v) ASSERT_EQ(reinterpret_cast<const std::int32_t*>(none->body.data())[v], -1);
  auto r = c.Put("/api/scribbles", two_strokes_json(m, "#ff0000", "#0000ff"), kJson);
  ASSERT_EQ(r->status, 200);
  const json st = parse_body(r);
  ASSERT_EQ(st["label_colors"], json({"#ff0000", "#0000ff"}));
  auto got = c.Get("/api/labels");
  const std::int32_t* l = reinterpret_cast<const std::int32_t*>(got->body.data());
  const std::string rgb = c.Get("/api/colors")->body;
  // The label of each vertex is the color that leads there: red where red > blue.
  for (size_t v = 0; v < 642; ++v) {
    const int red = static_cast<unsigned char>(rgb[3 * v]), blue = static_cast<unsigned char>(rgb[3 * v + 2]);
    if (std::abs(red - blue) < 4) continue;
    ASSERT_EQ(l[v], red > blue ? 0 : 1) << "vertex " << v;
  }
  // The stroke's own faces carry its label.
  for (int k : m.triangles[0]) EXPECT_EQ(l[k], 0);
}

TEST(Http, FaviconIsServed) {
  RunningServer srv;
  auto c = srv.client();
  for (const char* path : {"/favicon.ico", "/favicon.svg"}) {
    auto r = c.Get(path);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200) << path;
    EXPECT_EQ(r->get_header_value("Content-Type"), "image/svg+xml");
    EXPECT_EQ(r->body.rfind("<svg", 0), 0u);
  }
}

TEST(Http, MethodSwitch) {
  RunningServer srv;
  ASSERT_TRUE(srv.ready());
  auto c = srv.client();
  EXPECT_EQ(parse_body(c.Get("/api/method"))["method"], "full");
  ASSERT_EQ(c.Put("/api/scribbles", two_strokes_json(server_mesh()), kJson)->status, 200);
  auto r = c.Put("/api/method", R"({"method": "basic"})", kJson);
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(parse_body(r)["method"], "basic");
  EXPECT_EQ(parse_body(c.Get("/api/method"))["method"], "basic");
  for (const char* bad : {R"({"method": "fancy"})", R"({"method": 1})", R"({})", "nope", "[]"}) {
    auto e = c.Put("/api/method", bad, kJson);
    EXPECT_EQ(e->status, 400) << bad;
    EXPECT_TRUE(parse_body(e).contains("error")) << bad;
  }
  EXPECT_EQ(parse_body(c.Get("/api/method"))["method"], "basic");
  EXPECT_EQ(c.Put("/api/method", R"({"method": "full"})", kJson)->status, 200);
}

TEST(Http, GeometryMatchesTheMesh) {
  RunningServer srv;
  auto c = srv.client();
  auto r = c.Get("/api/geometry");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(r->body, srv.session->geometry_binary());
  std::uint32_t h[6];
  ASSERT_GE(r->body.size(), sizeof h);
  std::memcpy(h, r->body.data(), sizeof h);
  EXPECT_EQ(h[2], 642u);
  EXPECT_EQ(h[3], 1280u);
}

TEST(Http, ValleysAreTriangleIds) {
  RunningServer srv;
  ASSERT_TRUE(srv.ready());
  auto c = srv.client();
  auto r = c.Get("/api/valleys");
  ASSERT_EQ(r->status, 200) << r->body;
  json j = parse_body(r);
  ASSERT_TRUE(j["triangles"].is_array());
  for (const auto& t : j["triangles"]) {
    EXPECT_GE(t.get<int>(), 0);
    EXPECT_LT(t.get<int>(), 1280);
  }
}

TEST(Http, ExportsCarryTheSessionColors) {
  RunningServer srv;
  ASSERT_TRUE(srv.ready());
  auto c = srv.client();
  ASSERT_EQ(c.Put("/api/scribbles", two_strokes_json(server_mesh()), kJson)->status, 200);
  const std::string rgb = c.Get("/api/colors")->body;
  auto ply = c.Get("/api/mesh.ply");
  ASSERT_TRUE(ply);
  ASSERT_EQ(ply->status, 200);
  EXPECT_EQ(ply->body.rfind("ply\nformat binary_little_endian", 0), 0u);
  EXPECT_NE(ply->get_header_value("Content-Disposition").find("sphere-colored.ply"), std::string::npos);
  Mesh back = read_mesh_from_memory(ply->body, "export.ply");
  ASSERT_EQ(back.num_vertices(), 642);
  ASSERT_EQ(back.num_faces(), 1280);
  ASSERT_TRUE(back.colors);
  for (int v = 0; v < 642; ++v)
    for (int k = 0; k < 3; ++k)
      ASSERT_EQ(std::lround((*back.colors)[v][k] * 255.0), static_cast<unsigned char>(rgb[3 * v + k]))
          << "vertex " << v;

  auto glb = c.Get("/api/mesh.glb");
  ASSERT_EQ(glb->status, 200);
  ASSERT_GE(glb->body.size(), 20u);
  EXPECT_EQ(glb->body.substr(0, 4), "glTF");
  std::uint32_t version, length;
  std::memcpy(&version, glb->body.data() + 4, 4);
  std::memcpy(&length, glb->body.data() + 8, 4);
  EXPECT_EQ(version, 2u);
  EXPECT_EQ(length, glb->body.size());
  EXPECT_NE(glb->body.find("COLOR_0"), std::string::npos);
  EXPECT_EQ(glb->get_header_value("Content-Type"), "model/gltf-binary");

  EXPECT_EQ(c.Get("/api/mesh.obj")->status, 200);
  EXPECT_EQ(c.Get("/api/mesh.off")->status, 200);
  EXPECT_EQ(c.Get("/api/mesh.stl")->status, 404);
}

TEST(Http, StaticFilesComeOnlyFromTheWebFolder) {
  RunningServer srv;
  auto c = srv.client();
  auto r = c.Get("/");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_NE(r->body.find("polychrome test"), std::string::npos);
  EXPECT_EQ(r->get_header_value("Content-Type"), "text/html; charset=utf-8");
  r = c.Get("/app.js");
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/javascript; charset=utf-8");
  EXPECT_EQ(c.Get("/assets/style.css")->status, 200);
  EXPECT_EQ(c.Head("/app.js")->status, 200);

  for (const char* path :
       {"/../secret.txt", "/%2e%2e/secret.txt", "/%2E%2E/secret.txt", "/..%2fsecret.txt", "/..%2Fsecret.txt",
        "/assets/../../secret.txt", "/assets/%2e%2e/%2e%2e/secret.txt", "/assets%2f..%2f..%2fsecret.txt",
        "/%252e%252e/secret.txt", "/..%5csecret.txt", "/.%2e/secret.txt", "/link.txt", "/assets",
        "/%00index.html", "/index.html%00.js", "//etc/passwd", "/etc/passwd", "/missing.js"}) {
    auto e = c.Get(path);
    ASSERT_TRUE(e) << path;
    EXPECT_EQ(e->status, 404) << path;
    EXPECT_EQ(e->body.find("TOP-SECRET"), std::string::npos) << path;
  }
  EXPECT_EQ(c.Get("/api/nothing")->status, 404);
  EXPECT_TRUE(parse_body(c.Get("/api/nothing")).contains("error"));
}

// The request line as sent by a hostile client, byte for byte, over a plain socket.
std::string raw_request(int port, const std::string& request) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return "";
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string out;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0) {
    (void)!::write(fd, request.data(), request.size());
    char buf[4096];
    for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0;) out.append(buf, static_cast<size_t>(n));
  }
  ::close(fd);
  return out;
}

TEST(Http, RawTraversalRequestsAreRefused) {
  RunningServer srv;
  for (const char* target : {"/../secret.txt", "/../../../../etc/passwd", "/%2e%2e/secret.txt",
                             "/%2e%2e%2fsecret.txt", "/assets/..%2f..%2fsecret.txt", "/./../secret.txt",
                             "/assets/%2e%2e%2f%2e%2e%2fsecret.txt", "/..\\secret.txt", "/%2e%2e%5csecret.txt",
                             "/link.txt", "../secret.txt", "http://127.0.0.1/../secret.txt"}) {
    const std::string reply = raw_request(
        srv.port, std::string("GET ") + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
    ASSERT_FALSE(reply.empty()) << target;
    EXPECT_EQ(reply.rfind("HTTP/1.1 200", 0), std::string::npos) << target << ": " << reply.substr(0, 40);
    EXPECT_EQ(reply.find("TOP-SECRET"), std::string::npos) << target;
    EXPECT_EQ(reply.find("root:"), std::string::npos) << target;
  }
  // And the same connection type serves a good file.
  const std::string ok =
      raw_request(srv.port, "GET /app.js HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(ok.rfind("HTTP/1.1 200", 0), 0u) << ok.substr(0, 40);
}

TEST(Http, OversizeBodyGets413) {
  RunningServer srv(64 * 1024);
  ASSERT_TRUE(srv.ready());
  auto c = srv.client();
  ASSERT_EQ(c.Put("/api/scribbles", one_stroke_json(1, "#ff0000"), kJson)->status, 200);
  std::string big = R"({"format": "polychrome-scribbles", "version": 1, "strokes": [], "pad": ")" +
                    std::string(200 * 1024, 'x') + "\"}";
  auto r = c.Put("/api/scribbles", big, kJson);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 413);
  EXPECT_TRUE(parse_body(r).contains("error"));
  EXPECT_EQ(parse_scribbles(c.Get("/api/scribbles")->body).strokes.size(), 1u);
}

TEST(Http, ForeignHostsAndOriginsAreRefused) {
  RunningServer srv;
  ASSERT_TRUE(srv.ready());
  auto c = srv.client();
  // DNS rebinding: a page at evil.example resolving to 127.0.0.1.
  auto r = c.Get("/api/status", {{"Host", "evil.example:8765"}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 403);
  EXPECT_EQ(c.Get("/api/status", {{"Host", "localhost:" + std::to_string(srv.port)}})->status, 200);
  // A change from a foreign page (CSRF) is refused; the same origin is fine.
  r = c.Post("/api/undo", {{"Origin", "http://evil.example"}}, "", "text/plain");
  EXPECT_EQ(r->status, 403);
  const std::string self = "http://127.0.0.1:" + std::to_string(srv.port);
  r = c.Put("/api/scribbles", {{"Origin", self}}, one_stroke_json(2, "#ff0000"), kJson);
  EXPECT_EQ(r->status, 200) << r->body;
  r = c.Put("/api/scribbles", {{"Origin", "http://evil.example"}}, one_stroke_json(4, "#00ff00"), kJson);
  EXPECT_EQ(r->status, 403);
  EXPECT_EQ(parse_scribbles(c.Get("/api/scribbles")->body).strokes[0].points[0].face, 2);
}

TEST(Http, UnknownMethodsGet405) {
  RunningServer srv;
  auto c = srv.client();
  EXPECT_EQ(c.Delete("/api/scribbles")->status, 405);
  EXPECT_EQ(c.Post("/api/scribbles", "{}", kJson)->status, 405);
  EXPECT_EQ(c.Put("/index.html", "x", "text/plain")->status, 405);
}

TEST(Http, ConcurrentClientsSeeConsistentStates) {
  RunningServer srv;
  ASSERT_TRUE(srv.ready());
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < 6; ++i)
    threads.emplace_back([&, i] {
      auto c = srv.client();
      for (int k = 0; k < 6; ++k) {
        httplib::Result r = (i % 2 == 0)
                                ? c.Put("/api/scribbles", one_stroke_json((i * 211 + k * 7) % 1280, "#ff0000"), kJson)
                                : c.Get(k % 2 ? "/api/colors" : "/api/status");
        if (!r || r->status != 200) ++failures;
        if (r && r->status == 200 && k % 2 && i % 2) {
          if (r->body.size() != 3u * 642u) ++failures;
        }
      }
      if (i == 5) {  // interleave a bad request: it must not disturb the others
        auto bad = c.Put("/api/scribbles", "{oops", kJson);
        if (!bad || bad->status != 400) ++failures;
      }
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(failures.load(), 0);
  auto c = srv.client();
  EXPECT_EQ(parse_body(c.Get("/api/status"))["version"], 1 + 3 * 6);
  EXPECT_EQ(parse_scribbles(c.Get("/api/scribbles")->body).strokes.size(), 1u);
}

TEST(Http, RequestsDuringPreprocessingAreAnswered) {
  // The status answers at once while preprocessing; valleys need it done (503 until then).
  RunningServer srv;
  auto c = srv.client();
  auto v = c.Get("/api/valleys");
  ASSERT_TRUE(v);
  EXPECT_TRUE(v->status == 200 || v->status == 503) << v->status;
  if (v->status == 503) {
    EXPECT_TRUE(parse_body(v).contains("error"));
  }
  ASSERT_TRUE(srv.ready());
  EXPECT_EQ(c.Get("/api/valleys")->status, 200);
}

TEST(Http, BindingATakenPortFails) {
  RunningServer srv;
  server::HttpOptions ho;
  ho.port = srv.port;
  server::HttpServer second(*srv.session, ho);
  EXPECT_THROW(second.bind(), OutputError);
}

TEST(Http, StopBeforeRunReturnsPromptly) {
  RunningServer srv;
  server::HttpOptions ho;
  ho.port = 0;
  server::HttpServer s(*srv.session, ho);
  s.bind();
  s.stop();
  s.run();  // returns at once
  SUCCEED();
}

}  // namespace
}  // namespace polychrome::test
