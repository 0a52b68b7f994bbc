// polychrome — glTF 2.0 reader: .glb (binary container) and .gltf (JSON; buffers as base64 data
// URIs or files beside it).
//
// The triangles of every mesh primitive (mode 4 triangles, 5 strip, 6 fan; points and lines are
// skipped) in scene order: the default scene's nodes depth-first, each mesh instance in its
// node's world transform (matrix or TRS); without scenes, every mesh once, untransformed. The
// vertices of each primitive follow in their accessor order, so a file polychrome wrote (one
// node, one mesh, one primitive) reads back in its own order. POSITION must be float VEC3;
// indices unsigned byte / short / int; COLOR_0 float or normalized unsigned byte / short, VEC3
// or VEC4 (alpha ignored), linear as glTF says, encoded to sRGB like every other color here.
// Colors are kept only when every primitive has them. Strip and fan triangles with a repeated
// vertex are dropped (they are joins, not faces); list triangles are kept as given.
//
// Every offset, stride, count and index is checked against the bytes it reads before it is
// used; sparse accessors, Draco/meshopt compression and URIs with a scheme other than data:
// are refused with a message.
#include <cmath>
#include <fstream>
#include <sstream>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "parse_util.h"

namespace polychrome::io_detail {
namespace {

using json = nlohmann::json;

constexpr uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;
constexpr uint32_t kChunkBin = 0x004E4942;
constexpr int kMaxNodeDepth = 64;

uint32_t le32(std::string_view b, size_t at) {
  return uint32_t(uint8_t(b[at])) | uint32_t(uint8_t(b[at + 1])) << 8 | uint32_t(uint8_t(b[at + 2])) << 16 |
         uint32_t(uint8_t(b[at + 3])) << 24;
}

double linear_to_srgb(double c) {
  if (!(c > 0.0)) return 0.0;
  if (c >= 1.0) return 1.0;
  return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
}

/// A JSON value for an error message: scalars as written (cut at 40 characters), others by type
/// (never dumped whole: a hostile file can nest them deeply).
std::string describe(const json& v) {
  if (!v.is_primitive()) return std::string(v.type_name());
  std::string s = v.dump();
  return s.size() > 40 ? s.substr(0, 40) + "..." : s;
}

int base64_value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+' || c == '-') return 62;
  if (c == '/' || c == '_') return 63;
  return -1;
}

class Reader {
 public:
  Reader(std::string_view bytes, const std::string& name, const ReadOptions& options)
      : name_(name), budget_(options.max_memory_bytes, bytes.size()) {
    std::string_view text = bytes;
    if (bytes.size() >= 4 && le32(bytes, 0) == kGlbMagic) text = split_glb(bytes);
    doc_ = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions*/ false);
    if (doc_.is_discarded()) fail(name_, "JSON", "not valid JSON");
    if (!doc_.is_object()) fail(name_, "JSON", "the top level is not an object");
    const json* asset = member(doc_, "asset");
    const json* version = asset && asset->is_object() ? member(*asset, "version") : nullptr;
    if (!version || !version->is_string()) fail(name_, "asset", "no asset.version (not a glTF 2.0 file)");
    if (version->get_ref<const std::string&>().rfind("2", 0) != 0)
      fail(name_, "asset", "glTF version " + describe(*version) + " (only 2.x is read)");
    if (const json* req = member(doc_, "extensionsRequired"); req && req->is_array() && !req->empty())
      fail(name_, "extensionsRequired", "needs extension " + describe(req->front()) + " (not supported)");
  }

  Mesh read() {
    load_buffers();
    const json* scenes = member(doc_, "scenes");
    if (scenes && scenes->is_array() && !scenes->empty()) {
      size_t scene = 0;
      if (const json* s = member(doc_, "scene")) scene = index_of(*s, scenes->size(), "scene");
      const json& sc = (*scenes)[scene];
      if (const json* nodes = sc.is_object() ? member(sc, "nodes") : nullptr) {
        if (!nodes->is_array()) fail(name_, "scenes[" + std::to_string(scene) + "]", "nodes is not an array");
        for (const json& n : *nodes) visit(index_of(n, count("nodes"), "scene node"), Eigen::Matrix4d::Identity(), 0);
      }
    } else {
      for (size_t m = 0; m < count("meshes"); ++m) add_mesh(m, Eigen::Matrix4d::Identity());
    }
    Mesh mesh = Mesh::from_triangles(std::move(positions_), std::move(triangles_));
    if (all_colored_ && !colors_.empty() && colors_.size() == mesh.positions.size()) mesh.colors = std::move(colors_);
    return mesh;
  }

 private:
  std::string name_;
  MemoryBudget budget_;
  json doc_;
  std::string_view glb_bin_;
  bool has_glb_bin_ = false;
  std::vector<std::string> owned_;       // decoded data URIs and external files
  std::vector<std::string_view> buffers_;
  std::vector<Vec3> positions_, colors_;
  std::vector<Tri> triangles_;
  bool all_colored_ = true;
  size_t instances_ = 0, visits_ = 0;

  static const json* member(const json& j, const char* key) {
    auto it = j.find(key);
    return it == j.end() ? nullptr : &*it;
  }

  size_t count(const char* array) const {
    const json* a = member(doc_, array);
    return a && a->is_array() ? a->size() : 0;
  }

  const json& item(const char* array, size_t i) const {
    const json& x = doc_[array][i];
    if (!x.is_object()) fail(name_, std::string(array) + "[" + std::to_string(i) + "]", "is not an object");
    return x;
  }

  size_t index_of(const json& v, size_t size, const std::string& what) const {
    if (!v.is_number_unsigned() || v.get<uint64_t>() >= size)
      fail(name_, what, "index " + describe(v) + " out of range (" + std::to_string(size) + " entries)");
    return static_cast<size_t>(v.get<uint64_t>());
  }

  uint64_t unsigned_or(const json& obj, const char* key, uint64_t fallback, const std::string& place) const {
    const json* v = member(obj, key);
    if (!v) return fallback;
    if (!v->is_number_unsigned()) fail(name_, place, std::string(key) + " is not a non-negative integer");
    return v->get<uint64_t>();
  }

  std::string_view split_glb(std::string_view b) {
    if (b.size() < 20) fail(name_, "header", "truncated GLB header");
    if (le32(b, 4) != 2) fail(name_, "header", "GLB version " + std::to_string(le32(b, 4)) + " (only 2 is read)");
    const uint64_t length = le32(b, 8);
    if (length > b.size()) fail(name_, "header", "GLB length " + std::to_string(length) + " beyond the file's " +
                                                     std::to_string(b.size()) + " bytes");
    b = b.substr(0, length);
    std::string_view text;
    bool have_json = false;
    for (size_t at = 12; at + 8 <= b.size();) {
      const uint64_t len = le32(b, at), type = le32(b, at + 4);
      if (len > b.size() - at - 8) fail(name_, "chunk at byte " + std::to_string(at), "runs past the end of the file");
      std::string_view data = b.substr(at + 8, len);
      if (!have_json) {
        if (type != kChunkJson) fail(name_, "chunk at byte " + std::to_string(at), "the first chunk is not JSON");
        text = data, have_json = true;
      } else if (type == kChunkBin && !has_glb_bin_) {
        glb_bin_ = data, has_glb_bin_ = true;
      }
      at += 8 + ((len + 3) & ~uint64_t(3));
    }
    if (!have_json) fail(name_, "header", "no JSON chunk");
    return text;
  }

  std::string decode_base64(std::string_view s, const std::string& place) {
    if (!budget_.charge(s.size() / 4 * 3 + 3)) fail(name_, place, "the buffer exceeds the memory limit");
    std::string out;
    out.reserve(s.size() / 4 * 3 + 3);
    uint32_t acc = 0;
    int bits = 0;
    for (char c : s) {
      if (c == '=') break;
      const int v = base64_value(c);
      if (v < 0) fail(name_, place, "invalid base64 data");
      acc = (acc << 6) | uint32_t(v);
      bits += 6;
      if (bits >= 8) {
        bits -= 8;
        out.push_back(static_cast<char>((acc >> bits) & 0xFF));
      }
    }
    return out;
  }

  std::string read_external(const std::string& uri, const std::string& place) {
    if (uri.find("://") != std::string::npos || uri.empty() || uri[0] == '/' || uri.find("..") != std::string::npos)
      fail(name_, place, "buffer URI '" + uri.substr(0, 80) + "' is not a relative file name (only data: URIs and files beside the .gltf are read)");
    const size_t slash = name_.find_last_of('/');
    const std::string path = (slash == std::string::npos ? std::string() : name_.substr(0, slash + 1)) + uri;
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(name_, place, "cannot open buffer file '" + path + "'");
    in.seekg(0, std::ios::end);
    const std::streamoff size = in.tellg();
    if (size < 0) fail(name_, place, "cannot read buffer file '" + path + "'");
    if (!budget_.charge(static_cast<size_t>(size))) fail(name_, place, "buffer file '" + path + "' exceeds the memory limit");
    std::string data(static_cast<size_t>(size), '\0');
    in.seekg(0);
    in.read(data.data(), size);
    if (!in) fail(name_, place, "cannot read buffer file '" + path + "'");
    return data;
  }

  void load_buffers() {
    const size_t n = count("buffers");
    owned_.reserve(n);
    for (size_t i = 0; i < n; ++i) {
      const std::string place = "buffers[" + std::to_string(i) + "]";
      const json& b = item("buffers", i);
      const uint64_t length = unsigned_or(b, "byteLength", 0, place);
      std::string_view data;
      const json* uri = member(b, "uri");
      if (!uri) {
        if (!has_glb_bin_ || i != 0) fail(name_, place, "no uri and no GLB binary chunk");
        data = glb_bin_;
      } else {
        if (!uri->is_string()) fail(name_, place, "uri is not a string");
        const std::string& u = uri->get_ref<const std::string&>();
        if (u.rfind("data:", 0) == 0) {
          const size_t comma = u.find(',');
          if (comma == std::string::npos || u.substr(0, comma).find(";base64") == std::string::npos)
            fail(name_, place, "data URI is not base64");
          owned_.push_back(decode_base64(std::string_view(u).substr(comma + 1), place));
        } else {
          owned_.push_back(read_external(u, place));
        }
        data = owned_.back();
      }
      if (length > data.size())
        fail(name_, place, "byteLength " + std::to_string(length) + " but only " + std::to_string(data.size()) + " bytes");
      buffers_.push_back(data.substr(0, length));
    }
  }

  /// The bytes of one accessor's elements: data + i * stride, each `element` bytes.
  struct View {
    const char* data = nullptr;
    size_t count = 0, stride = 0;
    int components = 0, component_type = 0;
    bool normalized = false;
  };

  static int component_bytes(int type) {
    switch (type) {
      case 5120: case 5121: return 1;
      case 5122: case 5123: return 2;
      case 5125: case 5126: return 4;
      default: return 0;
    }
  }

  View accessor(size_t a, const std::string& what) {
    const std::string place = "accessors[" + std::to_string(a) + "] (" + what + ")";
    const json& acc = item("accessors", a);
    if (member(acc, "sparse")) fail(name_, place, "sparse accessors are not supported");
    View v;
    v.count = unsigned_or(acc, "count", 0, place);
    const json* ct = member(acc, "componentType");
    if (!ct || !ct->is_number_integer()) fail(name_, place, "no componentType");
    v.component_type = ct->get<int>();
    const int cb = component_bytes(v.component_type);
    if (cb == 0) fail(name_, place, "unknown componentType " + describe(*ct));
    const json* type = member(acc, "type");
    if (!type || !type->is_string()) fail(name_, place, "no type");
    const std::string& t = type->get_ref<const std::string&>();
    v.components = t == "SCALAR" ? 1 : t == "VEC2" ? 2 : t == "VEC3" ? 3 : t == "VEC4" ? 4 : 0;
    if (v.components == 0) fail(name_, place, "type " + t + " is not SCALAR or VEC2-4");
    if (const json* nz = member(acc, "normalized"); nz && nz->is_boolean()) v.normalized = nz->get<bool>();
    const size_t element = size_t(cb) * v.components;
    const json* bv = member(acc, "bufferView");
    if (!bv) fail(name_, place, "no bufferView (all-zero accessors are not supported)");
    const size_t view_index = index_of(*bv, count("bufferViews"), place + " bufferView");
    const json& view = item("bufferViews", view_index);
    const std::string vplace = "bufferViews[" + std::to_string(view_index) + "]";
    const json* buf = member(view, "buffer");
    if (!buf) fail(name_, vplace, "no buffer");
    const std::string_view buffer = buffers_[index_of(*buf, buffers_.size(), vplace + " buffer")];
    const uint64_t view_offset = unsigned_or(view, "byteOffset", 0, vplace);
    const uint64_t view_length = unsigned_or(view, "byteLength", 0, vplace);
    if (view_offset > buffer.size() || view_length > buffer.size() - view_offset)
      fail(name_, vplace, "runs past the end of its buffer");
    v.stride = unsigned_or(view, "byteStride", 0, vplace);
    if (v.stride == 0) v.stride = element;
    if (v.stride < element) fail(name_, vplace, "byteStride " + std::to_string(v.stride) + " is smaller than an element");
    const uint64_t offset = unsigned_or(acc, "byteOffset", 0, place);
    if (v.count > 0) {
      // offset + stride (count − 1) + element ≤ view_length, without overflow.
      if (offset > view_length || element > view_length - offset ||
          (v.count - 1) > (view_length - offset - element) / v.stride)
        fail(name_, place, std::to_string(v.count) + " elements run past the end of their bufferView");
    }
    v.data = buffer.data() + view_offset + offset;
    return v;
  }

  static double component(const View& v, size_t i, int k) {
    const char* p = v.data + i * v.stride + size_t(k) * component_bytes(v.component_type);
    auto get = [p](auto x) {
      std::memcpy(&x, p, sizeof x);
      return x;
    };
    switch (v.component_type) {
      case 5120: return v.normalized ? std::max(get(int8_t()) / 127.0, -1.0) : get(int8_t());
      case 5121: return v.normalized ? get(uint8_t()) / 255.0 : get(uint8_t());
      case 5122: return v.normalized ? std::max(get(int16_t()) / 32767.0, -1.0) : get(int16_t());
      case 5123: return v.normalized ? get(uint16_t()) / 65535.0 : get(uint16_t());
      case 5125: return get(uint32_t());
      default: return get(float());
    }
  }

  void visit(size_t node, const Eigen::Matrix4d& parent, int depth) {
    const std::string place = "nodes[" + std::to_string(node) + "]";
    if (++visits_ > 1000000) fail(name_, place, "more than a million node visits");
    if (depth > kMaxNodeDepth) fail(name_, place, "nodes nested deeper than " + std::to_string(kMaxNodeDepth) + " (a cycle?)");
    const json& n = item("nodes", node);
    Eigen::Matrix4d local = Eigen::Matrix4d::Identity();
    if (const json* m = member(n, "matrix")) {
      if (!m->is_array() || m->size() != 16) fail(name_, place, "matrix is not 16 numbers");
      for (int k = 0; k < 16; ++k) {
        if (!(*m)[k].is_number()) fail(name_, place, "matrix is not 16 numbers");
        local(k % 4, k / 4) = (*m)[k].get<double>();  // column-major
      }
    } else {
      auto numbers = [&](const char* key, int size, Eigen::VectorXd fallback) {
        const json* a = member(n, key);
        if (!a) return fallback;
        if (!a->is_array() || static_cast<int>(a->size()) != size) fail(name_, place, std::string(key) + " has the wrong size");
        Eigen::VectorXd out(size);
        for (int k = 0; k < size; ++k) {
          if (!(*a)[k].is_number()) fail(name_, place, std::string(key) + " is not numbers");
          out[k] = (*a)[k].get<double>();
        }
        return out;
      };
      const Eigen::VectorXd t = numbers("translation", 3, Eigen::Vector3d::Zero());
      const Eigen::VectorXd r = numbers("rotation", 4, Eigen::Vector4d(0, 0, 0, 1));
      const Eigen::VectorXd s = numbers("scale", 3, Eigen::Vector3d::Ones());
      Eigen::Quaterniond q(r[3], r[0], r[1], r[2]);  // glTF stores x, y, z, w
      if (!(q.norm() > 0)) fail(name_, place, "rotation is not a unit quaternion");
      q.normalize();
      local.topLeftCorner<3, 3>() = q.toRotationMatrix() * Eigen::Vector3d(s[0], s[1], s[2]).asDiagonal();
      local.topRightCorner<3, 1>() = Eigen::Vector3d(t[0], t[1], t[2]);
    }
    if (!local.allFinite()) fail(name_, place, "its transform is not finite");
    const Eigen::Matrix4d world = parent * local;
    if (const json* mesh = member(n, "mesh")) add_mesh(index_of(*mesh, count("meshes"), place + " mesh"), world);
    if (const json* children = member(n, "children")) {
      if (!children->is_array()) fail(name_, place, "children is not an array");
      for (const json& c : *children) visit(index_of(c, count("nodes"), place + " child"), world, depth + 1);
    }
  }

  void add_mesh(size_t m, const Eigen::Matrix4d& world) {
    const std::string place = "meshes[" + std::to_string(m) + "]";
    if (++instances_ > 100000) fail(name_, place, "more than 100000 mesh instances");
    const json& mesh = item("meshes", m);
    const json* prims = member(mesh, "primitives");
    if (!prims || !prims->is_array()) fail(name_, place, "no primitives");
    for (size_t p = 0; p < prims->size(); ++p) add_primitive((*prims)[p], place + ".primitives[" + std::to_string(p) + "]", world);
  }

  void add_primitive(const json& prim, const std::string& place, const Eigen::Matrix4d& world) {
    if (!prim.is_object()) fail(name_, place, "is not an object");
    const uint64_t mode = unsigned_or(prim, "mode", 4, place);
    if (mode < 4) return;  // points and lines: no faces
    if (mode > 6) fail(name_, place, "unknown mode " + std::to_string(mode));
    if (const json* ext = member(prim, "extensions"); ext && ext->is_object() && !ext->empty())
      fail(name_, place, "uses extension " + ext->begin().key() + " (compressed meshes are not supported)");
    const json* attributes = member(prim, "attributes");
    const json* pos = attributes && attributes->is_object() ? member(*attributes, "POSITION") : nullptr;
    if (!pos) fail(name_, place, "no POSITION attribute");
    const View P = accessor(index_of(*pos, count("accessors"), place + " POSITION"), "POSITION");
    if (P.components != 3 || P.component_type != 5126) fail(name_, place, "POSITION is not float VEC3");
    const size_t base = positions_.size();
    if (P.count > size_t(std::numeric_limits<int>::max()) - base) fail(name_, place, "too many vertices");
    if (!budget_.charge(P.count * (kBytesPerVertex + kBytesPerColor))) fail(name_, place, "the vertices exceed the memory limit");
    reserve_large(positions_, base + P.count);
    for (size_t i = 0; i < P.count; ++i) {
      const Eigen::Vector4d x(component(P, i, 0), component(P, i, 1), component(P, i, 2), 1.0);
      const Eigen::Vector4d y = world * x;
      const Vec3 q = y.head<3>() / (y[3] != 0 ? y[3] : 1.0);
      if (!q.allFinite()) fail(name_, place, "POSITION " + std::to_string(i) + " is not finite");
      positions_.push_back(q);
    }
    // Colors.
    const json* col = attributes ? member(*attributes, "COLOR_0") : nullptr;
    if (col && all_colored_) {
      const View C = accessor(index_of(*col, count("accessors"), place + " COLOR_0"), "COLOR_0");
      const bool ok_type = C.component_type == 5126 || (C.normalized && (C.component_type == 5121 || C.component_type == 5123));
      if (C.count != P.count || (C.components != 3 && C.components != 4) || !ok_type)
        fail(name_, place, "COLOR_0 must be float or normalized unsigned VEC3/VEC4 with one color per vertex");
      colors_.resize(base);  // earlier primitives were all colored
      for (size_t i = 0; i < C.count; ++i) {
        Vec3 c;
        for (int k = 0; k < 3; ++k) c[k] = linear_to_srgb(component(C, i, k));
        colors_.push_back(c);
      }
    } else {
      all_colored_ = false;
      colors_.clear();
    }
    // Triangles.
    std::vector<uint32_t> ids;
    if (const json* ind = member(prim, "indices")) {
      const View I = accessor(index_of(*ind, count("accessors"), place + " indices"), "indices");
      if (I.components != 1 || !(I.component_type == 5121 || I.component_type == 5123 || I.component_type == 5125))
        fail(name_, place, "indices are not unsigned byte, short or int SCALAR");
      if (!budget_.charge(I.count * sizeof(uint32_t))) fail(name_, place, "the indices exceed the memory limit");
      ids.resize(I.count);
      for (size_t i = 0; i < I.count; ++i) {
        const double v = component(I, i, 0);
        if (!(v < double(P.count))) fail(name_, place, "index " + std::to_string(uint64_t(v)) + " at " + std::to_string(i) +
                                                        " out of range (" + std::to_string(P.count) + " vertices)");
        ids[i] = static_cast<uint32_t>(v);
      }
    } else {
      ids.resize(P.count);
      for (size_t i = 0; i < P.count; ++i) ids[i] = static_cast<uint32_t>(i);
    }
    const size_t n = ids.size();
    const size_t tris = mode == 4 ? n / 3 : (n >= 3 ? n - 2 : 0);
    if (mode == 4 && n % 3 != 0) fail(name_, place, std::to_string(n) + " indices do not make whole triangles");
    if (!budget_.charge(tris * kBytesPerTriangle)) fail(name_, place, "the triangles exceed the memory limit");
    reserve_large(triangles_, triangles_.size() + tris);
    auto add = [&](uint32_t a, uint32_t b, uint32_t c, bool drop_degenerate) {
      if (drop_degenerate && (a == b || b == c || a == c)) return;
      triangles_.push_back({int(base + a), int(base + b), int(base + c)});
    };
    for (size_t t = 0; t < tris; ++t) {
      if (mode == 4) add(ids[3 * t], ids[3 * t + 1], ids[3 * t + 2], false);
      else if (mode == 5) t % 2 == 0 ? add(ids[t], ids[t + 1], ids[t + 2], true) : add(ids[t], ids[t + 2], ids[t + 1], true);
      else add(ids[0], ids[t + 1], ids[t + 2], true);
    }
  }
};

}  // namespace

Mesh read_gltf(std::string_view bytes, const std::string& name, const ReadOptions& options) {
  Reader r(bytes, name, options);
  return r.read();
}

}  // namespace polychrome::io_detail
