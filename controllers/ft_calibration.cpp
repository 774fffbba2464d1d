#include "controllers/ft_calibration.hpp"

#include <Eigen/Dense>
#include <Eigen/SVD>

#include <cmath>
#include <sstream>

namespace hil::controllers {

namespace {
using Regressor = Eigen::Matrix<double, 6, 10>;

Eigen::Matrix3d skew(const Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

// The 6x10 block of one pose (see the header for the model).
Regressor poseRegressor(const Vector3d& g_S) {
  Regressor A = Regressor::Zero();
  A.block<3, 3>(0, 0).setIdentity();
  A.block<3, 1>(0, 6) = g_S;
  A.block<3, 3>(3, 3).setIdentity();
  A.block<3, 3>(3, 7) = -skew(g_S);
  return A;
}

// Smallest singular value of the column-scaled regressor below which a pose set is refused.
// Three gravity directions 90 degrees apart give about 0.5; directions bunched within about a
// degree of each other fall below 0.01, where sensor noise would swamp the estimate.
constexpr double kMinSingularValue = 1e-2;
}  // namespace

Vector6d FtCalibration::predicted(const Vector3d& g_S) const noexcept {
  Vector6d F;
  F.head<3>() = force_bias + mass * g_S;
  F.tail<3>() = torque_bias + com_S.cross(mass * g_S);
  return F;
}

Vector6d FtCalibration::compensate(const Vector6d& F_S_measured,
                                   const Vector3d& g_S) const noexcept {
  return F_S_measured - predicted(g_S);
}

FtCalibrationResult calibrateFt(std::span<const FtCalibrationSample> samples) {
  if (samples.size() < kFtCalibrationMinPoses) {
    std::ostringstream msg;
    msg << "F/T calibration needs at least " << kFtCalibrationMinPoses
        << " static poses (the procedure uses 20), got " << samples.size();
    throw FtCalibrationError(msg.str());
  }
  const auto n = static_cast<Eigen::Index>(samples.size());
  Eigen::MatrixXd A(6 * n, 10);
  Eigen::VectorXd b(6 * n);
  double g_norm_sum = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const FtCalibrationSample& s = samples[static_cast<std::size_t>(i)];
    if (!s.g_S.allFinite() || !s.F_S.allFinite()) {
      throw FtCalibrationError("F/T calibration: pose " + std::to_string(i + 1) +
                               " has a non-finite gravity vector or reading");
    }
    A.block<6, 10>(6 * i, 0) = poseRegressor(s.g_S);
    b.segment<6>(6 * i) = s.F_S;
    g_norm_sum += s.g_S.norm();
  }
  const double g_mean = g_norm_sum / static_cast<double>(n);
  if (g_mean < 1e-6) {
    throw FtCalibrationError(
        "F/T calibration: the gravity vectors are zero; pass gravity in "
        "the sensor frame [m/s^2] for each pose");
  }

  // Judge the rank on a column-scaled copy: the bias columns are unit-less identities while
  // the mass and m*c columns carry |g|, so scaling those by 1/|g| puts all ten on one footing
  // and the smallest singular value reads as "how far from unobservable" in plain numbers.
  Eigen::MatrixXd A_scaled = A;
  A_scaled.rightCols<4>() /= g_mean;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A_scaled);
  const auto& sv = svd.singularValues();
  const double sigma_min = sv(sv.size() - 1);
  FtCalibrationResult result;
  result.condition_number = sv(0) / std::max(sigma_min, 1e-300);
  if (sigma_min < kMinSingularValue) {
    throw FtCalibrationError(
        "F/T calibration: the poses do not determine the parameters: gravity must take at least "
        "three clearly different directions in the sensor frame (with one or two, the torque "
        "bias cannot be told from the centre of mass); tilt the sensor about two different "
        "axes, e.g. point its z axis down, sideways and forward");
  }

  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  const Eigen::Matrix<double, 10, 1> theta = qr.solve(b);

  FtCalibration& c = result.calibration;
  c.force_bias = theta.segment<3>(0);
  c.torque_bias = theta.segment<3>(3);
  c.mass = theta(6);
  const Vector3d m_c = theta.segment<3>(7);
  c.com_S = std::abs(c.mass) > 1e-9 ? Vector3d(m_c / c.mass) : Vector3d::Zero();

  const Eigen::VectorXd r = A * theta - b;
  double sf = 0.0, st = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) {
      const double rf = r(6 * i + k), rt = r(6 * i + 3 + k);
      sf += rf * rf;
      st += rt * rt;
      result.max_force_residual = std::max(result.max_force_residual, std::abs(rf));
      result.max_torque_residual = std::max(result.max_torque_residual, std::abs(rt));
    }
  }
  result.rms_force_residual = std::sqrt(sf / static_cast<double>(3 * n));
  result.rms_torque_residual = std::sqrt(st / static_cast<double>(3 * n));
  return result;
}

}  // namespace hil::controllers
