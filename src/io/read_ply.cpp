// polychrome — PLY reader (ascii, binary_little_endian, binary_big_endian).
//
// The header is read first and checked as a whole: every element's count times the fewest
// bytes one instance can take must fit in the data that follows, and the mesh it declares must
// fit in ReadOptions::max_memory_bytes — before anything is allocated. Then the elements are
// read in order: `vertex` (x y z, optional red green blue / r g b), `face` (a list
// `vertex_indices` or `vertex_index`), `tristrips` (a list `vertex_indices`, strips separated
// by -1), and any other element skipped.
#include <algorithm>
#include <array>
#include <bit>
#include <optional>
#include <unordered_set>
#include <vector>

#include "parse_util.h"

namespace polychrome::io_detail {
namespace {

enum class Type { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

size_t type_size(Type t) {
  switch (t) {
    case Type::Int8: case Type::UInt8: return 1;
    case Type::Int16: case Type::UInt16: return 2;
    case Type::Int32: case Type::UInt32: case Type::Float32: return 4;
    case Type::Float64: return 8;
  }
  return 1;
}

bool is_float(Type t) { return t == Type::Float32 || t == Type::Float64; }

std::optional<Type> parse_type(std::string_view s) {
  if (s == "char" || s == "int8") return Type::Int8;
  if (s == "uchar" || s == "uint8") return Type::UInt8;
  if (s == "short" || s == "int16") return Type::Int16;
  if (s == "ushort" || s == "uint16") return Type::UInt16;
  if (s == "int" || s == "int32") return Type::Int32;
  if (s == "uint" || s == "uint32") return Type::UInt32;
  if (s == "float" || s == "float32") return Type::Float32;
  if (s == "double" || s == "float64") return Type::Float64;
  return std::nullopt;
}

struct Property {
  std::string name;
  Type type = Type::Float32;        ///< the value type (list items for a list)
  bool is_list = false;
  Type count_type = Type::UInt8;    ///< lists only
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> properties;
  size_t header_line = 0;
  /// Fewest bytes one instance takes: binary, sum of scalar sizes and list count sizes; ascii,
  /// one character and one separator per scalar or list count.
  uint64_t min_bytes(bool ascii) const {
    uint64_t n = 0;
    for (const Property& p : properties) n += ascii ? 2 : type_size(p.is_list ? p.count_type : p.type);
    return n;
  }
  int find(std::string_view a, std::string_view b = {}, std::string_view c = {}) const {
    for (size_t i = 0; i < properties.size(); ++i) {
      const std::string& n = properties[i].name;
      if (n == a || (!b.empty() && n == b) || (!c.empty() && n == c)) return static_cast<int>(i);
    }
    return -1;
  }
};

enum class Format { Ascii, BinaryLE, BinaryBE };

/// Reads scalars one after another from the data section, in either encoding.
class DataCursor {
 public:
  DataCursor(const char* begin, const char* end, Format format, const std::string& name)
      : p_(begin), end_(end), format_(format), name_(name) {
    swap_ = (format == Format::BinaryLE) != (std::endian::native == std::endian::little);
  }

  /// The next value as a double (integers of every PLY type are exact in a double).
  /// `where` names the place for errors (called only on failure).
  template <typename Where>
  double read(Type t, const Where& where) {
    if (format_ == Format::Ascii) return read_ascii(where);
    const size_t n = type_size(t);
    if (static_cast<size_t>(end_ - p_) < n) fail(name_, where(), "unexpected end of file (truncated data)");
    unsigned char b[8];
    std::memcpy(b, p_, n);
    p_ += n;
    if (swap_) std::reverse(b, b + n);
    switch (t) {
      case Type::Int8: { int8_t v; std::memcpy(&v, b, 1); return v; }
      case Type::UInt8: return b[0];
      case Type::Int16: { int16_t v; std::memcpy(&v, b, 2); return v; }
      case Type::UInt16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
      case Type::Int32: { int32_t v; std::memcpy(&v, b, 4); return v; }
      case Type::UInt32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
      case Type::Float32: { float v; std::memcpy(&v, b, 4); return v; }
      case Type::Float64: { double v; std::memcpy(&v, b, 8); return v; }
    }
    return 0.0;
  }

  /// Skips `count` values of type t (binary: by size, checked; ascii: token by token).
  template <typename Where>
  void skip(Type t, uint64_t count, const Where& where) {
    if (format_ == Format::Ascii) {
      for (uint64_t i = 0; i < count; ++i) read_ascii(where);
      return;
    }
    uint64_t bytes = 0;
    if (!checked_mul(count, type_size(t), bytes) || bytes > static_cast<uint64_t>(end_ - p_))
      fail(name_, where(), "unexpected end of file (truncated data)");
    p_ += bytes;
  }

  /// Bytes left: binary exactly; ascii, an upper bound on what tokens can still follow.
  uint64_t remaining() const { return static_cast<uint64_t>(end_ - p_); }

 private:
  template <typename Where>
  double read_ascii(const Where& where) {
    while (p_ < end_ && (is_space(*p_) || *p_ == '\n')) ++p_;
    if (p_ == end_) fail(name_, where(), "unexpected end of file (truncated data)");
    const char* s = p_;
    while (p_ < end_ && !is_space(*p_) && *p_ != '\n') ++p_;
    const std::string_view tok(s, static_cast<size_t>(p_ - s));
    double v = 0.0;
    if (!parse_double(tok, v)) fail(name_, where(), "bad number " + quote(tok));
    return v;
  }

  const char* p_;
  const char* end_;
  Format format_;
  bool swap_ = false;
  const std::string& name_;
};

/// An integral value in [lo, hi], or false (NaN and fractions fail).
bool integral_in(double v, double lo, double hi) { return v >= lo && v <= hi && v == std::floor(v); }

/// The header: format and elements, checked line by line.
struct Header {
  Format format = Format::Ascii;
  std::vector<Element> elements;
  const char* data = nullptr;  ///< first byte after end_header
};

Property parse_property(std::string_view rest, const std::string& name, const std::string& place) {
  Property p;
  std::string_view t1;
  if (!next_token(rest, t1)) fail(name, place, "'property' needs a type and a name");
  if (t1 == "list") {
    std::string_view ct, it;
    if (!next_token(rest, ct) || !next_token(rest, it)) fail(name, place, "'property list' needs two types and a name");
    auto c = parse_type(ct), i = parse_type(it);
    if (!c) fail(name, place, "unknown property type " + quote(ct));
    if (!i) fail(name, place, "unknown property type " + quote(it));
    p.is_list = true;
    p.count_type = *c;
    p.type = *i;
  } else {
    auto t = parse_type(t1);
    if (!t) fail(name, place, "unknown property type " + quote(t1));
    p.type = *t;
  }
  std::string_view pn;
  if (!next_token(rest, pn)) fail(name, place, "a property without a name");
  p.name = std::string(pn);
  return p;
}

Header parse_header(std::string_view bytes, const std::string& name) {
  LineReader lines(bytes.data(), bytes.data() + bytes.size());
  std::string_view line, tok;
  {
    std::string_view rest;
    if (!lines.next(line) || (rest = line, !next_token(rest, tok)) || tok != "ply" || next_token(rest, tok))
      fail(name, "header", "not a PLY file (the first line is not 'ply')");
  }
  std::optional<Format> format;
  Header h;
  std::unordered_set<std::string> element_names;  // a set: hostile headers may declare 10^5 elements
  bool ended = false;
  while (lines.next(line)) {
    const size_t ln = lines.line_number();
    const std::string place = "header line " + std::to_string(ln);
    std::string_view rest = line;
    if (!next_token(rest, tok)) continue;
    if (tok == "end_header") {
      ended = true;
      break;
    }
    if (tok == "comment" || tok == "obj_info") continue;
    if (tok == "format") {
      std::string_view f, version;
      if (!next_token(rest, f) || !next_token(rest, version)) fail(name, place, "'format' needs a format and a version");
      if (f == "ascii") format = Format::Ascii;
      else if (f == "binary_little_endian") format = Format::BinaryLE;
      else if (f == "binary_big_endian") format = Format::BinaryBE;
      else fail(name, place, "unknown PLY format " + quote(f));
      if (version != "1.0" && version != "1") fail(name, place, "unsupported PLY version " + quote(version));
    } else if (tok == "element") {
      std::string_view en, count;
      if (!next_token(rest, en) || !next_token(rest, count)) fail(name, place, "'element' needs a name and a count");
      int64_t c = -1;
      if (!parse_int(count, c) || c < 0) fail(name, place, "bad element count " + quote(count));
      Element e;
      e.name = std::string(en);
      e.count = static_cast<uint64_t>(c);
      e.header_line = ln;
      if (!element_names.insert(e.name).second) fail(name, place, "element '" + e.name + "' declared twice");
      h.elements.push_back(std::move(e));
    } else if (tok == "property") {
      if (h.elements.empty()) fail(name, place, "a property before any element");
      h.elements.back().properties.push_back(parse_property(rest, name, place));
    } else {
      fail(name, place, "unknown header keyword " + quote(tok));
    }
  }
  if (!ended) fail(name, "header", "no 'end_header' line (truncated or not a PLY file)");
  if (!format) fail(name, "header", "no 'format' line");
  h.format = *format;
  h.data = lines.position();
  return h;
}

/// Which element and properties carry the vertices (colors: -1 unless all three are scalars).
struct VertexLayout {
  const Element* element = nullptr;
  int ix = -1, iy = -1, iz = -1, ir = -1, ig = -1, ib = -1;
  int count = 0;
};

VertexLayout vertex_layout(const Header& h, const std::string& name) {
  VertexLayout l;
  for (const Element& e : h.elements) {
    if (e.name != "vertex") continue;
    l.element = &e;
    l.ix = e.find("x"), l.iy = e.find("y"), l.iz = e.find("z");
    const std::string place = "header line " + std::to_string(e.header_line);
    if (l.ix < 0 || l.iy < 0 || l.iz < 0) fail(name, place, "element 'vertex' lacks a property x, y or z");
    for (int i : {l.ix, l.iy, l.iz})
      if (e.properties[i].is_list) fail(name, place, "vertex coordinate '" + e.properties[i].name + "' is a list");
    l.ir = e.find("red", "r", "diffuse_red"), l.ig = e.find("green", "g", "diffuse_green"), l.ib = e.find("blue", "b", "diffuse_blue");
    if (l.ir < 0 || l.ig < 0 || l.ib < 0 || e.properties[l.ir].is_list || e.properties[l.ig].is_list ||
        e.properties[l.ib].is_list)
      l.ir = l.ig = l.ib = -1;
  }
  if (!l.element) fail(name, "header", "no element 'vertex'");
  if (l.element->count > static_cast<uint64_t>(std::numeric_limits<int>::max()))
    fail(name, "header line " + std::to_string(l.element->header_line),
         "vertex count " + std::to_string(l.element->count) + " is too large");
  l.count = static_cast<int>(l.element->count);
  return l;
}

/// Checks every element's count against the data size, before anything is allocated; returns
/// the number of faces declared.
uint64_t check_counts(const Header& h, uint64_t data_bytes, const std::string& name) {
  uint64_t min_total = 0, faces_declared = 0;
  const bool ascii = h.format == Format::Ascii;
  for (const Element& e : h.elements) {
    uint64_t need = 0;
    const uint64_t per = std::max<uint64_t>(e.min_bytes(ascii), 1);
    if (!checked_mul(e.count, per, need) || need > data_bytes + 1 || (min_total += need) > data_bytes + 1)
      fail(name, "header line " + std::to_string(e.header_line),
           "element '" + e.name + "' declares " + std::to_string(e.count) + " instances, more than the " +
               std::to_string(data_bytes) + " bytes of data can hold");
    if (e.name == "face") faces_declared = e.count;
  }
  if (faces_declared > static_cast<uint64_t>(std::numeric_limits<int>::max()))
    fail(name, "header", "face count " + std::to_string(faces_declared) + " is too large");
  return faces_declared;
}

/// Reads the elements' data into a mesh (reserved from the header's counts).
class DataReader {
 public:
  DataReader(const Header& h, const VertexLayout& layout, std::string_view bytes, const std::string& name,
             MemoryBudget& budget, Mesh& mesh, std::vector<Vec3>& colors)
      : layout_(layout), name_(name), budget_(budget), mesh_(mesh), colors_(colors),
        in_(h.data, bytes.data() + bytes.size(), h.format, name) {
    if (layout.ir >= 0) colors_are_float_ = is_float(layout.element->properties[layout.ir].type);
  }

  void read(const Element& e) {
    uint64_t index = 0;
    const auto where = [&] { return element_place(e.name, index); };
    const bool is_vertex = &e == layout_.element;
    const bool is_face = e.name == "face";
    const bool is_strips = e.name == "tristrips";
    int ilist = -1;
    if (is_face || is_strips) {
      ilist = e.find("vertex_indices", "vertex_index");
      if (ilist < 0 || !e.properties[ilist].is_list)
        fail(name_, "header line " + std::to_string(e.header_line), "element '" + e.name + "' has no list 'vertex_indices'");
    }
    const VertexLayout& l = layout_;
    for (index = 0; index < e.count; ++index) {
      double xyz[3] = {0, 0, 0}, rgb[3] = {0, 0, 0};
      for (int k = 0; k < static_cast<int>(e.properties.size()); ++k) {
        const Property& p = e.properties[k];
        if (p.is_list) {
          const double c = in_.read(p.count_type, where);
          if (!integral_in(c, 0, 4294967295.0)) fail(name_, where(), "bad list length " + number(c));
          const uint64_t n = static_cast<uint64_t>(c);
          if (k != ilist) in_.skip(p.type, n, where);
          else if (is_face) face(p.type, n, where);
          else strip(p.type, n, where);
          continue;
        }
        const double v = in_.read(p.type, where);
        if (!is_vertex) continue;
        if (k == l.ix || k == l.iy || k == l.iz) {
          if (!std::isfinite(v)) fail(name_, where(), "non-finite coordinate " + p.name + " = " + number(v));
          xyz[k == l.ix ? 0 : (k == l.iy ? 1 : 2)] = v;
        } else if (k == l.ir || k == l.ig || k == l.ib) {
          if (std::isnan(v)) fail(name_, where(), "color " + p.name + " is NaN");
          rgb[k == l.ir ? 0 : (k == l.ig ? 1 : 2)] = v;
        }
      }
      if (is_vertex) {
        mesh_.positions[index] = Vec3(xyz[0], xyz[1], xyz[2]);
        if (l.ir >= 0) {
          const Vec3 c(rgb[0], rgb[1], rgb[2]);
          colors_[index] = (colors_are_float_ ? c : c / 255.0).cwiseMax(0.0).cwiseMin(1.0);
        }
      }
    }
  }

 private:
  template <typename Where>
  void too_big(const Where& where) {
    fail(name_, where(), "the mesh needs more than the memory limit of " + std::to_string(budget_.limit()) + " bytes");
  }

  /// One polygon of a `face` element's list.
  template <typename Where>
  void face(Type type, uint64_t n, const Where& where) {
    const int nv = layout_.count;
    if (n < 3) fail(name_, where(), "a face needs at least 3 vertices, found " + std::to_string(n));
    if (n > static_cast<uint64_t>(nv))
      fail(name_, where(), "a face of " + std::to_string(n) + " vertices in a mesh of " + std::to_string(nv));
    if (n > in_.remaining()) fail(name_, where(), "unexpected end of file (truncated data)");
    // Faces are charged at three corners up front; larger polygons charge the rest as they come.
    if (n > 3 && !budget_.charge(face_bytes(n) - face_bytes(3))) too_big(where);
    ids_.resize(n);
    for (uint64_t j = 0; j < n; ++j) {
      const double v = in_.read(type, where);
      if (!integral_in(v, 0, nv - 1.0))
        fail(name_, where(), "vertex index " + number(v) + " out of range (" + std::to_string(nv) + " vertices)");
      ids_[j] = static_cast<int>(v);
    }
    if (mesh_.face_vertices.size() + n >= static_cast<size_t>(std::numeric_limits<int>::max()))
      fail(name_, where(), "too many face vertices");
    mesh_.add_face(ids_.data(), static_cast<int>(n));
  }

  /// Triangle strips: triangle i of a strip is (s_i, s_i+1, s_i+2), with the first two swapped
  /// for odd i to keep one winding; -1 restarts; degenerate triangles are the strip's glue and
  /// are dropped. Each triangle becomes one input face.
  template <typename Where>
  void strip(Type type, uint64_t n, const Where& where) {
    const int nv = layout_.count;
    if (n > in_.remaining()) fail(name_, where(), "unexpected end of file (truncated data)");
    // At most n - 2 triangles: reserve them (bounded by the bytes checked above), since
    // growing four arrays step by step costs more than the parsing.
    if (n > 2 && budget_.used() + (n - 2) * face_bytes(3) <= budget_.limit()) {
      const size_t t = mesh_.triangles.size() + static_cast<size_t>(n - 2);
      reserve_mesh(mesh_, 0, t, 3 * t, t);
    }
    int window[2] = {-1, -1};
    uint64_t run = 0;  // vertices in the current strip
    for (uint64_t j = 0; j < n; ++j) {
      const double v = in_.read(type, where);
      if (v == -1.0) {
        run = 0;
        continue;
      }
      if (!integral_in(v, 0, nv - 1.0))
        fail(name_, where(), "strip vertex index " + number(v) + " out of range (" + std::to_string(nv) + " vertices)");
      const int c = static_cast<int>(v);
      if (run >= 2) {
        const int a = (run % 2 == 0) ? window[0] : window[1];
        const int b = (run % 2 == 0) ? window[1] : window[0];
        if (a != b && b != c && a != c) {
          if (!budget_.charge(face_bytes(3))) too_big(where);
          if (mesh_.face_vertices.size() + 3 >= static_cast<size_t>(std::numeric_limits<int>::max()))
            fail(name_, where(), "too many faces");
          const int tri[3] = {a, b, c};
          mesh_.add_face(tri, 3);
        }
      }
      window[0] = window[1];
      window[1] = c;
      ++run;
    }
  }

  const VertexLayout& layout_;
  const std::string& name_;
  MemoryBudget& budget_;
  Mesh& mesh_;
  std::vector<Vec3>& colors_;
  DataCursor in_;
  bool colors_are_float_ = false;
  std::vector<int> ids_;
};

}  // namespace

Mesh read_ply(std::string_view bytes, const std::string& name, const ReadOptions& options) {
  const Header header = parse_header(bytes, name);
  const VertexLayout layout = vertex_layout(header, name);
  const int nv = layout.count;
  const uint64_t data_bytes = static_cast<uint64_t>(bytes.data() + bytes.size() - header.data);
  const uint64_t faces_declared = check_counts(header, data_bytes, name);
  MemoryBudget budget(options.max_memory_bytes, bytes.size());
  const size_t vertex_bytes = kBytesPerVertex + (layout.ir >= 0 ? kBytesPerColor : 0);
  if (!budget.charge(static_cast<size_t>(nv) * vertex_bytes) ||
      !budget.charge(static_cast<size_t>(faces_declared) * face_bytes(3)))
    fail(name, "header", "the declared mesh needs more than the memory limit of " + std::to_string(budget.limit()) + " bytes");

  Mesh mesh;
  reserve_mesh(mesh, static_cast<size_t>(nv), static_cast<size_t>(faces_declared), 3 * static_cast<size_t>(faces_declared),
               static_cast<size_t>(faces_declared));
  mesh.positions.resize(static_cast<size_t>(nv), Vec3::Zero());
  std::vector<Vec3> colors;
  if (layout.ir >= 0) {
    reserve_large(colors, static_cast<size_t>(nv));
    colors.resize(static_cast<size_t>(nv), Vec3::Zero());
  }
  mesh.face_offsets.push_back(0);
  DataReader reader(header, layout, bytes, name, budget, mesh, colors);
  for (const Element& e : header.elements) reader.read(e);
  if (layout.ir >= 0) mesh.colors = std::move(colors);
  return mesh;
}

}  // namespace polychrome::io_detail
