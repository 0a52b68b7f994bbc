// polychrome server — static files (see static_files.h).
#include "static_files.h"

#include <cstdlib>
#include <filesystem>
#include <vector>

#include <unistd.h>

namespace polychrome::server {

namespace fs = std::filesystem;

namespace {

bool has_index(const fs::path& dir) {
  std::error_code ec;
  return !dir.empty() && fs::is_regular_file(dir / "index.html", ec);
}

fs::path executable_dir() {
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

}  // namespace

std::string find_web_dir(const std::string& explicit_dir) {
  std::vector<fs::path> candidates;
  if (!explicit_dir.empty()) candidates.emplace_back(explicit_dir);
  if (const char* env = std::getenv("POLYCHROME_WEB_DIR"); env && *env) candidates.emplace_back(env);
  if (fs::path exe = executable_dir(); !exe.empty()) {
    candidates.push_back(exe / "web");
    candidates.push_back(exe / ".." / "share" / "polychrome" / "web");
  }
#ifdef POLYCHROME_WEB_DIR
  candidates.emplace_back(POLYCHROME_WEB_DIR);
#endif
  for (const fs::path& c : candidates) {
    if (!has_index(c)) continue;
    std::error_code ec;
    fs::path canon = fs::canonical(c, ec);
    return ec ? c.string() : canon.string();
  }
  return "";
}

std::string resolve_static_path(const std::string& web_dir, const std::string& url_path) {
  if (web_dir.empty() || url_path.empty() || url_path[0] != '/') return "";
  std::string rel = url_path.substr(1);
  if (rel.empty()) rel = "index.html";
  if (rel.size() > 512) return "";
  for (unsigned char ch : rel)
    if (ch < 0x20 || ch == 0x7f || ch == '\\' || ch == ':' || ch == '%') return "";
  // Segment by segment: no empty, ".", ".." or hidden (".x") segments.
  size_t start = 0;
  while (start <= rel.size()) {
    size_t end = rel.find('/', start);
    if (end == std::string::npos) end = rel.size();
    const std::string seg = rel.substr(start, end - start);
    if (seg.empty() || seg[0] == '.') return "";
    start = end + 1;
  }
  std::error_code ec;
  const fs::path root = fs::canonical(web_dir, ec);
  if (ec) return "";
  const fs::path file = fs::canonical(root / rel, ec);
  if (ec || !fs::is_regular_file(file, ec)) return "";
  // The canonical file must lie strictly inside the canonical root.
  auto r = root.begin(), f = file.begin();
  for (; r != root.end(); ++r, ++f)
    if (f == file.end() || *r != *f) return "";
  if (f == file.end()) return "";
  return file.string();
}

std::string mime_type(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".html" || ext == ".htm") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "application/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json" || ext == ".map") return "application/json";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".png") return "image/png";
  if (ext == ".ico") return "image/x-icon";
  if (ext == ".wasm") return "application/wasm";
  if (ext == ".txt") return "text/plain; charset=utf-8";
  return "application/octet-stream";
}

}  // namespace polychrome::server
