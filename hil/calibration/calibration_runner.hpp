// Runs the F/T calibration routine against any arm and sensor behind the driver interfaces:
// the simulated ones on the bench's clock, bench-clocked real ones paced to the wall clock, or
// a self-clocked arm (FCI) inside its own loop's callback. The cycle is FCI's:
//   arm.read -> ft.read -> routine.step -> libfranka-style torque rate limit -> arm.write
#pragma once

#include <functional>

#include "controllers/ft_calibration.hpp"
#include "drivers/arm.hpp"
#include "drivers/ft_sensor.hpp"
#include "hil/calibration/ft_calibration_routine.hpp"

namespace hil::calibration {

struct CalibrationRun {
  controllers::FtCalibrationResult result;
  int poses{0};
  double duration_s{0.0};  ///< device time the procedure took [s]
};

/// Advances to the next 1 ms cycle and returns its time [ns]: one world step in simulation,
/// one absolute-deadline wait on real devices.
using CycleTick = std::function<controllers::TimeNs()>;

/// Both devices must be active. @throws std::runtime_error naming the device and its reason if
/// a device fails or refuses, or if the procedure exceeds `timeout_s` of device time;
/// controllers::FtCalibrationError for a pose set that does not determine the parameters.
[[nodiscard]] CalibrationRun runCalibration(drivers::Arm& arm, drivers::FtSensor& ft,
                                            FtCalibrationRoutine& routine,
                                            controllers::TimeNs start, const CycleTick& tick,
                                            double timeout_s);

/// The same procedure on a self-clocked arm (drivers::Clocking::kSelf): runs the arm's loop on
/// the calling thread (arm.runSelfClocked) with one cycle per state the arm delivers, and ends
/// it when the procedure is done. `timeout_s` is the arm's time. Both devices must be active;
/// throws as runCalibration does, and whatever runSelfClocked throws (a lost connection).
[[nodiscard]] CalibrationRun runCalibrationSelfClocked(drivers::Arm& arm, drivers::FtSensor& ft,
                                                       FtCalibrationRoutine& routine,
                                                       double timeout_s);

}  // namespace hil::calibration
