// polychrome server — HTTP routes over a Session (see http_server.h).
#include "http_server.h"

#include <atomic>
#include <cstdlib>
#include <chrono>
#include <condition_variable>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include <httplib.h>
#include <sys/socket.h>
#include <nlohmann/json.hpp>

#include "exports.h"
#include "polychrome/error.h"
#include "static_files.h"

namespace polychrome::server {

using json = nlohmann::json;
using httplib::Request;
using httplib::Response;

namespace {

const char* reason(int status) {
  switch (status) {
    case 400: return "bad request";
    case 403: return "forbidden";
    case 404: return "not found";
    case 405: return "method not allowed";
    case 409: return "conflict";
    case 411: return "length required";
    case 413: return "request body too large";
    case 414: return "URI too long";
    case 415: return "unsupported media type: send application/json";
    case 416: return "range not satisfiable";
    case 500: return "internal error";
    case 503: return "not ready";
    default: return "error";
  }
}

void send_json(Response& res, const json& j, int status = 200) {
  res.status = status;
  res.set_content(j.dump(), "application/json");
}

void send_error(Response& res, int status, const std::string& message) {
  send_json(res, {{"error", message}}, status);
}

/// Runs a route, mapping the library's exceptions to status codes with the message.
template <class F>
httplib::Server::Handler guarded(F f) {
  return [f](const Request& req, Response& res) {
    try {
      f(req, res);
    } catch (const InputError& e) {
      send_error(res, 400, e.what());
    } catch (const NotReadyError& e) {
      send_error(res, 503, e.what());
    } catch (const HistoryError& e) {
      send_error(res, 409, e.what());
    } catch (const VersionConflict& e) {
      send_error(res, 409, e.what());
    } catch (const SolverError& e) {
      send_error(res, 500, std::string("solver: ") + e.what());
    } catch (const std::bad_alloc&) {
      send_error(res, 500, "out of memory");
    } catch (const std::exception& e) {
      send_error(res, 500, e.what());
    }
  };
}

bool is_json_request(const Request& req) {
  const std::string ct = req.get_header_value("Content-Type");
  return ct.rfind("application/json", 0) == 0;
}

/// "localhost:8765" → "localhost"; "[::1]:80" → "[::1]".
std::string host_name(const std::string& host_header) {
  if (!host_header.empty() && host_header[0] == '[') {
    const size_t close = host_header.find(']');
    return close == std::string::npos ? host_header : host_header.substr(0, close + 1);
  }
  const size_t colon = host_header.find(':');
  return colon == std::string::npos ? host_header : host_header.substr(0, colon);
}

bool is_loopback_name(const std::string& name) {
  return name == "localhost" || name == "[::1]" || name.rfind("127.", 0) == 0;
}

bool is_loopback_bind(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// ?version=N: the version a change was made against (kAnyVersion when absent).
long base_version(const Request& req) {
  if (!req.has_param("version")) return kAnyVersion;
  const std::string v = req.get_param_value("version");
  char* end = nullptr;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || n < 0) throw InputError("?version", "", "'" + v + "' is not a version number");
  return n;
}

/// ?source=NAME: what the body is called in error messages (a loaded file's name).
std::string body_source(const Request& req) {
  if (!req.has_param("source")) return "request body";
  std::string name = req.get_param_value("source");
  if (name.size() > 200) name.resize(200);
  for (char& c : name)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  return name.empty() ? "request body" : name;
}

const char* kFavicon = R"(<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 32 32">
<circle cx="11" cy="12" r="8" fill="#e6194b"/><circle cx="21" cy="12" r="8" fill="#3cb44b" fill-opacity=".85"/>
<circle cx="16" cy="21" r="8" fill="#4363d8" fill-opacity=".85"/></svg>
)";

const char* kNotBuilt = R"(<!doctype html><meta charset="utf-8"><title>polychrome</title>
<h1>polychrome</h1><p>The browser app is not built. Build it with</p>
<pre>cd web &amp;&amp; npm install &amp;&amp; npm run build</pre>
<p>or point <code>POLYCHROME_WEB_DIR</code> at a built <code>web/dist</code>. The API answers at
<a href="/api/status">/api/status</a>.</p>
)";

}  // namespace

struct HttpServer::Impl {
  Session& session;
  HttpOptions options;
  std::string web_dir;
  httplib::Server http;
  std::thread thread;
  std::atomic<int> port{-1};
  bool bound = false;
  // httplib's stop() only acts on a running loop: these make stop() before or during the
  // start of run() still end it.
  std::atomic<bool> stop_requested{false}, listening{false}, done{false};

  void listen() {
    listening = true;
    if (!stop_requested) http.listen_after_bind();
    done = true;
  }

  Impl(Session& s, HttpOptions o) : session(s), options(std::move(o)) {}

  /// The status with the current scribbles, the answer to every change.
  json state_reply() const {
    json j = json::parse(session.status_json());
    j["scribbles"] = json::parse(session.scribbles_json());
    return j;
  }

  void routes();
};

void HttpServer::Impl::routes() {
  const size_t threads = static_cast<size_t>(std::max(2, options.threads));
  http.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  http.set_payload_max_length(options.max_body_bytes);
  // httplib's default also sets SO_REUSEPORT, which lets a second `serve` share a busy port
  // (and split its requests): keep only SO_REUSEADDR, so a taken port is an error.
  http.set_socket_options([](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  http.set_default_headers({{"Cache-Control", "no-store"},
                            {"X-Content-Type-Options", "nosniff"},
                            {"Referrer-Policy", "no-referrer"}});

  // A page from another site may reach a local server through the browser: refuse requests
  // whose Host is not this machine (DNS rebinding) and changes from a foreign Origin (CSRF).
  const bool loopback = is_loopback_bind(options.host);
  http.set_pre_routing_handler([loopback](const Request& req, Response& res) {
    const std::string host = req.get_header_value("Host");
    if (loopback && !host.empty() && !is_loopback_name(host_name(host))) {
      send_error(res, 403, "Host " + host + " is not this machine");
      return httplib::Server::HandlerResponse::Handled;
    }
    if (req.method != "GET" && req.method != "HEAD" && req.has_header("Origin")) {
      const std::string origin = req.get_header_value("Origin");
      if (origin != "http://" + host) {
        send_error(res, 403, "cross-origin request from " + origin + " refused");
        return httplib::Server::HandlerResponse::Handled;
      }
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  // Statuses httplib sets itself (404 no route, 413 over the limit, 400 bad request line...)
  // get a JSON body too.
  http.set_error_handler([](const Request&, Response& res) {
    if (res.body.empty()) send_error(res, res.status, reason(res.status));
  });
  http.set_exception_handler([](const Request&, Response& res, std::exception_ptr) {
    send_error(res, 500, "internal error");
  });
  if (options.log_requests)
    http.set_logger([](const Request& req, const Response& res) {
      std::cerr << "polychrome serve: " << req.method << " " << req.path << " " << res.status << "\n";
    });

  Session& s = session;

  http.Get("/api/status", guarded([&s](const Request&, Response& res) {
             res.set_content(s.status_json(), "application/json");
           }));

  http.Get("/api/scribbles", guarded([&s](const Request&, Response& res) {
             res.set_content(s.scribbles_json(), "application/json");
           }));

  http.Put("/api/scribbles", guarded([this, &s](const Request& req, Response& res) {
             if (!is_json_request(req)) return send_error(res, 415, reason(415));
             s.set_scribbles_json(req.body, body_source(req), base_version(req));
             send_json(res, state_reply());
           }));

  http.Post("/api/undo", guarded([this, &s](const Request& req, Response& res) {
              s.undo(base_version(req));
              send_json(res, state_reply());
            }));

  http.Post("/api/redo", guarded([this, &s](const Request& req, Response& res) {
              s.redo(base_version(req));
              send_json(res, state_reply());
            }));

  http.Get("/api/method", guarded([&s](const Request&, Response& res) {
             send_json(res, {{"method", s.method() == Method::Basic ? "basic" : "full"}});
           }));

  http.Put("/api/method", guarded([this, &s](const Request& req, Response& res) {
             if (!is_json_request(req)) return send_error(res, 415, reason(415));
             json j;
             try {
               j = json::parse(req.body);
             } catch (const json::exception& e) {
               throw InputError("request body", "", std::string("not JSON: ") + e.what());
             }
             if (!j.is_object() || !j.contains("method") || !j["method"].is_string())
               throw InputError("request body", "method", "expected {\"method\": \"basic\" | \"full\"}");
             const std::string m = j["method"].get<std::string>();
             if (m != "basic" && m != "full")
               throw InputError("request body", "method", "'" + m + "' is neither \"basic\" nor \"full\"");
             s.set_method(m == "basic" ? Method::Basic : Method::Full);
             send_json(res, state_reply());
           }));

  http.Get("/api/geometry", guarded([&s](const Request&, Response& res) {
             const std::string bin = s.geometry_binary();
             res.set_content(bin.data(), bin.size(), "application/octet-stream");
           }));

  http.Get("/api/colors", guarded([&s](const Request&, Response& res) {
             long version = 0;
             const std::vector<std::uint8_t> rgb = s.colors_rgb8(&version);
             res.set_header("X-Polychrome-Version", std::to_string(version));
             res.set_content(reinterpret_cast<const char*>(rgb.data()), rgb.size(), "application/octet-stream");
           }));

  http.Get("/api/labels", guarded([&s](const Request&, Response& res) {
             long version = 0;
             const std::vector<std::int32_t> l = s.vertex_labels(&version);
             res.set_header("X-Polychrome-Version", std::to_string(version));
             res.set_content(reinterpret_cast<const char*>(l.data()), 4 * l.size(), "application/octet-stream");
           }));

  http.Get("/api/valleys", guarded([&s](const Request&, Response& res) {
             send_json(res, {{"triangles", s.valley_triangles()}});
           }));

  http.Get("/api/face-labels", guarded([&s](const Request&, Response& res) {
             res.set_content(s.labels_json(), "application/json");
           }));

  http.Get("/api/uncertainty", guarded([&s](const Request& req, Response& res) {
             // ?vertices=1: each region lists its vertices (the robot user's hint stroke, scripts/psb-noc);
             // ?per_label_pair=1: one region per border band (label_margin.h; off by default).
             auto flag = [&req](const char* name, bool dflt) {
               return req.has_param(name) ? req.get_param_value(name) == "1" : dflt;
             };
             res.set_content(s.uncertainty_json(flag("vertices", false), flag("per_label_pair", false)), "application/json");
           }));

  http.Get(R"(/api/mesh\.(ply|glb|obj|off|3mf))", guarded([&s](const Request& req, Response& res) {
             const std::string fmt = req.matches[1];
             // crisp=1: the mesh cut along the region borders; 3MF: per-triangle extruders (exports.cpp).
             const bool crisp = req.get_param_value("crisp") == "1";
             const std::string bytes = crisp || fmt == "3mf" ? export_regions(s, fmt, crisp) : s.export_mesh(fmt);
             std::string name = s.options().mesh_name;
             for (char& c : name)
               if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '_';
             res.set_header("Content-Disposition",
                            "attachment; filename=\"" + name + (crisp ? "-crisp." : "-colored.") + fmt + "\"");
             const char* type = fmt == "glb" ? "model/gltf-binary" : fmt == "ply" ? "application/x-ply"
                                 : fmt == "3mf" ? "model/3mf" : "text/plain";
             res.set_content(bytes.data(), bytes.size(), type);
           }));

  http.Get(R"(/favicon\.(ico|svg))", [](const Request&, Response& res) {
    res.set_content(kFavicon, "image/svg+xml");
  });

  add_export_routes(http, s);  // /api/crisp-geometry (exports.cpp)

  http.Get(R"(/api/.*)", [](const Request& req, Response& res) {
    send_error(res, 404, "no such endpoint: GET " + req.path);
  });
  const auto not_allowed = [](const Request& req, Response& res) {
    send_error(res, 405, req.method + " " + req.path + " is not allowed");
  };
  http.Post(R"(/.*)", not_allowed);
  http.Put(R"(/.*)", not_allowed);
  http.Delete(R"(/.*)", not_allowed);
  http.Patch(R"(/.*)", not_allowed);

  // The app: only regular files inside the web folder (see resolve_static_path).
  http.Get(R"(/.*)", [this](const Request& req, Response& res) {
    if (web_dir.empty()) {
      if (req.path == "/" || req.path == "/index.html") return res.set_content(kNotBuilt, "text/html; charset=utf-8");
      return send_error(res, 404, "not found (the web app is not built)");
    }
    const std::string file = resolve_static_path(web_dir, req.path);
    if (file.empty()) return send_error(res, 404, "not found: " + req.path);
    res.set_content(read_file(file), mime_type(file));
  });
}

HttpServer::HttpServer(Session& session, HttpOptions options)
    : impl_(std::make_unique<Impl>(session, std::move(options))) {
  impl_->web_dir = find_web_dir(impl_->options.web_dir);
  impl_->routes();
}

HttpServer::~HttpServer() {
  stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

int HttpServer::bind() {
  if (impl_->bound) return impl_->port;
  const HttpOptions& o = impl_->options;
  if (o.port < 0 || o.port > 65535) throw InputError("--port", "", std::to_string(o.port) + " is not a port number");
  int port = o.port;
  if (port == 0) {
    port = impl_->http.bind_to_any_port(o.host);
    if (port <= 0) throw OutputError("cannot listen on " + o.host + " (any port)");
  } else if (!impl_->http.bind_to_port(o.host, port)) {
    throw OutputError("cannot listen on " + o.host + ":" + std::to_string(port) +
                      " (in use? try --port 0 for any free port)");
  }
  impl_->port = port;
  impl_->bound = true;
  return port;
}

void HttpServer::run() {
  bind();
  impl_->listen();
}

void HttpServer::start() {
  bind();
  if (impl_->thread.joinable()) return;
  impl_->thread = std::thread([this] { impl_->listen(); });
  while (!impl_->http.is_running() && !impl_->done) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

void HttpServer::stop() {
  Impl& im = *impl_;
  im.stop_requested = true;
  if (!im.listening) return;
  while (!im.http.is_running() && !im.done) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  im.http.stop();
}

int HttpServer::port() const { return impl_->port; }

std::string HttpServer::url() const {
  std::string host = impl_->options.host;
  if (host == "0.0.0.0" || host.empty()) host = "127.0.0.1";
  if (host == "::") host = "::1";
  if (host.find(':') != std::string::npos) host = "[" + host + "]";
  return "http://" + host + ":" + std::to_string(impl_->port) + "/";
}

const std::string& HttpServer::web_dir() const { return impl_->web_dir; }

}  // namespace polychrome::server
