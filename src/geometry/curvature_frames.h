// polychrome — private: frame and tensor transport helpers of trimesh2 TriMesh_curvature.cc,
// shared by curvature.cpp and diffusion.cpp.
#pragma once

#include <array>
#include <cmath>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "polychrome/mesh.h"

namespace polychrome::detail {

/// trimesh2 rot_coord_sys: rotates (u, v) rigidly about (u×v)×n so that u×v becomes n.
inline void rotate_frame(const Vec3& old_u, const Vec3& old_v, const Vec3& new_norm, Vec3& new_u, Vec3& new_v) {
  new_u = old_u;
  new_v = old_v;
  const Vec3 old_norm = old_u.cross(old_v);
  const double ndot = old_norm.dot(new_norm);
  if (ndot <= -1.0 + 1e-12) {
    new_u = -new_u;
    new_v = -new_v;
    return;
  }
  const Vec3 perp_old = new_norm - ndot * old_norm;
  const Vec3 dperp = (old_norm + new_norm) / (1.0 + ndot);
  new_u -= dperp * new_u.dot(perp_old);
  new_v -= dperp * new_v.dot(perp_old);
}

/// trimesh2 proj_curv: the tensor (ku, kuv, kv) in frame (old_u, old_v) re-expressed in
/// (new_u, new_v) after rotating the new frame into the old one's plane.
inline void project_curvature(const Vec3& old_u, const Vec3& old_v, double ku, double kuv, double kv, const Vec3& new_u,
                       const Vec3& new_v, double& nku, double& nkuv, double& nkv) {
  Vec3 ru, rv;
  rotate_frame(new_u, new_v, old_u.cross(old_v), ru, rv);
  const double u1 = ru.dot(old_u), v1 = ru.dot(old_v), u2 = rv.dot(old_u), v2 = rv.dot(old_v);
  nku = ku * u1 * u1 + kuv * (2.0 * u1 * v1) + kv * v1 * v1;
  nkuv = ku * u1 * u2 + kuv * (u1 * v2 + u2 * v1) + kv * v1 * v2;
  nkv = ku * u2 * u2 + kuv * (2.0 * u2 * v2) + kv * v2 * v2;
}

/// trimesh2 proj_dcurv: third-order change of basis of (C111, C112, C122, C222).
inline std::array<double, 4> project_dcurv(const Vec3& old_u, const Vec3& old_v, const std::array<double, 4>& d,
                                    const Vec3& new_u, const Vec3& new_v) {
  Vec3 ru, rv;
  rotate_frame(new_u, new_v, old_u.cross(old_v), ru, rv);
  const double u1 = ru.dot(old_u), v1 = ru.dot(old_v), u2 = rv.dot(old_u), v2 = rv.dot(old_v);
  return {d[0] * u1 * u1 * u1 + d[1] * 3.0 * u1 * u1 * v1 + d[2] * 3.0 * u1 * v1 * v1 + d[3] * v1 * v1 * v1,
          d[0] * u1 * u1 * u2 + d[1] * (u1 * u1 * v2 + 2.0 * u2 * u1 * v1) +
              d[2] * (u2 * v1 * v1 + 2.0 * u1 * v1 * v2) + d[3] * v1 * v1 * v2,
          d[0] * u1 * u2 * u2 + d[1] * (u2 * u2 * v1 + 2.0 * u1 * u2 * v2) +
              d[2] * (u1 * v2 * v2 + 2.0 * u2 * v2 * v1) + d[3] * v1 * v2 * v2,
          d[0] * u2 * u2 * u2 + d[1] * 3.0 * u2 * u2 * v2 + d[2] * 3.0 * u2 * v2 * v2 + d[3] * v2 * v2 * v2};
}

/// Solves the SPD normal equations; false when (numerically) singular.
template <int N>
bool solve_spd(const Eigen::Matrix<double, N, N>& A, const Eigen::Matrix<double, N, 1>& rhs,
               Eigen::Matrix<double, N, 1>& x) {
  Eigen::LDLT<Eigen::Matrix<double, N, N>> ldlt(A);
  if (ldlt.info() != Eigen::Success) return false;
  const auto& D = ldlt.vectorD();
  const double dmax = D.cwiseAbs().maxCoeff();
  if (!(dmax > 0) || !(D.minCoeff() > 1e-12 * dmax)) return false;
  x = ldlt.solve(rhs);
  return x.allFinite();
}

/// Jacobi rotation diagonalizing (ku, kuv, kv) in frame (u, v); trimesh2 diagonalize_curv
/// (the frame already lies in the normal's plane, so no rotation is needed first).
inline void diagonalize(const Vec3& u, const Vec3& v, double ku, double kuv, double kv, const Vec3& n, Vec3& d1, Vec3& d2,
                 double& k1, double& k2) {
  double c = 1, s = 0, tt = 0;
  if (kuv != 0.0) {
    const double h = 0.5 * (kv - ku) / kuv;
    tt = (h < 0.0) ? 1.0 / (h - std::sqrt(1.0 + h * h)) : 1.0 / (h + std::sqrt(1.0 + h * h));
    c = 1.0 / std::sqrt(1.0 + tt * tt);
    s = tt * c;
  }
  k1 = ku - tt * kuv;
  k2 = kv + tt * kuv;
  if (std::fabs(k1) >= std::fabs(k2)) {
    d1 = c * u - s * v;
  } else {
    std::swap(k1, k2);
    d1 = s * u + c * v;
  }
  d2 = n.cross(d1);
}

}  // namespace polychrome::detail
