// polychrome server — session folders (see session_store.h).
#include "session_store.h"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "polychrome/cache.h"
#include "polychrome/error.h"

namespace polychrome::server {

namespace fs = std::filesystem;

std::string mesh_fingerprint(const std::string& mesh_path) {
  std::error_code ec;
  fs::path abs = fs::absolute(mesh_path, ec);
  if (ec) abs = mesh_path;
  abs = abs.lexically_normal();
  std::ifstream in(mesh_path, std::ios::binary);
  if (!in) throw InputError(mesh_path, "", "cannot open the file");
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a offset basis
  auto mix = [&h](const char* p, size_t n) {
    for (size_t i = 0; i < n; ++i) {
      h ^= static_cast<unsigned char>(p[i]);
      h *= 1099511628211ull;  // FNV prime
    }
  };
  const std::string a = abs.string();
  mix(a.data(), a.size());
  mix("", 1);
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    mix(buf.data(), static_cast<size_t>(in.gcount()));
  }
  if (in.bad()) throw InputError(mesh_path, "", "read error");
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

std::string sessions_root() {
  const char* xdg = std::getenv("XDG_STATE_HOME");
  if (xdg && *xdg && fs::path(xdg).is_absolute()) return (fs::path(xdg) / "polychrome" / "sessions").string();
  const char* home = std::getenv("HOME");
  if (home && *home) return (fs::path(home) / ".local" / "state" / "polychrome" / "sessions").string();
  return (fs::current_path() / ".polychrome-sessions").string();
}

std::string default_session_dir(const std::string& mesh_path) {
  return (fs::path(sessions_root()) / mesh_fingerprint(mesh_path)).string();
}

std::string recorded_mesh_hash(const std::string& dir) {
  const fs::path record = fs::path(dir) / "session.json";
  std::ifstream in(record);
  if (!in) return "";
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    if (j.is_object() && j.contains("mesh_hash") && j["mesh_hash"].is_string()) return j["mesh_hash"].get<std::string>();
  } catch (const std::exception&) {
  }
  return "";
}

std::optional<Scribbles> resume_scribbles(const std::string& dir, const Mesh& mesh, std::string* warning) {
  const fs::path file = fs::path(dir) / "scribbles.json";
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return std::nullopt;
  const std::string recorded = recorded_mesh_hash(dir);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(mesh_content_hash(mesh)));
  if (!recorded.empty() && recorded != hex) {
    // Another mesh's strokes: face ids that mean nothing here. Keep them aside, do not resume.
    const fs::path aside = fs::path(dir) / ("scribbles.mesh-" + recorded + ".json");
    fs::rename(file, aside, ec);
    if (warning)
      *warning = file.string() + ": the session's scribbles belong to another mesh (content hash " + recorded +
                 ", this mesh " + hex + "); not resumed" + (ec ? "" : "; kept as " + aside.string());
    return std::nullopt;
  }
  try {
    Scribbles s = read_scribbles(file.string());
    validate_scribbles(s, mesh, file.string());
    return s;
  } catch (const std::exception& e) {
    const fs::path aside = fs::path(dir) / "scribbles.json.unusable";
    fs::rename(file, aside, ec);
    if (warning)
      *warning = std::string(e.what()) + " (the session's scribbles were not resumed" +
                 (ec ? ")" : "; the file was kept as " + aside.string() + ")");
    return std::nullopt;
  }
}

std::string keep_previous_scribbles(const std::string& dir) {
  const fs::path file = fs::path(dir) / "scribbles.json";
  const fs::path copy = fs::path(dir) / "scribbles.previous.json";
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return "";
  fs::copy_file(file, copy, fs::copy_options::overwrite_existing, ec);
  return ec ? "" : copy.string();
}

}  // namespace polychrome::server
