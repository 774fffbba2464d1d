// `hil calibrate-ft` against the simulated arm and sensor: a world holding one arm with a wrist
// sensor, the calibration routine on the bench's clock, and the least-squares estimate.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "controllers/ft_calibration.hpp"

namespace hil::calibration {

struct SimCalibrationOptions {
  std::string urdf_path;  ///< an arm with `*ft_sensor_frame` (panda_ft_hand.urdf)
  std::string arm_base_link{"panda_link0"};
  std::array<double, 6> sensor_bias{};  ///< the simulated sensor's bias [N, Nm]
  std::uint64_t seed{1};
  double timeout_s{300.0};  ///< simulated time before giving up [s]
};

struct SimCalibrationRun {
  controllers::FtCalibrationResult result;
  int poses{0};
  double simulated_s{0.0};  ///< how long the procedure took in simulated time [s]
};

/// @throws std::runtime_error (world, model or calibration problems, or the timeout) with a
///         message that says which.
[[nodiscard]] SimCalibrationRun calibrateSimulatedSensor(const SimCalibrationOptions& options);

}  // namespace hil::calibration
