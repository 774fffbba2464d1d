// Fixed-size Eigen aliases shared by the controllers. Everything a loop step touches is sized at
// compile time, so no step allocates.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace hil::controllers {

inline constexpr int kArmDof = 7;  // a Panda

using Vector3d = Eigen::Vector3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Vector7d = Eigen::Matrix<double, kArmDof, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix7d = Eigen::Matrix<double, kArmDof, kArmDof>;
/// 6x7 Jacobian; rows 0-2 translational velocity [m/s], rows 3-5 angular velocity [rad/s]
/// (libfranka's and KDL's order).
using Jacobian = Eigen::Matrix<double, 6, kArmDof>;
using Isometry3d = Eigen::Isometry3d;

}  // namespace hil::controllers
