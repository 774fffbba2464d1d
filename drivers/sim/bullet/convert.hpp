// Eigen <-> Bullet: vectors, rotations, rigid transforms (all double: bullet-float64). Private to
// hil::sim.
#pragma once

#include <LinearMath/btTransform.h>
#include <Eigen/Geometry>

static_assert(sizeof(btScalar) == 8, "hil::sim needs Bullet in double precision (bullet-float64)");

namespace hil::sim::bullet {

inline btVector3 toBt(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
inline Eigen::Vector3d toEigen(const btVector3& v) { return {v.x(), v.y(), v.z()}; }
inline btMatrix3x3 toBt(const Eigen::Matrix3d& R) {
  return {R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)};
}
inline Eigen::Matrix3d toEigen(const btMatrix3x3& R) {
  Eigen::Matrix3d M;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) M(r, c) = R[r][c];
  }
  return M;
}
inline btTransform toBt(const Eigen::Isometry3d& X) {
  return btTransform(toBt(Eigen::Matrix3d(X.linear())), toBt(Eigen::Vector3d(X.translation())));
}
inline Eigen::Isometry3d toEigen(const btTransform& X) {
  Eigen::Isometry3d Y = Eigen::Isometry3d::Identity();
  Y.linear() = toEigen(X.getBasis());
  Y.translation() = toEigen(X.getOrigin());
  return Y;
}
inline btQuaternion toBtQuaternion(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return {q.x(), q.y(), q.z(), q.w()};
}

}  // namespace hil::sim::bullet
