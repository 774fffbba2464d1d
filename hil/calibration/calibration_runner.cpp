#include "hil/calibration/calibration_runner.hpp"

#include <stdexcept>
#include <string>

#include "controllers/pose_math.hpp"

namespace hil::calibration {

CalibrationRun runCalibration(drivers::Arm& arm, drivers::FtSensor& ft,
                              FtCalibrationRoutine& routine, controllers::TimeNs start,
                              const CycleTick& tick, double timeout_s) {
  controllers::ArmState state;
  controllers::WrenchSample sample;
  std::uint32_t last_sequence = 0;
  bool have_sample = false;
  const auto limit = start + static_cast<controllers::TimeNs>(timeout_s * 1e9);
  controllers::TimeNs now = start;
  while (!routine.done()) {
    if (now > limit) {
      throw std::runtime_error("calibrate-ft: the procedure did not finish within " +
                               std::to_string(timeout_s) + " s (at pose " +
                               std::to_string(routine.poseIndex() + 1) + ")");
    }
    if (const drivers::Status s = arm.read(now, state); !s.ok()) {
      throw std::runtime_error("calibrate-ft: " + arm.name() + ": " + s.reason);
    }
    bool is_new = false;
    if (const drivers::Status s = ft.read(now, sample); s.ok()) {
      is_new = !have_sample || sample.sequence != last_sequence;
      have_sample = true;
      last_sequence = sample.sequence;
    } else if (s.code != drivers::StatusCode::kDisconnected || have_sample) {
      // Before the first sample a sensor may still be starting; after it, any problem is one.
      throw std::runtime_error("calibrate-ft: " + ft.name() + ": " + s.reason);
    }
    controllers::ArmCommand command = routine.step(state, sample, is_new);
    // libfranka's control() rate-limits torques before sending (limit_rate = true); doing the
    // same here means the routine behaves on the simulated arm as it would on the robot.
    command.tau_J = controllers::toArray(controllers::limitTorqueRate(
        controllers::toVector(command.tau_J), controllers::toVector(state.tau_J_d), 1e-3));
    if (const drivers::Status s = arm.write(now, command); !s.ok()) {
      throw std::runtime_error("calibrate-ft: " + arm.name() + " refused the command: " + s.reason);
    }
    now = tick();
  }
  CalibrationRun run;
  run.result = controllers::calibrateFt(routine.samples());
  run.poses = static_cast<int>(routine.samples().size());
  run.duration_s = controllers::toSeconds(now - start);
  return run;
}

}  // namespace hil::calibration
