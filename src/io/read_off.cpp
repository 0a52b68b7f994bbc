// polychrome — OFF reader (OFF, COFF; NOFF, CNOFF, STOFF and their mixes are tolerated).
//
//   [ST][C][N]OFF            (the keyword may be missing; counts may follow it on its line)
//   nv nf [ne]
//   x y z [nx ny nz] [r g b [a]] [u v]     nv vertex lines (normals with N, colors with C)
//   n i0 ... in-1 [color]                   nf face lines (face colors ignored)
//
// '#' starts a comment. COFF colors are 0..255 integers or 0..1 floats: read as floats in
// [0,1] when some value has a decimal point and none exceeds 1, else divided by 255.
#include <algorithm>
#include <vector>

#include "parse_util.h"

namespace polychrome::io_detail {
namespace {

/// The next line with content (comments removed); false at the end of the file.
bool next_content(LineReader& lines, std::string_view& line) {
  while (lines.next(line)) {
    const size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    std::string_view rest = line, tok;
    if (next_token(rest, tok)) return true;
  }
  return false;
}

bool has_decimal(std::string_view t) { return t.find_first_of(".eE") != std::string_view::npos; }

/// What the keyword line declares.
struct Layout {
  bool colored = false, normals = false, texcoords = false;
};

/// The keyword ([ST][C][N]OFF, or none when the first line holds the counts); leaves `rest` on
/// what follows it on its line.
Layout parse_keyword(LineReader& lines, std::string_view line, std::string_view& rest, const std::string& name) {
  Layout l;
  std::string_view tok;
  rest = line;
  next_token(rest, tok);
  int64_t probe = 0;
  if (tok.size() >= 3 && tok.substr(tok.size() - 3) == "OFF") {
    // Prefix letters: ST (texture coordinates), C (colors), N (normals); 4 and n (other dimensions) refused.
    std::string_view prefix = tok.substr(0, tok.size() - 3);
    while (!prefix.empty()) {
      if (prefix.substr(0, 2) == "ST") {
        l.texcoords = true;
        prefix.remove_prefix(2);
      } else if (prefix[0] == 'C') {
        l.colored = true;
        prefix.remove_prefix(1);
      } else if (prefix[0] == 'N') {
        l.normals = true;
        prefix.remove_prefix(1);
      } else if (prefix[0] == '4' || prefix[0] == 'n') {
        fail(name, line_place(lines.line_number()), "only 3-dimensional OFF is supported, not " + quote(tok));
      } else {
        fail(name, line_place(lines.line_number()), "unknown OFF keyword " + quote(tok));
      }
    }
  } else if (parse_int(tok, probe)) {
    rest = line;  // no keyword: this line holds the counts
  } else {
    fail(name, "header", "not an OFF file (first word " + quote(tok) + ")");
  }
  return l;
}

struct Counts {
  int64_t vertices = -1, faces = -1;
  size_t line = 0;
};

/// The counts: on the rest of the keyword line, else on the next line with content.
Counts parse_counts(LineReader& lines, std::string_view rest, const std::string& name) {
  std::string_view line, tok;
  if (!next_token(rest, tok)) {
    if (!next_content(lines, line)) fail(name, line_place(lines.line_number()), "missing vertex and face counts");
    rest = line;
    next_token(rest, tok);
  }
  if (tok == "BINARY") fail(name, line_place(lines.line_number()), "binary OFF is not supported");
  Counts c;
  c.line = lines.line_number();
  if (!parse_int(tok, c.vertices) || c.vertices < 0) fail(name, line_place(c.line), "bad vertex count " + quote(tok));
  if (!next_token(rest, tok)) fail(name, line_place(c.line), "missing face count");
  if (!parse_int(tok, c.faces) || c.faces < 0) fail(name, line_place(c.line), "bad face count " + quote(tok));
  return c;
}

/// The counts against the bytes left ("0 0 0\n" is the shortest vertex, "3 0 0 0\n" the
/// shortest face) and the memory limit, before anything is allocated.
void check_counts(const Counts& c, uint64_t left, bool colored, MemoryBudget& budget, const std::string& name) {
  const int64_t nv = c.vertices, nf = c.faces;
  const uint64_t unv = static_cast<uint64_t>(nv), unf = static_cast<uint64_t>(nf);
  uint64_t need_v = 0, need_f = 0;
  if (!checked_mul(unv, 6, need_v) || !checked_mul(unf, 8, need_f) || need_v > left + 1 || need_f > left + 1 ||
      need_v + need_f > left + 1)
    fail(name, line_place(c.line), "the counts (" + std::to_string(nv) + " vertices, " + std::to_string(nf) +
                                       " faces) are more than the " + std::to_string(left) + " bytes left can hold");
  if (nv > std::numeric_limits<int>::max() || nf > std::numeric_limits<int>::max())
    fail(name, line_place(c.line), "too many vertices or faces");
  if (!budget.charge(static_cast<size_t>(nv) * (kBytesPerVertex + (colored ? kBytesPerColor : 0))) ||
      !budget.charge(static_cast<size_t>(nf) * face_bytes(3)))
    fail(name, line_place(c.line), "the declared mesh needs more than the memory limit of " +
                                       std::to_string(budget.limit()) + " bytes");
}

/// nv vertex lines: positions, and the COFF colors scaled to [0,1] (see the file comment).
void read_vertices(LineReader& lines, int64_t nv, const Layout& l, Mesh& mesh, const std::string& name) {
  std::vector<Vec3> colors;
  if (l.colored) reserve_large(colors, static_cast<size_t>(nv));
  double max_color = 0.0;
  bool decimal_colors = false;
  const int base = 3 + (l.normals ? 3 : 0);
  std::string_view line, rest, tok;
  for (int64_t i = 0; i < nv; ++i) {
    if (!next_content(lines, line))
      fail(name, line_place(lines.line_number()), "unexpected end of file: " + std::to_string(i) + " of " +
                                                     std::to_string(nv) + " vertices read");
    const size_t ln = lines.line_number();
    rest = line;
    double v[12];
    std::string_view toks[12];
    int n = 0;
    while (n < 12 && next_token(rest, tok)) {
      toks[n] = tok;
      if (!parse_double(tok, v[n])) fail(name, line_place(ln), "bad number " + quote(tok) + " in a vertex");
      ++n;
    }
    if (n < base) fail(name, line_place(ln), "a vertex needs " + std::to_string(base) + " numbers, found " + std::to_string(n));
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(v[k])) fail(name, line_place(ln), "non-finite vertex coordinate " + quote(toks[k]));
    mesh.positions.emplace_back(v[0], v[1], v[2]);
    if (l.colored) {
      const int k = n - base - (l.texcoords ? 2 : 0);
      if (k != 3 && k != 4) fail(name, line_place(ln), "a COFF vertex needs 3 or 4 color values, found " + std::to_string(std::max(k, 0)));
      for (int c = base; c < base + 3; ++c) {
        if (!std::isfinite(v[c])) fail(name, line_place(ln), "non-finite color " + quote(toks[c]));
        max_color = std::max(max_color, v[c]);
        decimal_colors = decimal_colors || has_decimal(toks[c]);
      }
      colors.emplace_back(v[base], v[base + 1], v[base + 2]);
    }
  }
  if (l.colored && nv > 0) {
    const double scale = (max_color > 1.0 || !decimal_colors) ? 1.0 / 255.0 : 1.0;
    for (Vec3& c : colors) c = (c * scale).cwiseMax(0.0).cwiseMin(1.0);
    mesh.colors = std::move(colors);
  }
}

/// nf face lines: n i0 ... in-1 (face colors ignored).
void read_faces(LineReader& lines, int64_t nf, int64_t nv, MemoryBudget& budget, Mesh& mesh, const std::string& name) {
  std::vector<int> ids;
  std::string_view line, rest, tok;
  for (int64_t f = 0; f < nf; ++f) {
    if (!next_content(lines, line))
      fail(name, line_place(lines.line_number()), "unexpected end of file: " + std::to_string(f) + " of " +
                                                     std::to_string(nf) + " faces read");
    const size_t ln = lines.line_number();
    rest = line;
    int64_t n = 0;
    next_token(rest, tok);
    if (!parse_int(tok, n)) fail(name, line_place(ln), "bad face vertex count " + quote(tok));
    if (n < 3) fail(name, line_place(ln), "a face needs at least 3 vertices, found " + std::to_string(n));
    if (n > nv) fail(name, line_place(ln), "a face of " + std::to_string(n) + " vertices in a mesh of " + std::to_string(nv));
    if (n > 3 && !budget.charge(face_bytes(static_cast<size_t>(n)) - face_bytes(3)))
      fail(name, line_place(ln), "the mesh needs more than the memory limit of " + std::to_string(budget.limit()) + " bytes");
    ids.clear();
    for (int64_t j = 0; j < n; ++j) {
      if (!next_token(rest, tok))
        fail(name, line_place(ln), "the face lists " + std::to_string(j) + " of its " + std::to_string(n) + " vertices");
      int64_t id = 0;
      if (!parse_int(tok, id)) fail(name, line_place(ln), "bad vertex index " + quote(tok));
      if (id < 0 || id >= nv)
        fail(name, line_place(ln), "vertex index " + std::to_string(id) + " out of range (" + std::to_string(nv) + " vertices)");
      ids.push_back(static_cast<int>(id));
    }
    if (mesh.face_vertices.size() + ids.size() >= static_cast<size_t>(std::numeric_limits<int>::max()))
      fail(name, line_place(ln), "too many face vertices");
    mesh.add_face(ids.data(), static_cast<int>(ids.size()));
  }
}

}  // namespace

Mesh read_off(std::string_view bytes, const std::string& name, const ReadOptions& options) {
  LineReader lines(bytes.data(), bytes.data() + bytes.size());
  std::string_view line, rest;
  if (!next_content(lines, line)) fail(name, "header", "no OFF header or counts");
  const Layout layout = parse_keyword(lines, line, rest, name);
  const Counts counts = parse_counts(lines, rest, name);
  MemoryBudget budget(options.max_memory_bytes, bytes.size());
  check_counts(counts, static_cast<uint64_t>(bytes.data() + bytes.size() - lines.position()), layout.colored, budget, name);
  Mesh mesh;
  const auto nv = static_cast<size_t>(counts.vertices), nf = static_cast<size_t>(counts.faces);
  reserve_mesh(mesh, nv, nf, 3 * nf, nf);
  read_vertices(lines, counts.vertices, layout, mesh, name);
  read_faces(lines, counts.faces, counts.vertices, budget, mesh, name);
  return mesh;
}

}  // namespace polychrome::io_detail
