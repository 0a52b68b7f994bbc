// polychrome — the scribble file, version 1: parsing, validation against a mesh, writing.
//
// The parser is meant to face untrusted input (the server passes request bodies here, the fuzzer
// random bytes): nesting is capped before any tree is built, the tree is built by a SAX handler
// (nlohmann's SAX parser is iterative), every number is checked for range and finiteness, and
// every error is one line naming the source and the place ("strokes[3].points[7].bary").

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "polychrome/error.h"
#include "polychrome/scribbles/scribbles_format.h"

namespace polychrome {

namespace {

using json = nlohmann::json;

constexpr int kFormatVersion = 1;
constexpr int kMaxDepth = 64;            ///< deepest JSON nesting accepted (the format needs 5)
constexpr double kBaryTolerance = 1e-6;  ///< bary >= -tol, |sum - 1| <= tol
constexpr double kMaxCoordinate = 1e15;  ///< |x| of a position; larger would overflow squared distances

// "line L column C" (1-based, columns count bytes) of the character before byte offset `pos`:
// nlohmann reports the offset just after the character where it stopped.
std::string line_column(const std::string& text, std::size_t pos) {
  const std::size_t at = std::min(pos > 0 ? pos - 1 : 0, text.size());
  std::size_t line = 1, col_start = 0;
  for (std::size_t i = 0; i < at; ++i)
    if (text[i] == '\n') ++line, col_start = i + 1;
  return fmt::format("line {} column {}", line, at - col_start + 1);
}

// Rejects nesting deeper than kMaxDepth before parsing (brackets outside strings).
void check_depth(const std::string& text, const std::string& source) {
  int depth = 0;
  bool in_string = false, escaped = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    else if (c == '[' || c == '{') {
      if (++depth > kMaxDepth)
        throw InputError(source, line_column(text, i + 1), fmt::format("JSON nested deeper than {} levels", kMaxDepth));
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

// Builds the tree from nlohmann's (iterative) SAX parser and records where a syntax error is.
class DomBuilder {
 public:
  explicit DomBuilder(json& root) : root_(root) {}

  bool null() { return put(nullptr); }
  bool boolean(bool v) { return put(v); }
  bool number_integer(json::number_integer_t v) { return put(v); }
  bool number_unsigned(json::number_unsigned_t v) { return put(v); }
  bool number_float(json::number_float_t v, const std::string&) { return put(v); }
  bool string(std::string& v) { return put(std::move(v)); }
  bool binary(json::binary_t&) { return put(nullptr); }  // not produced by the JSON parser
  bool start_object(std::size_t) { return open(json::object()); }
  bool start_array(std::size_t) { return open(json::array()); }
  bool end_object() { return close(); }
  bool end_array() { return close(); }
  bool key(std::string& k) {
    key_ = std::move(k);
    return true;
  }
  bool parse_error(std::size_t position, const std::string&, const json::exception& ex) {
    position_ = position;
    message_ = ex.what();
    return false;
  }

  std::size_t position_ = 0;
  std::string message_;

 private:
  template <class V>
  json* insert(V&& v) {
    if (stack_.empty()) {
      root_ = json(std::forward<V>(v));
      return &root_;
    }
    json& top = *stack_.back();
    if (top.is_array()) {
      top.emplace_back(std::forward<V>(v));
      return &top.back();
    }
    json& slot = top[key_];  // duplicate keys: the last one wins (as nlohmann::json::parse)
    slot = json(std::forward<V>(v));
    return &slot;
  }
  template <class V>
  bool put(V&& v) {
    insert(std::forward<V>(v));
    return true;
  }
  bool open(json&& v) {
    if (stack_.size() >= static_cast<std::size_t>(kMaxDepth)) {  // backstop; check_depth runs first
      message_ = "JSON nested too deeply";
      return false;
    }
    stack_.push_back(insert(std::move(v)));
    return true;
  }
  bool close() {
    stack_.pop_back();
    return true;
  }

  json& root_;
  std::vector<json*> stack_;
  std::string key_;
};

// Replaces bytes that are not well-formed UTF-8 by '?' (nlohmann quotes raw input in its
// messages, and a message must be valid UTF-8 to travel in a JSON reply).
std::string valid_utf8(const std::string& in) {
  std::string out;
  out.reserve(in.size());
  const auto* s = reinterpret_cast<const unsigned char*>(in.data());
  const std::size_t n = in.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned char c = s[i];
    std::size_t len = 0;
    unsigned lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (c < 0x80) len = 1;
    else if (c >= 0xC2 && c <= 0xDF) len = 2;
    else if (c >= 0xE0 && c <= 0xEF) len = 3, lo = c == 0xE0 ? 0xA0 : 0x80, hi = c == 0xED ? 0x9F : 0xBF;
    else if (c >= 0xF0 && c <= 0xF4) len = 4, lo = c == 0xF0 ? 0x90 : 0x80, hi = c == 0xF4 ? 0x8F : 0xBF;
    bool ok = len > 0 && i + len <= n;
    for (std::size_t k = 1; ok && k < len; ++k) {
      const unsigned b = s[i + k];
      ok = k == 1 ? (b >= lo && b <= hi) : (b >= 0x80 && b <= 0xBF);
    }
    if (ok) {
      out.append(in, i, len);
      i += len;
    } else {
      out += '?';
      ++i;
    }
  }
  return out;
}

// nlohmann messages look like "[json.exception.parse_error.101] parse error at line 1, column 5:
// syntax error while parsing value - ..."; keep the part after the position.
std::string clean_json_message(std::string m) {
  if (m.size() > 2 && m[0] == '[') {
    const auto close = m.find("] ");
    if (close != std::string::npos) m = m.substr(close + 2);
  }
  if (m.rfind("parse error", 0) == 0) {
    const auto colon = m.find(": ");
    if (colon != std::string::npos) m = m.substr(colon + 2);
  }
  for (char& c : m)
    if (c == '\n' || c == '\r') c = ' ';
  return valid_utf8(m);
}

// A short, one-line, valid UTF-8 rendering of a value for messages.
std::string show(const json& v) {
  std::string s = v.dump();  // escapes control characters; the lexer has validated UTF-8
  constexpr std::size_t kMax = 40;
  if (s.size() > kMax) {
    std::size_t cut = kMax;
    while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;  // not inside a code point
    s = s.substr(0, cut) + "...";
  }
  return s;
}

std::string type_of(const json& v) {
  if (v.is_number()) return "number";
  return v.type_name();
}

// Reading typed values at a place; every failure throws InputError(source, place, ...).
struct Reader {
  const std::string& source;

  [[noreturn]] void fail(const std::string& place, const std::string& problem) const {
    throw InputError(source, place, problem);
  }

  const json& field(const json& obj, const char* key, const std::string& place) const {
    auto it = obj.find(key);
    if (it == obj.end()) fail(place, fmt::format("missing \"{}\"", key));
    return *it;
  }

  const json& object(const json& v, const std::string& place) const {
    if (!v.is_object()) fail(place, fmt::format("expected an object, found {} {}", type_of(v), show(v)));
    return v;
  }

  const json& array(const json& v, const std::string& place) const {
    if (!v.is_array()) fail(place, fmt::format("expected an array, found {} {}", type_of(v), show(v)));
    return v;
  }

  double number(const json& v, const std::string& place) const {
    if (!v.is_number()) fail(place, fmt::format("expected a number, found {} {}", type_of(v), show(v)));
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(place, fmt::format("{} is not a finite number", show(v)));
    return x;
  }

  // An integral number within int range (1 and 1.0 are accepted; 1.5 and 3e9 are not).
  int integer(const json& v, const std::string& place) const {
    if (!v.is_number()) fail(place, fmt::format("expected an integer, found {} {}", type_of(v), show(v)));
    if (v.is_number_unsigned()) {
      const auto u = v.get<json::number_unsigned_t>();
      if (u > static_cast<json::number_unsigned_t>(std::numeric_limits<int>::max()))
        fail(place, fmt::format("{} is out of range", show(v)));
      return static_cast<int>(u);
    }
    if (v.is_number_integer()) {
      const auto i = v.get<json::number_integer_t>();
      if (i > std::numeric_limits<int>::max() || i < std::numeric_limits<int>::min())
        fail(place, fmt::format("{} is out of range", show(v)));
      return static_cast<int>(i);
    }
    const double x = v.get<double>();
    if (!std::isfinite(x) || x != std::floor(x)) fail(place, fmt::format("{} is not an integer", show(v)));
    if (x > std::numeric_limits<int>::max() || x < std::numeric_limits<int>::min())
      fail(place, fmt::format("{} is out of range", show(v)));
    return static_cast<int>(x);
  }

  std::array<double, 3> triple(const json& v, const std::string& place) const {
    array(v, place);
    if (v.size() != 3) fail(place, fmt::format("expected 3 numbers, found {}", v.size()));
    std::array<double, 3> r{};
    for (int k = 0; k < 3; ++k) r[k] = number(v[k], fmt::format("{}[{}]", place, k));
    return r;
  }
};

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// "#rrggbb" (any case) → lower-cased string and RGB in [0,1]; false when malformed.
bool parse_color(const std::string& s, std::string* lower, Vec3* rgb) {
  if (s.size() != 7 || s[0] != '#') return false;
  std::string out = "#";
  for (int k = 1; k < 7; ++k) {
    if (hex_digit(s[k]) < 0) return false;
    out += static_cast<char>(s[k] >= 'A' && s[k] <= 'F' ? s[k] - 'A' + 'a' : s[k]);
  }
  for (int c = 0; c < 3; ++c) (*rgb)[c] = (16 * hex_digit(s[1 + 2 * c]) + hex_digit(s[2 + 2 * c])) / 255.0;
  *lower = out;
  return true;
}

void check_bary(const Reader& r, const std::array<double, 3>& b, const std::string& place) {
  for (int k = 0; k < 3; ++k)
    if (b[k] < -kBaryTolerance)
      r.fail(fmt::format("{}[{}]", place, k), fmt::format("barycentric coordinate {} is negative", b[k]));
  const double sum = b[0] + b[1] + b[2];
  if (!(std::abs(sum - 1.0) <= kBaryTolerance))
    r.fail(place, fmt::format("barycentric coordinates sum to {}, not 1", sum));
}

void check_position(const Reader& r, const Vec3& p, const std::string& place) {
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(p[k]) || std::abs(p[k]) > kMaxCoordinate)
      r.fail(fmt::format("{}[{}]", place, k), fmt::format("coordinate {} is not finite or beyond ±1e15", p[k]));
}

ScribblePoint parse_point(const Reader& r, const json& v, const std::string& place) {
  r.object(v, place);
  const bool has_face = v.contains("face"), has_vertex = v.contains("vertex"), has_pos = v.contains("position");
  const int kinds = int(has_face) + int(has_vertex) + int(has_pos);
  if (kinds != 1)
    r.fail(place, kinds == 0 ? "expected one of \"face\" (with \"bary\"), \"vertex\" or \"position\""
                             : "has more than one of \"face\", \"vertex\" and \"position\"");
  ScribblePoint p;
  if (has_face) {
    p.kind = ScribblePoint::Kind::Face;
    p.face = r.integer(v["face"], place + ".face");
    if (p.face < 0) r.fail(place + ".face", fmt::format("face id {} is negative", p.face));
    p.bary = r.triple(r.field(v, "bary", place), place + ".bary");
    check_bary(r, p.bary, place + ".bary");
  } else {
    if (v.contains("bary")) r.fail(place, "\"bary\" is only meaningful with \"face\"");
    if (has_vertex) {
      p.kind = ScribblePoint::Kind::Vertex;
      p.vertex = r.integer(v["vertex"], place + ".vertex");
      if (p.vertex < 0) r.fail(place + ".vertex", fmt::format("vertex id {} is negative", p.vertex));
    } else {
      p.kind = ScribblePoint::Kind::Position;
      const auto x = r.triple(v["position"], place + ".position");
      p.position = Vec3(x[0], x[1], x[2]);
      check_position(r, p.position, place + ".position");
    }
  }
  return p;
}

std::vector<ScribblePoint> parse_points(const Reader& r, const json& owner, const std::string& place,
                                        bool allow_empty) {
  const json& pts = r.array(r.field(owner, "points", place), place + ".points");
  if (pts.empty() && !allow_empty) r.fail(place + ".points", "no points");
  std::vector<ScribblePoint> out;
  out.reserve(pts.size());
  for (std::size_t j = 0; j < pts.size(); ++j)
    out.push_back(parse_point(r, pts[j], fmt::format("{}.points[{}]", place, j)));
  return out;
}

// A double written so that it reads back to the same value (nlohmann prints the shortest
// representation that round-trips).
std::string num(double x) { return json(x).dump(); }

std::string point_json(const ScribblePoint& p) {
  switch (p.kind) {
    case ScribblePoint::Kind::Face:
      return fmt::format("{{\"face\": {}, \"bary\": [{}, {}, {}]}}", p.face, num(p.bary[0]), num(p.bary[1]),
                         num(p.bary[2]));
    case ScribblePoint::Kind::Vertex:
      return fmt::format("{{\"vertex\": {}}}", p.vertex);
    case ScribblePoint::Kind::Position:
      return fmt::format("{{\"position\": [{}, {}, {}]}}", num(p.position[0]), num(p.position[1]),
                         num(p.position[2]));
  }
  return "{}";
}

void append_points(std::string& out, const std::vector<ScribblePoint>& pts) {
  out += "[";
  for (std::size_t j = 0; j < pts.size(); ++j) {
    out += j ? ",\n      " : "\n      ";
    out += point_json(pts[j]);
  }
  out += pts.empty() ? "]" : "\n    ]";
}

}  // namespace

std::string stroke_color(const Stroke& s) {
  std::string lower;
  Vec3 rgb;
  if (parse_color(s.color, &lower, &rgb)) return lower;
  auto channel = [&](int c) {
    const double x = std::isfinite(s.rgb[c]) ? std::clamp(s.rgb[c], 0.0, 1.0) : 0.0;
    return static_cast<int>(std::lround(255.0 * x));
  };
  return fmt::format("#{:02x}{:02x}{:02x}", channel(0), channel(1), channel(2));
}

Scribbles parse_scribbles(const std::string& text, const std::string& source) {
  check_depth(text, source);
  json root;
  DomBuilder builder(root);
  if (!json::sax_parse(text, &builder, json::input_format_t::json, /*strict=*/true, /*ignore_comments=*/false))
    throw InputError(source, line_column(text, builder.position_), clean_json_message(builder.message_));

  const Reader r{source};
  if (!root.is_object()) r.fail("top level", fmt::format("expected a JSON object, found {}", type_of(root)));

  const json& format = r.field(root, "format", "top level");
  if (!format.is_string() || format.get<std::string>() != "polychrome-scribbles")
    r.fail("format", fmt::format("expected \"polychrome-scribbles\", found {}", show(format)));
  const int version = r.integer(r.field(root, "version", "top level"), "version");
  if (version > kFormatVersion)
    r.fail("version", fmt::format("version {} is newer than this polychrome reads ({})", version, kFormatVersion));
  if (version < 1) r.fail("version", fmt::format("version {} is not valid (expected {})", version, kFormatVersion));

  Scribbles s;
  const json& strokes = r.array(r.field(root, "strokes", "top level"), "strokes");
  s.strokes.reserve(strokes.size());
  for (std::size_t i = 0; i < strokes.size(); ++i) {
    const std::string place = fmt::format("strokes[{}]", i);
    const json& st = r.object(strokes[i], place);
    Stroke stroke;
    const json& color = r.field(st, "color", place);
    if (!color.is_string() || !parse_color(color.get<std::string>(), &stroke.color, &stroke.rgb))
      r.fail(place + ".color", fmt::format("expected a color \"#rrggbb\", found {}", show(color)));
    stroke.points = parse_points(r, st, place, /*allow_empty=*/false);
    s.strokes.push_back(std::move(stroke));
  }

  auto fl = root.find("feature_lines");
  if (fl != root.end() && !fl->is_null()) {
    r.array(*fl, "feature_lines");
    s.feature_lines.reserve(fl->size());
    for (std::size_t i = 0; i < fl->size(); ++i) {
      const std::string place = fmt::format("feature_lines[{}]", i);
      r.object((*fl)[i], place);
      s.feature_lines.push_back(FeatureLine{parse_points(r, (*fl)[i], place, /*allow_empty=*/true)});
    }
  }
  return s;
}

Scribbles read_scribbles(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot read: " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path + ": cannot read: " + std::strerror(errno));
  return parse_scribbles(ss.str(), path);
}

std::string scribbles_to_json(const Scribbles& s) {
  std::string out = fmt::format("{{\n  \"format\": \"polychrome-scribbles\",\n  \"version\": {},\n  \"strokes\": [",
                                kFormatVersion);
  for (std::size_t i = 0; i < s.strokes.size(); ++i) {
    out += i ? ",\n    " : "\n    ";
    out += fmt::format("{{\"color\": \"{}\", \"points\": ", stroke_color(s.strokes[i]));
    append_points(out, s.strokes[i].points);
    out += "}";
  }
  out += s.strokes.empty() ? "]" : "\n  ]";
  if (!s.feature_lines.empty()) {
    out += ",\n  \"feature_lines\": [";
    for (std::size_t i = 0; i < s.feature_lines.size(); ++i) {
      out += i ? ",\n    " : "\n    ";
      out += "{\"points\": ";
      append_points(out, s.feature_lines[i].points);
      out += "}";
    }
    out += "\n  ]";
  }
  out += "\n}\n";
  return out;
}

void validate_scribbles(const Scribbles& s, const Mesh& mesh, const std::string& source) {
  const Reader r{source};
  auto check = [&](const std::vector<ScribblePoint>& pts, const std::string& owner) {
    for (std::size_t j = 0; j < pts.size(); ++j) {
      const ScribblePoint& p = pts[j];
      const std::string place = fmt::format("{}.points[{}]", owner, j);
      switch (p.kind) {
        case ScribblePoint::Kind::Face:
          if (p.face < 0 || p.face >= mesh.num_faces())
            r.fail(place, fmt::format("face {} is out of range (the mesh has {} faces)", p.face, mesh.num_faces()));
          if (mesh.face_size(p.face) < 3)
            r.fail(place, fmt::format("face {} has {} vertices, not a polygon", p.face, mesh.face_size(p.face)));
          for (int k = 0; k < 3; ++k)
            if (!std::isfinite(p.bary[k])) r.fail(place + ".bary", "not finite");
          check_bary(r, p.bary, place + ".bary");
          break;
        case ScribblePoint::Kind::Vertex:
          if (p.vertex < 0 || p.vertex >= mesh.num_vertices())
            r.fail(place, fmt::format("vertex {} is out of range (the mesh has {} vertices)", p.vertex,
                                      mesh.num_vertices()));
          break;
        case ScribblePoint::Kind::Position:
          check_position(r, p.position, place + ".position");
          break;
      }
    }
  };
  for (std::size_t i = 0; i < s.strokes.size(); ++i) check(s.strokes[i].points, fmt::format("strokes[{}]", i));
  for (std::size_t i = 0; i < s.feature_lines.size(); ++i)
    check(s.feature_lines[i].points, fmt::format("feature_lines[{}]", i));
}

}  // namespace polychrome
