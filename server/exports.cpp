// polychrome server — region exports (see exports.h).
#include "exports.h"

#include <algorithm>
#include <cstring>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "polychrome/error.h"
#include "polychrome/io/write_mesh.h"
#include "polychrome/regions/crisp_borders.h"

namespace polychrome::server {
namespace {

template <typename T>
void put(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));  // little-endian hosts, as Session::geometry_binary
  out.append(b, sizeof(T));
}

}  // namespace

std::string export_regions(const Session& s, const std::string& format, bool crisp, double scale_to_mm) {
  const Session::RegionsInput in = s.regions_input();
  FaceRegions regions;
  regions.label_colors = in.label_rgb;
  RegionWriteOptions options;
  options.scale_to_mm = scale_to_mm;
  if (!crisp) {
    regions.face_labels = in.face_labels;
    if (regions.face_labels.empty()) regions.face_labels.assign(s.mesh().num_faces(), -1);
    return write_mesh_regions_to_string(format, s.mesh(), &in.colors, regions, options);
  }
  const CrispMesh c = crisp_borders(s.mesh(), in.probabilities);
  const std::vector<Vec3> colors = crisp_vertex_colors(c, in.label_rgb, in.colors);
  regions.face_labels = c.triangle_labels;
  return write_mesh_regions_to_string(format, c.mesh, &colors, regions, options);
}

std::string crisp_geometry_binary(const Session& s, long* version) {
  const Session::RegionsInput in = s.regions_input();
  const CrispMesh c = crisp_borders(s.mesh(), in.probabilities);
  if (version) *version = in.version;
  const uint32_t V = static_cast<uint32_t>(c.mesh.num_vertices()), T = static_cast<uint32_t>(c.mesh.num_triangles());
  const uint32_t K = static_cast<uint32_t>(in.label_rgb.size());
  std::string out;
  out.reserve(24 + 12 * size_t(V) + 20 * size_t(T) + 3 * K + 4);
  for (uint32_t h : {0x4D4F4547u, 2u, V, T, K, 0u}) put(out, h);
  for (const Vec3& x : c.mesh.positions)
    for (int k = 0; k < 3; ++k) put(out, static_cast<float>(x[k]));
  for (const Tri& t : c.mesh.triangles)
    for (int k = 0; k < 3; ++k) put(out, static_cast<uint32_t>(t[k]));
  for (int src : c.source_triangle) put(out, static_cast<uint32_t>(s.mesh().triangle_face[src]));
  for (int l : c.triangle_labels) put(out, static_cast<int32_t>(l));
  for (const Vec3& rgb : in.label_rgb)
    for (int k = 0; k < 3; ++k) out.push_back(static_cast<char>(std::clamp(static_cast<int>(rgb[k] * 255.0 + 0.5), 0, 255)));
  while (out.size() % 4) out.push_back('\0');
  return out;
}

void add_export_routes(httplib::Server& http, Session& s) {
  http.Get("/api/crisp-geometry", [&s](const httplib::Request&, httplib::Response& res) {
    try {
      long version = 0;
      const std::string bin = crisp_geometry_binary(s, &version);
      res.set_header("X-Polychrome-Version", std::to_string(version));
      res.set_content(bin.data(), bin.size(), "application/octet-stream");
    } catch (const NotReadyError& e) {
      res.status = 503;
      res.set_content(nlohmann::json{{"error", e.what()}}.dump(), "application/json");
    } catch (const std::exception& e) {
      res.status = dynamic_cast<const InputError*>(&e) ? 400 : 500;
      res.set_content(nlohmann::json{{"error", e.what()}}.dump(), "application/json");
    }
  });
}

}  // namespace polychrome::server
