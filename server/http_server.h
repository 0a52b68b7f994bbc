// polychrome server — the HTTP API and the app's files over one Session (cpp-httplib).
//
//   GET  /api/status          state, stage, progress, counts, timings (JSON)
//   GET  /api/scribbles       the current scribbles (version-1 format)
//   PUT  /api/scribbles       replace them (200 once the colors are updated; 400 keeps the old);
//                             ?version=N refuses with 409 unless N is the current version,
//                             ?source=NAME names the body in error messages
//   POST /api/undo, /api/redo step through the server-side history (409 at either end; ?version=N)
//   GET  /api/method, PUT /api/method {"method": "basic" | "full"}
//   GET  /api/geometry        binary positions, triangles, triangle → face (Session::geometry_binary)
//   GET  /api/colors          binary RGB8 per vertex (header X-Polychrome-Version)
//   GET  /api/labels          binary i32 per vertex: its leading label (status label_colors), -1 none
//   GET  /favicon.ico         the app's icon (SVG)
//   GET  /api/valleys         {"triangles": [...]} where valleys / feature lines pass
//   GET  /api/mesh.ply .glb .obj .off   the colored mesh, as `polychrome colorize` writes it;
//                             ?crisp=1: cut along the region borders, with face colors (exports.h)
//   GET  /api/mesh.3mf        multi-material 3MF (per-triangle extruder; ?crisp=1 as above)
//   GET  /api/crisp-geometry  binary crisp mesh + per-triangle labels (crisp_geometry_binary)
//   GET  /...                 the app (static files from the web folder only)
// Errors are {"error": "..."} with 400 bad input, 403 foreign host/origin, 404, 405, 409,
// 413 body over the limit, 415 not JSON, 500 solver failure, 503 still preprocessing.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "session.h"

namespace polychrome::server {

struct HttpOptions {
  std::string host = "127.0.0.1";            ///< address to listen on
  int port = 8765;                           ///< 0: any free port
  std::string web_dir;                       ///< "": find_web_dir()
  std::size_t max_body_bytes = 16u << 20;    ///< larger request bodies get 413
  int threads = 8;                           ///< request worker threads
  bool log_requests = false;                 ///< one line per request on stderr
};

class HttpServer {
 public:
  HttpServer(Session& session, HttpOptions options = {});
  ~HttpServer();  ///< stops and joins
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// Binds the socket; returns the port (the chosen one for port 0). Throws OutputError.
  int bind();
  /// Serves until stop() (binds first when bind() was not called).
  void run();
  /// run() in a background thread; returns once the socket is bound.
  void start();
  /// Stops serving (thread-safe, idempotent); run() returns.
  void stop();

  int port() const;
  /// "http://127.0.0.1:PORT/" (a wildcard host is shown as 127.0.0.1).
  std::string url() const;
  /// The folder the app is served from ("" when none was found: / then explains how to build it).
  const std::string& web_dir() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace polychrome::server
