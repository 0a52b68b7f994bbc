// polychrome — Wavefront OBJ reader.
//
// Reads `v x y z [r g b]` and `f` statements (`i`, `i/t`, `i//n`, `i/t/n`; negative indices count
// back from the last vertex read). Texture coordinates, normals, groups, materials, lines and
// other statements are ignored. Colors are kept when every vertex has them; they are taken as
// [0,1] values unless some value exceeds 1, in which case all are read as 0..255.
#include <algorithm>
#include <vector>

#include "parse_util.h"

namespace polychrome::io_detail {
namespace {

bool is_keyword_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

}  // namespace

Mesh read_obj(std::string_view bytes, const std::string& name, const ReadOptions& options) {
  Mesh mesh;
  MemoryBudget budget(options.max_memory_bytes, bytes.size());
  std::vector<Vec3> colors;
  size_t colored = 0;             // vertices that had a color
  double max_color = 0.0;
  std::vector<int> ids;           // the current face
  int64_t max_index = -1;         // largest 0-based positive index, checked once all vertices are in
  size_t max_index_line = 0;
  const auto too_big = [&](size_t line) {
    fail(name, line_place(line), "the mesh needs more than the memory limit of " + std::to_string(budget.limit()) + " bytes");
  };

  // Count the "v " and "f " lines first (a memchr pass) to size the arrays once.
  {
    size_t nv = 0, nf = 0;
    const char* p = bytes.data();
    const char* end = p + bytes.size();
    while (p < end) {
      if (end - p >= 2 && (p[1] == ' ' || p[1] == '\t')) {
        nv += p[0] == 'v';
        nf += p[0] == 'f';
      }
      const void* nl = std::memchr(p, '\n', static_cast<size_t>(end - p));
      p = nl ? static_cast<const char*>(nl) + 1 : end;
    }
    if (nv * kBytesPerVertex + nf * face_bytes(3) <= budget.limit() - budget.used()) reserve_mesh(mesh, nv, nf, 3 * nf, nf);
  }

  LineReader lines(bytes.data(), bytes.data() + bytes.size());
  std::string_view line;
  while (lines.next(line)) {
    const size_t ln = lines.line_number();
    std::string_view rest = line, keyword;
    if (!next_token(rest, keyword) || keyword[0] == '#') continue;

    if (keyword == "v") {
      double xyz[6];
      int n = 0;
      std::string_view tok;
      while (n < 6 && next_token(rest, tok)) {
        if (tok[0] == '#') break;
        if (!parse_double(tok, xyz[n])) fail(name, line_place(ln), "bad number " + quote(tok) + " in a vertex");
        if (!std::isfinite(xyz[n])) fail(name, line_place(ln), "non-finite vertex " + (n < 3 ? std::string("coordinate ") : std::string("color ")) + quote(tok));
        ++n;
      }
      if (n < 3) fail(name, line_place(ln), "a vertex needs 3 coordinates, found " + std::to_string(n));
      if (mesh.positions.size() >= static_cast<size_t>(std::numeric_limits<int>::max()))
        fail(name, line_place(ln), "too many vertices");
      if (!budget.charge(kBytesPerVertex)) too_big(ln);
      mesh.positions.emplace_back(xyz[0], xyz[1], xyz[2]);
      // "v x y z w" carries a weight, "v x y z r g b" a color.
      if (n == 6) {
        if (!budget.charge(kBytesPerColor)) too_big(ln);
        colors.resize(mesh.positions.size(), Vec3::Zero());
        colors.back() = Vec3(xyz[3], xyz[4], xyz[5]);
        max_color = std::max({max_color, xyz[3], xyz[4], xyz[5]});
        ++colored;
      }
    } else if (keyword == "f") {
      ids.clear();
      std::string_view tok;
      const int64_t nv = static_cast<int64_t>(mesh.positions.size());
      while (next_token(rest, tok)) {
        if (tok[0] == '#') break;
        int64_t index = 0;
        const size_t used = parse_int_prefix(tok, index);
        if (used == 0 || (used < tok.size() && tok[used] != '/'))
          fail(name, line_place(ln), "bad face vertex " + quote(tok));
        if (index == 0) fail(name, line_place(ln), "face vertex index 0 (OBJ indices start at 1)");
        if (index < 0) {
          if (index < -nv)
            fail(name, line_place(ln), "relative face index " + std::to_string(index) + " reaches before the first vertex (" +
                                           std::to_string(nv) + " vertices so far)");
          index = nv + index;
        } else {
          index -= 1;
          if (index >= std::numeric_limits<int>::max())
            fail(name, line_place(ln), "face index " + std::to_string(index + 1) + " out of range");
          if (index > max_index) {
            max_index = index;
            max_index_line = ln;
          }
        }
        ids.push_back(static_cast<int>(index));
      }
      if (ids.size() < 3) fail(name, line_place(ln), "a face needs at least 3 vertices, found " + std::to_string(ids.size()));
      if (mesh.face_vertices.size() + ids.size() >= static_cast<size_t>(std::numeric_limits<int>::max()))
        fail(name, line_place(ln), "too many face vertices");
      if (!budget.charge(face_bytes(ids.size()))) too_big(ln);
      mesh.add_face(ids.data(), static_cast<int>(ids.size()));
    } else {
      // vt vn vp g o s usemtl mtllib l p cstype ...: ignored, as long as it looks like a statement.
      for (char c : keyword)
        if (!is_keyword_char(c)) fail(name, line_place(ln), "not an OBJ statement: " + quote(keyword));
    }
  }
  if (mesh.positions.empty()) fail(name, "line " + std::to_string(lines.line_number()), "no vertices in the file");
  if (max_index >= static_cast<int64_t>(mesh.positions.size()))
    fail(name, line_place(max_index_line), "face index " + std::to_string(max_index + 1) + " out of range (the file has " +
                                                std::to_string(mesh.positions.size()) + " vertices)");
  if (colored == mesh.positions.size()) {
    const double scale = max_color > 1.0 ? 1.0 / 255.0 : 1.0;
    for (Vec3& c : colors) c = (c * scale).cwiseMax(0.0).cwiseMin(1.0);
    mesh.colors = std::move(colors);
  }
  return mesh;
}

}  // namespace polychrome::io_detail
