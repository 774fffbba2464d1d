// Force/torque sensor calibration (paper, "Force-Torque Sensor Calibration"): from static poses,
// each the gravity vector in the sensor frame and the mean of the sensor's samples there,
// estimate the force bias, the torque bias, and the mass and centre of mass of everything
// mounted after the sensor, by linear least squares.
//
// Model, in the sensor frame S, for a static pose with gravity g_S [m/s^2]:
//   F_S = F_bias + m g_S
//   T_S = T_bias + c_S x (m g_S) = T_bias - [g_S]x (m c_S)
// which is linear in theta = [F_bias (3), T_bias (3), m (1), m c_S (3)]:
//   [ I3  0   g_S   0       ] theta = [F_S]
//   [ 0   I3  0    -[g_S]x  ]         [T_S]
// Stacking the poses gives A theta = b, solved with a rank-revealing QR. The torque rows of two
// poses differ by [g_1 - g_2]x m c_S, which is blind to m c_S along g_1 - g_2: gravity must
// take at least three distinct directions (three distinct points on the |g| sphere are never
// collinear, so their differences span a plane and fix m c_S). calibrateFt() refuses a set
// with fewer, or with directions so close that the problem is ill-conditioned.
//
// Not real-time (runs once, off the loop); the compensation it produces is.
#pragma once

#include <array>
#include <span>
#include <stdexcept>
#include <string>

#include "controllers/types.hpp"

namespace hil::controllers {

/// One static pose of the calibration.
struct FtCalibrationSample {
  Vector3d g_S;  ///< gravity in the sensor frame [m/s^2] (about 9.81 long, pointing down)
  Vector6d F_S;  ///< mean of the sensor's readings in that pose [N, N, N, Nm, Nm, Nm]
};

/// What the calibration estimates.
struct FtCalibration {
  Vector3d force_bias{Vector3d::Zero()};   ///< [N]
  Vector3d torque_bias{Vector3d::Zero()};  ///< [Nm]
  double mass{0.0};                        ///< mounted after the sensor [kg]
  Vector3d com_S{Vector3d::Zero()};        ///< centre of mass in S [m]

  /// Wrench that bias and the mounted weight produce in a pose with gravity g_S.
  [[nodiscard]] Vector6d predicted(const Vector3d& g_S) const noexcept;
  /// Real-time. Measured wrench minus bias and mounted weight: what the environment (or the
  /// operator's hand) applies, in S.
  [[nodiscard]] Vector6d compensate(const Vector6d& F_S_measured,
                                    const Vector3d& g_S) const noexcept;
};

struct FtCalibrationResult {
  FtCalibration calibration;
  double rms_force_residual{0.0};   ///< [N] over all poses and axes
  double rms_torque_residual{0.0};  ///< [Nm]
  double max_force_residual{0.0};   ///< [N]
  double max_torque_residual{0.0};  ///< [Nm]
  double condition_number{0.0};     ///< of the stacked regressor
};

/// A pose set that cannot determine the parameters; what() says why and what to do.
class FtCalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Minimum number of poses accepted (the paper uses 20).
inline constexpr std::size_t kFtCalibrationMinPoses = 3;

/// @throws FtCalibrationError for fewer than kFtCalibrationMinPoses poses, non-finite values,
///         or gravity directions that leave the parameters undetermined.
[[nodiscard]] FtCalibrationResult calibrateFt(std::span<const FtCalibrationSample> samples);

}  // namespace hil::controllers
