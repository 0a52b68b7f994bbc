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

/// The change-of-frame coefficients (u1, v1, u2, v2) of trimesh2 proj_curv / proj_dcurv: the
/// new frame rotated into the old frame's plane, expressed in the old frame.
inline std::array<double, 4> frame_change(const Vec3& old_u, const Vec3& old_v, const Vec3& new_u, const Vec3& new_v) {
  Vec3 ru, rv;
  rotate_frame(new_u, new_v, old_u.cross(old_v), ru, rv);
  return {ru.dot(old_u), ru.dot(old_v), rv.dot(old_u), rv.dot(old_v)};
}

/// A curvature tensor (ku, kuv, kv) re-expressed with frame_change() coefficients r.
template <class R>
inline void change_curvature(const R& r, double ku, double kuv, double kv, double& nku, double& nkuv, double& nkv) {
  const double u1 = r[0], v1 = r[1], u2 = r[2], v2 = r[3];
  nku = ku * u1 * u1 + kuv * (2.0 * u1 * v1) + kv * v1 * v1;
  nkuv = ku * u1 * u2 + kuv * (u1 * v2 + u2 * v1) + kv * v1 * v2;
  nkv = ku * u2 * u2 + kuv * (2.0 * u2 * v2) + kv * v2 * v2;
}

/// A derivative tensor (C111, C112, C122, C222) re-expressed with frame_change() coefficients r
/// (third-order change of basis).
template <class R>
inline std::array<double, 4> change_dcurv(const R& r, const std::array<double, 4>& d) {
  const double u1 = r[0], v1 = r[1], u2 = r[2], v2 = r[3];
  return {d[0] * u1 * u1 * u1 + d[1] * 3.0 * u1 * u1 * v1 + d[2] * 3.0 * u1 * v1 * v1 + d[3] * v1 * v1 * v1,
          d[0] * u1 * u1 * u2 + d[1] * (u1 * u1 * v2 + 2.0 * u2 * u1 * v1) +
              d[2] * (u2 * v1 * v1 + 2.0 * u1 * v1 * v2) + d[3] * v1 * v1 * v2,
          d[0] * u1 * u2 * u2 + d[1] * (u2 * u2 * v1 + 2.0 * u1 * u2 * v2) +
              d[2] * (u1 * v2 * v2 + 2.0 * u2 * v2 * v1) + d[3] * v1 * v2 * v2,
          d[0] * u2 * u2 * u2 + d[1] * 3.0 * u2 * u2 * v2 + d[2] * 3.0 * u2 * v2 * v2 + d[3] * v2 * v2 * v2};
}

/// trimesh2 proj_curv: the tensor (ku, kuv, kv) in frame (old_u, old_v) re-expressed in
/// (new_u, new_v) after rotating the new frame into the old one's plane.
inline void project_curvature(const Vec3& old_u, const Vec3& old_v, double ku, double kuv, double kv,
                              const Vec3& new_u, const Vec3& new_v, double& nku, double& nkuv, double& nkv) {
  change_curvature(frame_change(old_u, old_v, new_u, new_v), ku, kuv, kv, nku, nkuv, nkv);
}

/// trimesh2 proj_dcurv: third-order change of basis of (C111, C112, C122, C222).
inline std::array<double, 4> project_dcurv(const Vec3& old_u, const Vec3& old_v, const std::array<double, 4>& d,
                                           const Vec3& new_u, const Vec3& new_v) {
  return change_dcurv(frame_change(old_u, old_v, new_u, new_v), d);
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
