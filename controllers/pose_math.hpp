// Pose helpers shared by the arm controllers: conversions from libfranka's column-major arrays,
// the 6D pose error of the impedance law, and linear/slerp interpolation for the init fade.
// All real-time (noexcept, fixed-size).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Cholesky>

#include "controllers/types.hpp"

namespace hil::controllers {

/// libfranka's column-major 4x4 (O_T_EE) to an isometry.
[[nodiscard]] inline Isometry3d toIsometry(const std::array<double, 16>& T) noexcept {
  Isometry3d X;
  X.matrix() = Eigen::Map<const Eigen::Matrix4d>(T.data());
  return X;
}

/// An isometry to libfranka's column-major 4x4.
[[nodiscard]] inline std::array<double, 16> toColumnMajor(const Isometry3d& X) noexcept {
  std::array<double, 16> T{};
  Eigen::Map<Eigen::Matrix4d>(T.data()) = X.matrix();
  return T;
}

[[nodiscard]] inline Vector7d toVector(const std::array<double, 7>& a) noexcept {
  return Eigen::Map<const Vector7d>(a.data());
}

[[nodiscard]] inline std::array<double, 7> toArray(const Vector7d& v) noexcept {
  std::array<double, 7> a{};
  Eigen::Map<Vector7d>(a.data()) = v;
  return a;
}

/// Rotation vector (axis * angle) of R, angle in [0, pi].
[[nodiscard]] inline Vector3d rotationVector(const Eigen::Matrix3d& R) noexcept {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

/// Pose error Delta p of the Cartesian impedance law (paper, avatar arm control, eq. tau_cmd),
/// expressed in O: translation p - p_goal [m] and the rotation vector of R R_goal^T [rad], so
/// that -S Delta p pulls X toward X_goal.
[[nodiscard]] inline Vector6d poseError(const Isometry3d& X_OH,
                                        const Isometry3d& X_OH_goal) noexcept {
  Vector6d e;
  e.head<3>() = X_OH.translation() - X_OH_goal.translation();
  e.tail<3>() = rotationVector(X_OH.linear() * X_OH_goal.linear().transpose());
  return e;
}

/// Linear in translation, slerp in rotation; s in [0, 1] (clamped).
[[nodiscard]] inline Isometry3d interpolate(const Isometry3d& X_a, const Isometry3d& X_b,
                                            double s) noexcept {
  s = std::clamp(s, 0.0, 1.0);
  const Eigen::Quaterniond qa(X_a.linear()), qb(X_b.linear());
  Isometry3d X = Isometry3d::Identity();
  X.linear() = qa.slerp(s, qb).normalized().toRotationMatrix();
  X.translation() = (1.0 - s) * X_a.translation() + s * X_b.translation();
  return X;
}

/// libfranka's limitRate for torques: bounds the change against the last commanded value to
/// max_rate * dt per joint (libfranka uses kMaxTorqueRate = 1000 Nm/s minus an epsilon, so the
/// robot's backward-Euler check never sees exactly 1000).
[[nodiscard]] inline Vector7d limitTorqueRate(const Vector7d& tau_d, const Vector7d& tau_last,
                                              double dt, double max_rate = 1000.0 - 1e-3) noexcept {
  const double step = max_rate * dt;
  return tau_last + (tau_d - tau_last).cwiseMax(-step).cwiseMin(step);
}

/// x = (J J^T + lambda^2 I)^-1 b for a 6x7 J: the damped least-squares normal equations that
/// ArmModel::ikStep and projectToNullspace solve. With lambda > 0 the matrix is positive
/// definite: its 6x6 Cholesky factor L written out, then L y = b and L^T x = y (Eigen's pivoted
/// LDLT took ~3.6k instructions per call, a tenth of a bimanual cycle's controller time).
/// lambda = 0 may be singular: Eigen's pivoted LDLT.
[[nodiscard]] inline Vector6d solveDampedNormal(const Jacobian& J, double lambda,
                                                const Vector6d& b) noexcept {
  if (lambda == 0.0) {
    Matrix6d A;
    A.noalias() = J * J.transpose();
    return A.ldlt().solve(b);
  }
  std::array<std::array<double, 6>, 6> L{};
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c <= r; ++c) {
      double a = J.row(r).dot(J.row(c));
      if (r == c) a += lambda * lambda;
      const auto ru = static_cast<std::size_t>(r), cu = static_cast<std::size_t>(c);
      for (std::size_t t = 0; t < cu; ++t) a -= L[ru][t] * L[cu][t];
      L[ru][cu] = r == c ? std::sqrt(a) : a / L[cu][cu];
    }
  }
  Vector6d x;
  for (std::size_t r = 0; r < 6; ++r) {  // L y = b
    double y = b(static_cast<Eigen::Index>(r));
    for (std::size_t t = 0; t < r; ++t) y -= L[r][t] * x(static_cast<Eigen::Index>(t));
    x(static_cast<Eigen::Index>(r)) = y / L[r][r];
  }
  for (std::size_t r = 6; r-- > 0;) {  // L^T x = y
    double y = x(static_cast<Eigen::Index>(r));
    for (std::size_t t = r + 1; t < 6; ++t) y -= L[t][r] * x(static_cast<Eigen::Index>(t));
    x(static_cast<Eigen::Index>(r)) = y / L[r][r];
  }
  return x;
}

/// Torque tau_0 projected into the null space of J: (I - J^T (J^T)^+) tau_0 with the damped
/// (J^T)^+ = (J J^T + lambda^2 I)^-1 J, so the hand feels (almost) none of it. Used for the
/// elbow pulls tau_no and tau_na.
[[nodiscard]] inline Vector7d projectToNullspace(const Jacobian& J, const Vector7d& tau_0,
                                                 double lambda) noexcept {
  return tau_0 - J.transpose() * solveDampedNormal(J, lambda, J * tau_0);
}

}  // namespace hil::controllers
