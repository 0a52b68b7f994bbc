// polychrome — shared pieces of the mesh readers (internal): errors with places, a memory
// budget, line / token scanning over an in-memory buffer, and exact number parsing.
//
// Every reader works on the whole file in memory and never trusts a count before checking it
// against the bytes that are left: hostile files must fail with an InputError, never with an
// allocation failure, a crash or another exception type.
#pragma once

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>

#include "../core/huge_pages.h"
#include "polychrome/error.h"
#include "polychrome/io/read_mesh.h"
#include "polychrome/mesh.h"

namespace polychrome::io_detail {

/// Throws InputError("<name>: <place>: <problem>").
[[noreturn]] void fail(const std::string& name, const std::string& place, const std::string& problem);
inline std::string line_place(size_t line) { return "line " + std::to_string(line); }
inline std::string element_place(std::string_view element, uint64_t index) {
  return "element '" + std::string(element) + "' " + std::to_string(index);
}

/// Bytes a Mesh holds per vertex / per face / per triangle (positions, face arrays, triangle arrays).
constexpr size_t kBytesPerVertex = sizeof(Vec3);
constexpr size_t kBytesPerColor = sizeof(Vec3);
constexpr size_t kBytesPerFace = sizeof(int);                 // face_offsets
constexpr size_t kBytesPerCorner = sizeof(int);               // face_vertices
constexpr size_t kBytesPerTriangle = sizeof(Tri) + sizeof(int);  // triangles + triangle_face
/// Memory of one input face with n corners (n - 2 fan triangles).
inline size_t face_bytes(size_t n) { return kBytesPerFace + n * kBytesPerCorner + (n >= 2 ? n - 2 : 0) * kBytesPerTriangle; }

/// Counts the bytes a reader is about to hold and refuses to go past ReadOptions::max_memory_bytes.
class MemoryBudget {
 public:
  /// `file_bytes`: the input buffer, which counts against the limit too.
  MemoryBudget(size_t limit, size_t file_bytes) : limit_(limit), used_(std::min(file_bytes, limit)) {}
  /// False when adding `bytes` would exceed the limit (then nothing is added).
  bool charge(size_t bytes) {
    if (bytes > limit_ - used_) return false;
    used_ += bytes;
    return true;
  }
  size_t used() const { return used_; }
  size_t limit() const { return limit_; }

 private:
  size_t limit_;
  size_t used_;
};

using polychrome::detail::advise_huge_pages;  // core/huge_pages.h

/// Makes room for n elements (growing geometrically, so repeated calls stay linear), with the
/// new storage advised for huge pages when it is large.
template <typename Vector>
void reserve_large(Vector& v, size_t n) {
  if (n <= v.capacity()) return;
  v.reserve(v.capacity() == 0 ? n : std::max(n, 2 * v.capacity()));
  advise_huge_pages(v.data(), v.capacity() * sizeof(typename Vector::value_type));
}

/// Reserves the mesh's arrays (only grows them; huge pages for large ones).
inline void reserve_mesh(Mesh& m, size_t vertices, size_t faces, size_t corners, size_t triangles) {
  reserve_large(m.positions, vertices);
  reserve_large(m.face_offsets, faces + 1);
  reserve_large(m.face_vertices, corners);
  reserve_large(m.triangles, triangles);
  reserve_large(m.triangle_face, triangles);
}

/// a * b, or false on overflow.
inline bool checked_mul(uint64_t a, uint64_t b, uint64_t& out) {
  if (a != 0 && b > std::numeric_limits<uint64_t>::max() / a) return false;
  out = a * b;
  return true;
}

/// Splits a buffer into lines ("\n", "\r\n" or a lone "\r" at the end), counting them from 1.
class LineReader {
 public:
  LineReader(const char* begin, const char* end) : p_(begin), end_(end) {}
  /// Next line without its terminator; false at the end of the buffer.
  bool next(std::string_view& line) {
    if (p_ >= end_) return false;
    const char* nl = static_cast<const char*>(std::memchr(p_, '\n', static_cast<size_t>(end_ - p_)));
    const char* stop = nl ? nl : end_;
    const char* e = stop;
    if (e > p_ && e[-1] == '\r') --e;
    line = std::string_view(p_, static_cast<size_t>(e - p_));
    p_ = nl ? nl + 1 : end_;
    ++line_;
    return true;
  }
  size_t line_number() const { return line_; }  ///< number of the line last returned
  const char* position() const { return p_; }   ///< start of the next line
  bool at_end() const { return p_ >= end_; }

 private:
  const char* p_;
  const char* end_;
  size_t line_ = 0;
};

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

/// Pops the next whitespace-separated token from `rest` (within one line); false when none is left.
inline bool next_token(std::string_view& rest, std::string_view& token) {
  size_t i = 0;
  while (i < rest.size() && is_space(rest[i])) ++i;
  if (i == rest.size()) {
    rest = {};
    return false;
  }
  size_t j = i;
  while (j < rest.size() && !is_space(rest[j])) ++j;
  token = rest.substr(i, j - i);
  rest.remove_prefix(j);
  return true;
}

/// The value of a well-formed number that from_chars found out of range: ±inf on overflow,
/// the nearest (possibly zero) value on underflow.
bool parse_out_of_range(std::string_view t, double& out);

/// Parses the whole token as a double (a leading '+' allowed). "inf", "nan" and overflowing
/// values parse (the caller rejects non-finite coordinates with its own message).
inline bool parse_double(std::string_view t, double& out) {
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);
  if (t.empty() || t[0] == '+') return false;
  auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  if (ptr != t.data() + t.size()) return false;
  if (ec == std::errc::result_out_of_range) return parse_out_of_range(t, out);
  return ec == std::errc();
}

/// Parses the whole token as a signed 64-bit integer (a leading '+' allowed).
inline bool parse_int(std::string_view t, int64_t& out) {
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);
  if (t.empty() || t[0] == '+') return false;
  auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  return ec == std::errc() && ptr == t.data() + t.size();
}

/// Parses a leading integer of the token and returns the number of characters it used (0: none).
inline size_t parse_int_prefix(std::string_view t, int64_t& out) {
  size_t skip = (!t.empty() && t[0] == '+') ? 1 : 0;
  if (skip < t.size() && t[skip] == '+') return 0;
  auto [ptr, ec] = std::from_chars(t.data() + skip, t.data() + t.size(), out);
  if (ec != std::errc()) return 0;
  return static_cast<size_t>(ptr - t.data());
}

/// A number for an error message, as short as it reads exactly ("3", "1.5", "nan").
inline std::string number(double v) {
  char b[32];
  auto r = std::to_chars(b, b + sizeof b, v);
  return std::string(b, r.ptr);
}

/// A token shortened and made printable for an error message.
std::string quote(std::string_view token);

/// Lower-cased extension of a file name without the dot ("" when it has none).
std::string extension_of(const std::string& name);

/// The readers, one per format (bytes: the whole file; name: for messages).
Mesh read_obj(std::string_view bytes, const std::string& name, const ReadOptions& options);
Mesh read_gltf(std::string_view bytes, const std::string& name, const ReadOptions& options);  // .gltf and .glb
Mesh read_ply(std::string_view bytes, const std::string& name, const ReadOptions& options);
Mesh read_off(std::string_view bytes, const std::string& name, const ReadOptions& options);
Mesh read_stl(std::string_view bytes, const std::string& name, const ReadOptions& options);

}  // namespace polychrome::io_detail
