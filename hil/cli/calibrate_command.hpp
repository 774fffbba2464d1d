// `hil calibrate-ft` (SCENARIOS.md "The command"): the F/T calibration on the simulated arm and
// sensor, or on a real arm and the real sensor on its wrist, writing the calibration file that a
// scenario's `calibration:` key reads. Kept out of main.cpp so that tests can call it.
//
// Real devices: both URIs name devices (`--arm fci://...`, `--ft hexe://...`); a real sensor
// needs the real arm it is mounted on (a simulated arm cannot turn a real sensor), and a real
// arm a real sensor. The arm's model (`--urdf`, `--base`) must be the mounted arm's, with its
// sensor frame `*ft_sensor_frame`: the routine reads gravity in the sensor frame from it, with
// the base upright (FCI's default gravity; a base mounted otherwise needs a URDF whose root
// carries that mount). A self-clocked arm runs the procedure inside its own loop's callback
// (calibration_runner.hpp); a bench-clocked one is paced at 1 kHz on the wall clock.
#pragma once

#include <array>
#include <cstdint>
#include <iosfwd>
#include <string>

#include "hil/calibration/ft_calibration_routine.hpp"

namespace hil::cli {

struct CalibrateFtOptions {
  std::string urdf_path{"fixtures/urdf/panda_ft_hand.urdf"};
  std::string arm_base_link{"panda_link0"};
  std::string arm{"sim"};   ///< "sim" or an arm's URI
  std::string ft{"sim"};    ///< "sim" or an F/T sensor's URI
  std::string sensor_name;  ///< written into the file; "" = "sim/ft", or the F/T sensor's URI
  std::string out;          ///< the calibration file to write
  std::array<double, 6> sim_bias{};  ///< the simulated sensor's bias [N, Nm]
  std::uint64_t seed{1};             ///< the simulated sensor's noise
  double timeout_s{300.0};           ///< device time before giving up [s]
  /// Real devices: the procedure (poses, speeds, settling); the default is the 20 poses of
  /// calibration::defaultCalibrationPoses() at their default speeds.
  calibration::FtCalibrationRoutineConfig routine;
};

/// 0 written, 1 the procedure failed on the devices, 2 bad input (nothing moved).
[[nodiscard]] int calibrateFtCommand(const CalibrateFtOptions& options, std::ostream& out,
                                     std::ostream& err);

}  // namespace hil::cli
