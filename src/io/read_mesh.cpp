// polychrome — read_mesh: the whole file into memory, then the reader its extension names.
#include "polychrome/io/read_mesh.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "parse_util.h"

namespace polychrome {
namespace io_detail {

void fail(const std::string& name, const std::string& place, const std::string& problem) {
  throw InputError(name, place, problem);
}

bool parse_out_of_range(std::string_view t, double& out) {
  std::string copy(t);
  out = std::strtod(copy.c_str(), nullptr);  // HUGE_VAL on overflow, a tiny value or 0 on underflow
  return true;
}

std::string quote(std::string_view token) {
  std::string s = "'";
  const size_t n = std::min<size_t>(token.size(), 24);
  for (size_t i = 0; i < n; ++i) {
    const unsigned char c = static_cast<unsigned char>(token[i]);
    if (c >= 0x20 && c < 0x7f) {
      s += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      s += buf;
    }
  }
  if (token.size() > n) s += "...";
  return s + "'";
}

std::string extension_of(const std::string& name) {
  const size_t slash = name.find_last_of('/');
  const size_t dot = name.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = name.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace io_detail

Mesh read_mesh_from_memory(const std::string& bytes, const std::string& name, const ReadOptions& options) {
  using namespace io_detail;
  const std::string ext = extension_of(name);
  Mesh (*reader)(std::string_view, const std::string&, const ReadOptions&) = nullptr;
  if (ext == "obj") reader = read_obj;
  else if (ext == "ply") reader = read_ply;
  else if (ext == "off") reader = read_off;
  else if (ext == "stl") reader = read_stl;
  else if (ext == "gltf" || ext == "glb") reader = read_gltf;
  else fail(name, "", "unknown mesh format '." + ext + "' (expected .obj, .ply, .off, .stl, .gltf or .glb)");
  if (bytes.empty()) fail(name, "header", "the file is empty");
  if (bytes.size() > options.max_memory_bytes)
    fail(name, "header", "the file has " + std::to_string(bytes.size()) + " bytes, more than the memory limit of " +
                             std::to_string(options.max_memory_bytes));
  Mesh mesh = reader(std::string_view(bytes), name, options);
  if (mesh.num_faces() == 0) fail(name, "header", "the file has no faces");
  return mesh;
}

Mesh read_mesh(const std::string& path, const ReadOptions& options) {
  using io_detail::fail;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail(path, "", std::string("cannot open: ") + std::strerror(errno));
  std::string bytes;
  try {
    struct stat st {};
    if (::fstat(fd, &st) != 0) fail(path, "", std::string("cannot read: ") + std::strerror(errno));
    if (S_ISDIR(st.st_mode)) fail(path, "", "cannot read: it is a directory");
    // Checked before reading: the limit covers the file's bytes too.
    if (S_ISREG(st.st_mode) && static_cast<uint64_t>(st.st_size) > options.max_memory_bytes)
      fail(path, "header", "the file has " + std::to_string(st.st_size) +
                               " bytes, more than the memory limit of " + std::to_string(options.max_memory_bytes));
    // A regular file goes straight into the buffer; then (for a file that grew, a pipe, or a
    // /proc file that claims size 0) chunks until the end.
    size_t got = 0;
    if (S_ISREG(st.st_mode) && st.st_size > 0) {
      io_detail::reserve_large(bytes, static_cast<size_t>(st.st_size));
      bytes.resize(static_cast<size_t>(st.st_size));
      while (got < bytes.size()) {
        const ssize_t n = ::read(fd, bytes.data() + got, bytes.size() - got);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) fail(path, "", std::string("cannot read: ") + std::strerror(errno));
        if (n == 0) break;
        got += static_cast<size_t>(n);
      }
      bytes.resize(got);
    }
    char buf[1 << 16];
    for (;;) {
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n < 0) {
        if (errno == EINTR) continue;
        fail(path, "", std::string("cannot read: ") + std::strerror(errno));
      }
      if (n == 0) break;
      if (bytes.size() + static_cast<size_t>(n) > options.max_memory_bytes)
        fail(path, "header", "the file is larger than the memory limit of " + std::to_string(options.max_memory_bytes) + " bytes");
      bytes.append(buf, static_cast<size_t>(n));
    }
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  return read_mesh_from_memory(bytes, path, options);
}

}  // namespace polychrome
