// Shared helpers for the server tests: a small mesh, two-stroke scribbles, and a server on
// port 0 in this process.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

// Eigen before httplib: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen's headers.
#include "http_server.h"
#include "session.h"
#include "test_support.h"

#include <httplib.h>
#include <nlohmann/json.hpp>

namespace polychrome::test {

/// Icosphere level 3 (642 vertices, 1280 faces).
inline Mesh server_mesh() { return icosphere(3); }

/// The face whose centroid is farthest from face 0's centroid (the antipode on a sphere).
inline int far_face(const Mesh& m) {
  auto centroid = [&](int t) {
    const Tri& x = m.triangles[t];
    return Vec3((m.positions[x[0]] + m.positions[x[1]] + m.positions[x[2]]) / 3.0);
  };
  const Vec3 c0 = centroid(0);
  int best = 0;
  double dist = -1;
  for (int t = 0; t < m.num_triangles(); ++t)
    if ((centroid(t) - c0).norm() > dist) dist = (centroid(t) - c0).norm(), best = t;
  return m.triangle_face[best];
}

/// A red stroke on face 0 and a blue one on the far face, in the version-1 format.
inline std::string two_strokes_json(const Mesh& m, const std::string& a = "#ff0000", const std::string& b = "#0000ff") {
  nlohmann::json j = {{"format", "polychrome-scribbles"},
                      {"version", 1},
                      {"strokes",
                       {{{"color", a}, {"points", {{{"face", 0}, {"bary", {0.4, 0.3, 0.3}}}}}},
                        {{"color", b}, {"points", {{{"face", far_face(m)}, {"bary", {0.3, 0.4, 0.3}}}}}}}}};
  return j.dump();
}

inline std::string one_stroke_json(int face, const std::string& color) {
  nlohmann::json j = {{"format", "polychrome-scribbles"},
                      {"version", 1},
                      {"strokes", {{{"color", color}, {"points", {{{"face", face}, {"bary", {0.5, 0.25, 0.25}}}}}}}}};
  return j.dump();
}

/// A session and an HTTP server on a free port; the web folder is a fresh temp folder with
/// index.html and app.js, beside a "secret" file that must never be served.
struct RunningServer {
  std::string root = temp_dir();
  std::string web = root + "/web";
  std::string sessions = root + "/session";
  std::unique_ptr<server::Session> session;
  std::unique_ptr<server::HttpServer> http;
  int port = 0;

  explicit RunningServer(size_t max_body = 16u << 20, const std::string& initial = "") {
    std::filesystem::create_directories(web + "/assets");
    write_text(web + "/index.html", "<!doctype html><title>polychrome test</title>");
    write_text(web + "/app.js", "console.log('app');");
    write_text(web + "/assets/style.css", "body{}");
    write_text(root + "/secret.txt", "TOP-SECRET");
    std::error_code ec;
    std::filesystem::create_symlink(root + "/secret.txt", web + "/link.txt", ec);
    server::SessionOptions so;
    so.mesh_name = "sphere";
    so.session_dir = sessions;
    Mesh m = server_mesh();
    Scribbles s = initial.empty() ? Scribbles{} : parse_scribbles(initial);
    session = std::make_unique<server::Session>(std::move(m), std::move(s), so);
    session->start();
    server::HttpOptions ho;
    ho.port = 0;
    ho.web_dir = web;
    ho.max_body_bytes = max_body;
    http = std::make_unique<server::HttpServer>(*session, ho);
    http->start();
    port = http->port();
  }
  ~RunningServer() {
    http.reset();
    session.reset();
    std::error_code ec;
    std::filesystem::remove_all(root, ec);
  }
  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port);
    c.set_read_timeout(60, 0);
    return c;
  }
  bool ready() const { return session->wait_ready(60); }
};

inline nlohmann::json parse_body(const httplib::Result& r) { return nlohmann::json::parse(r->body); }

}  // namespace polychrome::test
