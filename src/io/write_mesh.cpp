// polychrome — write_mesh: PLY (binary little endian), OBJ and OFF / COFF, and the dispatch by
// extension (glTF lives in write_gltf.cpp). Input faces are written as given; without colors
// the plain format (no color properties) is written.
#include "polychrome/io/write_mesh.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cstdio>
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

/// The color of face f's region.
static Vec3 region_color(const FaceRegions& r, int f) {
  const int l = r.face_labels[f];
  return l >= 0 ? r.label_colors[l] : r.unlabeled_color;
}

void write_ply(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors, const WriteExtras& extras) {
  const FaceRegions* regions = extras.regions;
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
  out.text(largest <= 255 ? "\nproperty list uchar int vertex_indices\n" : "\nproperty list int int vertex_indices\n");
  if (regions) out.text("property uchar red\nproperty uchar green\nproperty uchar blue\n");
  out.text("end_header\n");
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
    if (regions) {
      const Vec3 c = region_color(*regions, f);
      for (int k = 0; k < 3; ++k) out.raw(to_byte(c[k]));
    }
    out.end_record();
  }
  out.flush();
}

void write_mtl(std::ostream& os, const FaceRegions& regions) {
  Out out(os);
  out.text("# written by polychrome: one material per region\n");
  const auto material = [&](const std::string& name, const Vec3& c) {
    out.text("newmtl ");
    out.text(name);
    out.text("\nKd");
    for (int k = 0; k < 3; ++k) {
      out.ch(' ');
      out.number6(clamp01(c[k]));
    }
    out.text("\nKa 0 0 0\nKs 0 0 0\nd 1\nillum 1\n\n");
  };
  for (size_t k = 0; k < regions.label_colors.size(); ++k) material("region_" + std::to_string(k), regions.label_colors[k]);
  material("region_none", regions.unlabeled_color);
  out.flush();
}

void write_obj(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors, const WriteExtras& extras) {
  Out out(os);
  out.text("# written by polychrome\n");
  if (extras.regions && !extras.mtl_name.empty()) {
    out.text("mtllib ");
    out.text(extras.mtl_name);
    out.ch('\n');
  }
  int current = -2;  // the region of the last `usemtl`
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
    if (extras.regions && extras.regions->face_labels[f] != current) {
      current = extras.regions->face_labels[f];
      out.text(current >= 0 ? "usemtl region_" + std::to_string(current) + "\n" : std::string("usemtl region_none\n"));
    }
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

void write_off(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors, const WriteExtras&) {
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

using Writer = void (*)(std::ostream&, const Mesh&, const std::vector<Vec3>*, const WriteExtras&);

Writer writer_for(const std::string& format) {
  if (format == "ply") return write_ply;
  if (format == "obj") return write_obj;
  if (format == "off") return write_off;
  if (format == "glb") return write_glb;
  if (format == "gltf") return write_gltf;
  return nullptr;
}

std::string extension_of(const std::string& path) {
  std::string ext;
  const size_t dot = path.find_last_of('.'), slash = path.find_last_of('/');
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) ext = path.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

void check_regions(const std::string& target, const Mesh& mesh, const FaceRegions& r) {
  if (r.face_labels.size() != static_cast<size_t>(mesh.num_faces()))
    throw InputError(target, "regions", std::to_string(r.face_labels.size()) + " face labels for " +
                                            std::to_string(mesh.num_faces()) + " faces");
  for (int l : r.face_labels)
    if (l < -1 || l >= static_cast<int>(r.label_colors.size()))
      throw InputError(target, "regions", "face label " + std::to_string(l) + " has no color (" +
                                              std::to_string(r.label_colors.size()) + " labels)");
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
  const std::string ext = extension_of(path);
  const Writer writer = writer_for(ext);
  if (!writer) throw InputError(path, "", "unknown output format '." + ext + "' (expected .ply, .obj, .off, .glb or .gltf)");
  const std::vector<Vec3>* colors = pick_colors(path, mesh, vertex_colors);
  check_mesh(path, ext, mesh);
  atomic_write(path, [&](std::ostream& os) { writer(os, mesh, colors, WriteExtras{}); });
}

void write_mesh_regions(const std::string& path, const Mesh& mesh, const std::vector<Vec3>* vertex_colors,
                        const FaceRegions& regions, const RegionWriteOptions& options) {
  using namespace io_detail;
  const std::string ext = extension_of(path);
  const Writer writer = ext == "3mf" ? write_3mf : writer_for(ext);
  if (!writer)
    throw InputError(path, "", "unknown output format '." + ext + "' (expected .ply, .obj, .off, .glb, .gltf or .3mf)");
  const std::vector<Vec3>* colors = pick_colors(path, mesh, vertex_colors);
  check_mesh(path, ext == "3mf" ? "glb" : ext, mesh);  // 3MF: like glTF, triangles with float-range coordinates
  check_regions(path, mesh, regions);
  WriteExtras extras;
  extras.regions = &regions;
  extras.scale_to_mm = options.scale_to_mm;
  if (ext != "obj") {
    atomic_write(path, [&](std::ostream& os) { writer(os, mesh, colors, extras); });
    return;
  }
  // OBJ: NAME.mtl beside NAME.obj, referenced by its file name; the .mtl goes first and is
  // removed again when the .obj cannot be written.
  const size_t slash = path.find_last_of('/');
  const std::string stem = path.substr(0, path.size() - ext.size() - 1);
  const std::string mtl_path = stem + ".mtl";
  extras.mtl_name = mtl_path.substr(slash == std::string::npos ? 0 : slash + 1);
  atomic_write(mtl_path, [&](std::ostream& os) { write_mtl(os, regions); });
  try {
    atomic_write(path, [&](std::ostream& os) { writer(os, mesh, colors, extras); });
  } catch (...) {
    std::remove(mtl_path.c_str());
    throw;
  }
}

std::string write_mesh_regions_to_string(const std::string& format, const Mesh& mesh,
                                         const std::vector<Vec3>* vertex_colors, const FaceRegions& regions,
                                         const RegionWriteOptions& options) {
  using namespace io_detail;
  const Writer writer = format == "3mf" ? write_3mf : writer_for(format);
  if (!writer) throw InputError("'" + format + "': unknown output format (expected ply, obj, off, glb, gltf or 3mf)");
  const std::string target = "<" + format + " output>";
  const std::vector<Vec3>* colors = pick_colors(target, mesh, vertex_colors);
  check_mesh(target, format == "3mf" ? "glb" : format, mesh);
  check_regions(target, mesh, regions);
  WriteExtras extras;
  extras.regions = &regions;
  extras.scale_to_mm = options.scale_to_mm;
  std::ostringstream os(std::ios::binary);
  writer(os, mesh, colors, extras);
  return std::move(os).str();
}

std::string write_mesh_to_string(const std::string& format, const Mesh& mesh, const std::vector<Vec3>* vertex_colors) {
  using namespace io_detail;
  const Writer writer = writer_for(format);
  if (!writer) throw InputError("'" + format + "': unknown output format (expected ply, obj, off, glb or gltf)");
  const std::string target = "<" + format + " output>";
  const std::vector<Vec3>* colors = pick_colors(target, mesh, vertex_colors);
  check_mesh(target, format, mesh);
  std::ostringstream os(std::ios::binary);
  writer(os, mesh, colors, WriteExtras{});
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
