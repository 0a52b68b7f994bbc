// polychrome — exact closest-point queries on a triangle mesh: where a scribble point given by
// its position lies on the surface.
#pragma once

#include <limits>

#include "polychrome/mesh.h"

namespace polychrome {

/// Locates scribble points on the mesh (closest surface point queries for positions).
/// Exact (an AABB tree over the triangles, not a nearest-vertex approximation); keeps its own
/// copy of the geometry; const queries are safe from several threads at once.
class SurfaceLocator {
 public:
  explicit SurfaceLocator(const Mesh& mesh);
  ~SurfaceLocator();
  SurfaceLocator(const SurfaceLocator&) = delete;
  SurfaceLocator& operator=(const SurfaceLocator&) = delete;
  /// Closest point on the surface: returns the triangle and writes barycentric coords.
  /// Returns -1 (bary = 0) for an empty mesh or a non-finite p. `bary` may be null.
  int closest_triangle(const Vec3& p, Vec3* bary) const;

  /// The exact closest surface point (Ericson's point-triangle routine on the tree's candidates).
  struct Hit {
    int triangle = -1;               ///< -1 when the mesh has no triangle or p is not finite
    Vec3 bary = Vec3::Zero();        ///< barycentric coordinates in that triangle
    Vec3 point = Vec3::Zero();       ///< the closest surface point
    double distance = std::numeric_limits<double>::infinity();  ///< |p − point|
  };
  Hit closest(const Vec3& p) const;

  /// Triangles of input face f (Mesh::triangle_face inverted), in triangle order; 0 / -1
  /// for an id out of range.
  int num_face_triangles(int face) const;
  int face_triangle(int face, int k) const;

 private:
  struct Impl;
  Impl* impl_;
};

/// Closest point to p on triangle abc (Ericson, Real-Time Collision Detection, Sec. 5.1.5);
/// writes its barycentric coordinates. Zero-area triangles are handled (closest edge point).
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3* bary);

}  // namespace polychrome
