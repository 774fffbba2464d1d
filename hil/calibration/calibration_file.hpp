// F/T calibration files (fixtures/calibration/*.yaml): what `hil calibrate-ft` writes and what a
// station loads into its controllers. YAML, every quantity with its unit:
//
//   # written by hil calibrate-ft
//   sensor: operator/right/ft        # which sensor (free text for people)
//   force_bias: [Fx, Fy, Fz]          # N, sensor frame
//   torque_bias: [Tx, Ty, Tz]         # Nm, sensor frame
//   mass: 0.647                       # kg mounted after the sensor
//   com: [x, y, z]                    # m, sensor frame
//   poses: 20                         # how many static poses went in
//   residuals: {rms_force: 0.01, rms_torque: 0.0005, max_force: 0.03, max_torque: 0.001}
//
// Reading rejects unknown keys and wrong types with file:line:column.
#pragma once

#include <stdexcept>
#include <string>

#include "controllers/ft_calibration.hpp"

namespace hil::calibration {

class CalibrationFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CalibrationFile {
  std::string sensor;
  controllers::FtCalibrationResult result;
  int poses{0};
  /// `measured_on: simulation`: the file describes a simulated sensor (hil calibrate-ft on the
  /// simulated arm, or a fixture written by hand). A real sensor has its own bias, so `hil run`
  /// refuses such a file for a real one (engine::checkRunnable). A file without the key, or with
  /// `measured_on: device`, was measured on a device.
  bool simulated{false};
};

/// @throws CalibrationFileError if the file cannot be written.
void writeCalibrationFile(const std::string& path, const CalibrationFile& file);
/// YAML text of a calibration file.
[[nodiscard]] std::string calibrationFileText(const CalibrationFile& file);
/// @throws CalibrationFileError "<file>:<line>:<column>: <what>".
[[nodiscard]] CalibrationFile readCalibrationFile(const std::string& path);
[[nodiscard]] CalibrationFile parseCalibrationFile(const std::string& text,
                                                   const std::string& source_name);

}  // namespace hil::calibration
