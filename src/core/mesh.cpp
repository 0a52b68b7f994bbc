#include "polychrome/mesh.h"

#include <algorithm>
#include <limits>

namespace polychrome {

void Mesh::add_face(const int* ids, int n) {
  if (face_offsets.empty()) face_offsets.push_back(0);
  const int f = num_faces();
  face_vertices.insert(face_vertices.end(), ids, ids + n);
  face_offsets.push_back(static_cast<int>(face_vertices.size()));
  // Fan triangulation keeps every triangle traceable to its input face.
  for (int k = 1; k + 1 < n; ++k) {
    triangles.push_back({ids[0], ids[k], ids[k + 1]});
    triangle_face.push_back(f);
  }
}

void Mesh::add_face(std::initializer_list<int> ids) { add_face(ids.begin(), static_cast<int>(ids.size())); }

Mesh Mesh::from_triangles(std::vector<Vec3> p, std::vector<Tri> t) {
  Mesh m;
  m.positions = std::move(p);
  m.face_offsets.reserve(t.size() + 1);
  m.face_vertices.reserve(3 * t.size());
  m.triangles.reserve(t.size());
  m.triangle_face.reserve(t.size());
  for (const Tri& tri : t) m.add_face(tri.data(), 3);
  if (m.face_offsets.empty()) m.face_offsets.push_back(0);
  return m;
}

double bounding_box_diagonal(const Mesh& mesh) {
  if (mesh.positions.empty()) return 0.0;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Vec3& p : mesh.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return (hi - lo).norm();
}

}  // namespace polychrome
