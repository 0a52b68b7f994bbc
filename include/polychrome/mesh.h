// polychrome — the mesh every stage reads.
//
// A Mesh keeps the input's vertices and faces in input order (outputs never
// reorder them) and a triangulation of the faces for the algorithms.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace polychrome {

using Vec3 = Eigen::Vector3d;
using Tri = std::array<int, 3>;

struct Mesh {
  std::vector<Vec3> positions;      ///< #V vertex positions, input order
  std::vector<Tri> triangles;       ///< #T triangles (CCW), faces fan-triangulated in input order
  std::vector<int> triangle_face;   ///< #T: the input face each triangle comes from
  std::vector<int> face_offsets;    ///< #F+1: face f is face_vertices[face_offsets[f] .. face_offsets[f+1])
  std::vector<int> face_vertices;   ///< the input faces' vertex indices (polygons as given)
  std::optional<std::vector<Vec3>> colors;  ///< #V input vertex colors in [0,1], when the file has them

  int num_vertices() const { return static_cast<int>(positions.size()); }
  int num_triangles() const { return static_cast<int>(triangles.size()); }
  int num_faces() const { return face_offsets.empty() ? 0 : static_cast<int>(face_offsets.size()) - 1; }
  int face_size(int f) const { return face_offsets[f + 1] - face_offsets[f]; }

  /// Appends one input face (a polygon of >= 3 vertex ids) and its fan triangles.
  void add_face(const int* ids, int n);
  void add_face(std::initializer_list<int> ids);

  /// Builds a triangle mesh directly (one input face per triangle).
  static Mesh from_triangles(std::vector<Vec3> positions, std::vector<Tri> triangles);
};

/// Axis-aligned bounding box diagonal length (0 for an empty mesh).
double bounding_box_diagonal(const Mesh& mesh);

}  // namespace polychrome
