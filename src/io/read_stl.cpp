// polychrome — STL reader (ASCII and binary).
//
// A file is binary when its size is exactly 84 + 50 n for the triangle count n in its header,
// even if it starts with "solid" (many binary exporters write that); otherwise it must be
// ASCII. STL stores each triangle's corners separately: identical positions (exact match) are
// welded into one vertex, numbered in order of first appearance.
#include <algorithm>
#include <bit>
#include <random>
#include <vector>

#include "parse_util.h"

namespace polychrome::io_detail {
namespace {

/// Welds exactly equal positions: an open-addressing table of vertex ids keyed by position bits.
class Welder {
 public:
  Welder(Mesh& mesh, size_t expected_vertices) : mesh_(mesh) {
    size_t cap = 16;
    while (cap < 2 * expected_vertices) cap *= 2;
    slots_.assign(cap, -1);
  }

  int add(double x, double y, double z) {
    x += 0.0, y += 0.0, z += 0.0;  // -0 and +0 are the same position
    const uint64_t h = hash(x, y, z);
    size_t mask = slots_.size() - 1, i = static_cast<size_t>(h) & mask;
    for (;;) {
      const int id = slots_[i];
      if (id < 0) break;
      const Vec3& p = mesh_.positions[static_cast<size_t>(id)];
      if (p.x() == x && p.y() == y && p.z() == z) return id;
      i = (i + 1) & mask;
    }
    const int id = static_cast<int>(mesh_.positions.size());
    mesh_.positions.emplace_back(x, y, z);
    slots_[i] = id;
    if (2 * mesh_.positions.size() > slots_.size()) grow();
    return id;
  }

 private:
  static uint64_t bits(double v) {
    uint64_t b;
    std::memcpy(&b, &v, sizeof b);
    return b;
  }
  // Salted per process, so a crafted file cannot aim its positions at one probe chain.
  static uint64_t salt() {
    static const uint64_t s = (static_cast<uint64_t>(std::random_device{}()) << 32) ^ std::random_device{}();
    return s;
  }
  static uint64_t hash(double x, double y, double z) {
    uint64_t h = (bits(x) ^ salt()) * 0x9E3779B97F4A7C15ull;
    h ^= bits(y) + 0x7F4A7C159E3779B9ull + (h << 6) + (h >> 2);
    h ^= bits(z) + 0x94D049BB133111EBull + (h << 6) + (h >> 2);
    h ^= h >> 31;
    h *= 0xBF58476D1CE4E5B9ull;
    return h ^ (h >> 29);
  }
  void grow() {
    std::vector<int> old(slots_.size() * 2, -1);
    old.swap(slots_);
    const size_t mask = slots_.size() - 1;
    for (int id : old) {
      if (id < 0) continue;
      const Vec3& p = mesh_.positions[static_cast<size_t>(id)];
      size_t i = static_cast<size_t>(hash(p.x(), p.y(), p.z())) & mask;
      while (slots_[i] >= 0) i = (i + 1) & mask;
      slots_[i] = id;
    }
  }

  Mesh& mesh_;
  std::vector<int> slots_;
};

Mesh read_binary(std::string_view bytes, uint64_t n, const std::string& name, const ReadOptions& options) {
  MemoryBudget budget(options.max_memory_bytes, bytes.size());
  // Up to 3 new vertices per triangle (and the weld table), one face each.
  if (n > static_cast<uint64_t>(std::numeric_limits<int>::max() / 3) ||
      !budget.charge(static_cast<size_t>(n) * (face_bytes(3) + 3 * (kBytesPerVertex + 4 * sizeof(int)))))
    fail(name, "header", std::to_string(n) + " triangles need more than the memory limit of " +
                             std::to_string(budget.limit()) + " bytes");
  Mesh mesh;
  reserve_mesh(mesh, static_cast<size_t>(n) / 2 + 3, static_cast<size_t>(n), 3 * static_cast<size_t>(n), static_cast<size_t>(n));
  Welder weld(mesh, static_cast<size_t>(n) / 2 + 3);
  const char* p = bytes.data() + 84;
  for (uint64_t t = 0; t < n; ++t, p += 50) {
    float v[9];
    std::memcpy(v, p + 12, sizeof v);  // after the normal; little endian by definition
    if constexpr (std::endian::native == std::endian::big) {
      for (float& f : v) {
        unsigned char b[4];
        std::memcpy(b, &f, 4);
        std::reverse(b, b + 4);
        std::memcpy(&f, b, 4);
      }
    }
    int ids[3];
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(v[3 * k]) || !std::isfinite(v[3 * k + 1]) || !std::isfinite(v[3 * k + 2]))
        fail(name, "triangle " + std::to_string(t), "non-finite vertex coordinate");
      ids[k] = weld.add(v[3 * k], v[3 * k + 1], v[3 * k + 2]);
    }
    mesh.add_face(ids, 3);
  }
  return mesh;
}

Mesh read_ascii(std::string_view bytes, const std::string& name, const ReadOptions& options) {
  MemoryBudget budget(options.max_memory_bytes, bytes.size());
  Mesh mesh;
  Welder weld(mesh, 1024);
  LineReader lines(bytes.data(), bytes.data() + bytes.size());
  enum class State { BeforeSolid, InSolid, InFacet, InLoop, AfterLoop } state = State::BeforeSolid;
  int corners = 0, ids[3] = {0, 0, 0};
  bool seen_solid = false;
  std::string_view line, tok;
  while (lines.next(line)) {
    const size_t ln = lines.line_number();
    std::string_view rest = line;
    if (!next_token(rest, tok)) continue;
    const auto expect = [&](State s, const char* what) {
      if (state != s) fail(name, line_place(ln), quote(tok) + " " + what);
    };
    if (tok == "solid") {
      expect(State::BeforeSolid, "inside a solid (missing 'endsolid'?)");
      state = State::InSolid;
      seen_solid = true;
    } else if (tok == "facet") {
      expect(State::InSolid, "outside a solid or inside a facet");
      state = State::InFacet;
    } else if (tok == "outer") {
      expect(State::InFacet, "outside a facet or after its loop");
      if (!next_token(rest, tok) || tok != "loop") fail(name, line_place(ln), "'outer' not followed by 'loop'");
      state = State::InLoop;
      corners = 0;
    } else if (tok == "vertex") {
      expect(State::InLoop, "outside an 'outer loop'");
      if (corners == 3) fail(name, line_place(ln), "a facet with more than 3 vertices");
      double xyz[3];
      for (double& c : xyz) {
        if (!next_token(rest, tok)) fail(name, line_place(ln), "a vertex needs 3 coordinates");
        if (!parse_double(tok, c)) fail(name, line_place(ln), "bad number " + quote(tok));
        if (!std::isfinite(c)) fail(name, line_place(ln), "non-finite vertex coordinate " + quote(tok));
      }
      if (!budget.charge(kBytesPerVertex + 4 * sizeof(int)))
        fail(name, line_place(ln), "the mesh needs more than the memory limit of " + std::to_string(budget.limit()) + " bytes");
      if (mesh.positions.size() >= static_cast<size_t>(std::numeric_limits<int>::max() / 3))
        fail(name, line_place(ln), "too many vertices");
      ids[corners++] = weld.add(xyz[0], xyz[1], xyz[2]);
    } else if (tok == "endloop") {
      expect(State::InLoop, "outside a loop");
      if (corners != 3) fail(name, line_place(ln), "a facet with " + std::to_string(corners) + " vertices (STL needs 3)");
      state = State::AfterLoop;
    } else if (tok == "endfacet") {
      expect(State::AfterLoop, "before the facet's 'endloop'");
      if (!budget.charge(face_bytes(3)))
        fail(name, line_place(ln), "the mesh needs more than the memory limit of " + std::to_string(budget.limit()) + " bytes");
      mesh.add_face(ids, 3);
      state = State::InSolid;
    } else if (tok == "endsolid") {
      expect(State::InSolid, "inside a facet or outside a solid");
      state = State::BeforeSolid;
    } else {
      fail(name, line_place(ln), "unknown ASCII STL keyword " + quote(tok));
    }
  }
  if (!seen_solid) fail(name, "header", "not an STL file");
  if (state != State::BeforeSolid)
    fail(name, line_place(lines.line_number()), "unexpected end of file inside a solid (truncated: no 'endsolid')");
  return mesh;
}

}  // namespace

Mesh read_stl(std::string_view bytes, const std::string& name, const ReadOptions& options) {
  uint64_t n = 0;
  if (bytes.size() >= 84) {
    uint32_t count;
    std::memcpy(&count, bytes.data() + 80, 4);
    if constexpr (std::endian::native == std::endian::big) count = __builtin_bswap32(count);
    n = count;
    if (84 + 50 * n == bytes.size()) return read_binary(bytes, n, name, options);
  }
  // Not binary by size: ASCII, unless it plainly is binary data.
  size_t i = 0;
  while (i < bytes.size() && (is_space(bytes[i]) || bytes[i] == '\n')) ++i;
  const bool solid = bytes.substr(i, 5) == "solid";
  const size_t probe = std::min<size_t>(bytes.size(), 512);
  const bool text = std::none_of(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(probe), [](char c) {
    const unsigned char u = static_cast<unsigned char>(c);
    return u < 0x09 || (u > 0x0d && u < 0x20) || u == 0x7f;
  });
  if (solid && text) return read_ascii(bytes, name, options);
  if (bytes.size() < 84) fail(name, "header", "too short for a binary STL (" + std::to_string(bytes.size()) + " bytes) and not ASCII STL");
  fail(name, "header", "binary STL declares " + std::to_string(n) + " triangles (" + std::to_string(84 + 50 * n) +
                           " bytes) but the file has " + std::to_string(bytes.size()) + " bytes");
}

}  // namespace polychrome::io_detail
