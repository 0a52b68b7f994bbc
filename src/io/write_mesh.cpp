// polychrome — write_mesh: PLY (binary little endian), OBJ and OFF / COFF, and the dispatch by
// extension (glTF lives in write_gltf.cpp). Input faces are written as given; without colors
// the plain format (no color properties) is written.
#include "polychrome/io/write_mesh.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cstring>
#include <limits>
#include <sstream>

#include "mesh_writers.h"
#include "polychrome/error.h"

namespace polychrome {
namespace io_detail {
namespace {

/// Collects output in a string and hands it to the stream in large blocks.
class Out {
 public:
  explicit Out(std::ostream& os) : os_(os) {}
  ~Out() = default;
  void flush() {
    os_.write(buf_.data(), static_cast<std::streamsize>(buf_.size()));
    buf_.clear();
  }
  void text(std::string_view s) {
    buf_.append(s);
    maybe_flush();
  }
  void ch(char c) { buf_.push_back(c); }
  /// Shortest decimal that reads back as exactly the same double.
  void number(double v) {
    char b[32];
    auto r = std::to_chars(b, b + sizeof b, v);
    buf_.append(b, r.ptr);
  }
  /// Like printf("%.6g").
  void number6(double v) {
    char b[32];
    auto r = std::to_chars(b, b + sizeof b, v, std::chars_format::general, 6);
    buf_.append(b, r.ptr);
  }
  void integer(long long v) {
    char b[24];
    auto r = std::to_chars(b, b + sizeof b, v);
    buf_.append(b, r.ptr);
  }
  template <typename T>
  void raw(const T& v) {
    // PLY binary_little_endian: bytes in little-endian order whatever the host.
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));
    buf_.append(reinterpret_cast<const char*>(b), sizeof(T));
  }
  void end_record() { maybe_flush(); }

 private:
  static constexpr size_t kBlock = 1 << 20;
  void maybe_flush() {
    if (buf_.size() >= kBlock) flush();
  }
  std::ostream& os_;
  std::string buf_;
};

double clamp01(double c) { return c > 0.0 ? (c < 1.0 ? c : 1.0) : 0.0; }  // NaN → 0

}  // namespace

void write_ply(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors) {
  const int nv = mesh.num_vertices(), nf = mesh.num_faces();
  int largest = 0;
  for (int f = 0; f < nf; ++f) largest = std::max(largest, mesh.face_size(f));
  // Float coordinates, unless some coordinate is beyond float's range (it would become inf).
  bool wide = false;
  for (const Vec3& p : mesh.positions) wide = wide || p.cwiseAbs().maxCoeff() > std::numeric_limits<float>::max();
  Out out(os);
  out.text("ply\nformat binary_little_endian 1.0\ncomment written by polychrome\nelement vertex ");
  out.integer(nv);
  out.text(wide ? "\nproperty double x\nproperty double y\nproperty double z\n"
                : "\nproperty float x\nproperty float y\nproperty float z\n");
  if (colors) out.text("property uchar red\nproperty uchar green\nproperty uchar blue\n");
  out.text("element face ");
  out.integer(nf);
  // A uchar count holds faces of up to 255 vertices; larger polygons need an int count.
  out.text(largest <= 255 ? "\nproperty list uchar int vertex_indices\nend_header\n"
                          : "\nproperty list int int vertex_indices\nend_header\n");
  for (int v = 0; v < nv; ++v) {
    const Vec3& p = mesh.positions[v];
    for (int k = 0; k < 3; ++k) {
      if (wide) out.raw(p[k]);
      else out.raw(static_cast<float>(p[k]));
    }
    if (colors) {
      const Vec3& c = (*colors)[v];
      out.raw(to_byte(c.x()));
      out.raw(to_byte(c.y()));
      out.raw(to_byte(c.z()));
    }
    out.end_record();
  }
  for (int f = 0; f < nf; ++f) {
    const int n = mesh.face_size(f);
    if (largest <= 255) out.raw(static_cast<unsigned char>(n));
    else out.raw(static_cast<int32_t>(n));
    for (int k = mesh.face_offsets[f]; k < mesh.face_offsets[f + 1]; ++k) out.raw(static_cast<int32_t>(mesh.face_vertices[k]));
    out.end_record();
  }
  out.flush();
}

void write_obj(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors) {
  Out out(os);
  out.text("# written by polychrome\n");
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    const Vec3& p = mesh.positions[v];
    out.text("v ");
    out.number(p.x());
    out.ch(' ');
    out.number(p.y());
    out.ch(' ');
    out.number(p.z());
    if (colors) {
      const Vec3& c = (*colors)[v];
      for (int k = 0; k < 3; ++k) {
        out.ch(' ');
        out.number6(clamp01(c[k]));
      }
    }
    out.ch('\n');
    out.end_record();
  }
  for (int f = 0; f < mesh.num_faces(); ++f) {
    out.ch('f');
    for (int k = mesh.face_offsets[f]; k < mesh.face_offsets[f + 1]; ++k) {
      out.ch(' ');
      out.integer(static_cast<long long>(mesh.face_vertices[k]) + 1);
    }
    out.ch('\n');
    out.end_record();
  }
  out.flush();
}

void write_off(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors) {
  Out out(os);
  out.text(colors ? "COFF\n" : "OFF\n");
  out.integer(mesh.num_vertices());
  out.ch(' ');
  out.integer(mesh.num_faces());
  out.text(" 0\n");
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    const Vec3& p = mesh.positions[v];
    out.number(p.x());
    out.ch(' ');
    out.number(p.y());
    out.ch(' ');
    out.number(p.z());
    if (colors) {
      const Vec3& c = (*colors)[v];
      for (int k = 0; k < 3; ++k) {
        out.ch(' ');
        out.integer(to_byte(c[k]));
      }
      out.text(" 255");
    }
    out.ch('\n');
    out.end_record();
  }
  for (int f = 0; f < mesh.num_faces(); ++f) {
    out.integer(mesh.face_size(f));
    for (int k = mesh.face_offsets[f]; k < mesh.face_offsets[f + 1]; ++k) {
      out.ch(' ');
      out.integer(mesh.face_vertices[k]);
    }
    out.ch('\n');
    out.end_record();
  }
  out.flush();
}

namespace {

using Writer = void (*)(std::ostream&, const Mesh&, const std::vector<Vec3>*);

Writer writer_for(const std::string& format) {
  if (format == "ply") return write_ply;
  if (format == "obj") return write_obj;
  if (format == "off") return write_off;
  if (format == "glb") return write_glb;
  if (format == "gltf") return write_gltf;
  return nullptr;
}

/// The colors to write: the given ones, else the mesh's own, else none. Checks their count.
const std::vector<Vec3>* pick_colors(const std::string& target, const Mesh& mesh, const std::vector<Vec3>* given) {
  const std::vector<Vec3>* c = given ? given : (mesh.colors ? &*mesh.colors : nullptr);
  if (c && c->size() != mesh.positions.size())
    throw InputError(target, "colors", std::to_string(c->size()) + " colors for " + std::to_string(mesh.positions.size()) + " vertices");
  return c;
}

/// Face ids in range: a writer must never emit a file its own reader refuses.
void check_mesh(const std::string& target, const std::string& format, const Mesh& mesh) {
  const int nv = mesh.num_vertices();
  if ((format == "glb" || format == "gltf") && (mesh.positions.empty() || mesh.triangles.empty()))
    throw InputError(target, "mesh", "glTF needs at least one vertex and one triangle");
  if (format == "glb" || format == "gltf")
    for (const Vec3& p : mesh.positions)
      if (!(p.cwiseAbs().maxCoeff() <= std::numeric_limits<float>::max()))
        throw InputError(target, "mesh", "a coordinate beyond the float range (or non-finite) cannot be stored in glTF");
  if (mesh.face_offsets.empty() && !mesh.face_vertices.empty())
    throw InputError(target, "mesh", "face vertices without face offsets");
  for (int id : mesh.face_vertices)
    if (id < 0 || id >= nv) throw InputError(target, "mesh", "face vertex " + std::to_string(id) + " out of range");
  for (const Tri& t : mesh.triangles)
    for (int id : t)
      if (id < 0 || id >= nv) throw InputError(target, "mesh", "triangle vertex " + std::to_string(id) + " out of range");
}

}  // namespace
}  // namespace io_detail

void write_mesh(const std::string& path, const Mesh& mesh, const std::vector<Vec3>* vertex_colors) {
  using namespace io_detail;
  std::string ext;
  const size_t dot = path.find_last_of('.'), slash = path.find_last_of('/');
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) ext = path.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const Writer writer = writer_for(ext);
  if (!writer) throw InputError(path, "", "unknown output format '." + ext + "' (expected .ply, .obj, .off, .glb or .gltf)");
  const std::vector<Vec3>* colors = pick_colors(path, mesh, vertex_colors);
  check_mesh(path, ext, mesh);
  atomic_write(path, [&](std::ostream& os) { writer(os, mesh, colors); });
}

std::string write_mesh_to_string(const std::string& format, const Mesh& mesh, const std::vector<Vec3>* vertex_colors) {
  using namespace io_detail;
  const Writer writer = writer_for(format);
  if (!writer) throw InputError("'" + format + "': unknown output format (expected ply, obj, off, glb or gltf)");
  const std::string target = "<" + format + " output>";
  const std::vector<Vec3>* colors = pick_colors(target, mesh, vertex_colors);
  check_mesh(target, format, mesh);
  std::ostringstream os(std::ios::binary);
  writer(os, mesh, colors);
  return std::move(os).str();
}

void write_labels(const std::string& path, const std::vector<int>& labels) {
  atomic_write(path, [&](std::ostream& os) {
    std::string buf;
    buf.reserve(labels.size() * 3);
    char b[16];
    for (int l : labels) {
      auto r = std::to_chars(b, b + sizeof b, l);
      buf.append(b, r.ptr);
      buf.push_back('\n');
    }
    os.write(buf.data(), static_cast<std::streamsize>(buf.size()));
  });
}

}  // namespace polychrome
