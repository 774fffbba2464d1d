#include "hil/calibration/calibration_runner.hpp"

#include <atomic>
#include <stdexcept>
#include <string>

#include "controllers/pose_math.hpp"

namespace hil::calibration {

namespace {

/// One cycle of the procedure, the same whoever clocks it: arm.read -> ft.read -> routine.step
/// -> libfranka-style torque rate limit -> arm.write. Real-time: a failure is noted (a fixed
/// message naming the device; the reason is the driver's own static text), never thrown, so
/// the same code runs inside a self-clocked arm's callback.
class CalibrationCycle {
 public:
  CalibrationCycle(drivers::Arm& arm, drivers::FtSensor& ft, FtCalibrationRoutine& routine)
      : arm_(arm), ft_(ft), routine_(routine) {}

  /// @returns false once the procedure is done or has failed (failure() says why).
  bool step(controllers::TimeNs now) noexcept {
    if (failed_ || routine_.done()) return false;
    if (const drivers::Status s = arm_.read(now, state_); !s.ok()) return fail(arm_, "", s);
    bool is_new = false;
    if (const drivers::Status s = ft_.read(now, sample_); s.ok()) {
      is_new = !have_sample_ || sample_.sequence != last_sequence_;
      have_sample_ = true;
      last_sequence_ = sample_.sequence;
    } else if (s.code != drivers::StatusCode::kDisconnected || have_sample_) {
      // Before the first sample a sensor may still be starting; after it, any problem is one.
      return fail(ft_, "", s);
    }
    controllers::ArmCommand command = routine_.step(state_, sample_, is_new);
    // libfranka's control() rate-limits torques before sending (limit_rate = true); doing the
    // same here means the routine behaves on the simulated arm as it would on the robot.
    command.tau_J = controllers::toArray(controllers::limitTorqueRate(
        controllers::toVector(command.tau_J), controllers::toVector(state_.tau_J_d), 1e-3));
    if (const drivers::Status s = arm_.write(now, command); !s.ok()) {
      return fail(arm_, " refused the command", s);
    }
    return !routine_.done();
  }

  [[nodiscard]] bool failed() const noexcept { return failed_; }
  /// Not real-time: the message for the failure step() noted.
  [[nodiscard]] std::string failure() const {
    return "calibrate-ft: " + failed_device_->name() + failed_what_ + ": " + failed_reason_;
  }

 private:
  bool fail(const drivers::Device& device, const char* what, const drivers::Status& s) noexcept {
    failed_ = true;
    failed_device_ = &device;
    failed_what_ = what;
    failed_reason_ = s.reason;
    return false;
  }

  drivers::Arm& arm_;
  drivers::FtSensor& ft_;
  FtCalibrationRoutine& routine_;
  controllers::ArmState state_;
  controllers::WrenchSample sample_;
  std::uint32_t last_sequence_{0};
  bool have_sample_{false};
  bool failed_{false};
  const drivers::Device* failed_device_{nullptr};
  const char* failed_what_{""};
  const char* failed_reason_{""};
};

CalibrationRun finished(const FtCalibrationRoutine& routine, double duration_s) {
  CalibrationRun run;
  run.result = controllers::calibrateFt(routine.samples());
  run.poses = static_cast<int>(routine.samples().size());
  run.duration_s = duration_s;
  return run;
}

std::runtime_error timedOut(double timeout_s, const FtCalibrationRoutine& routine) {
  return std::runtime_error("calibrate-ft: the procedure did not finish within " +
                            std::to_string(timeout_s) + " s (at pose " +
                            std::to_string(routine.poseIndex() + 1) + ")");
}

}  // namespace

CalibrationRun runCalibration(drivers::Arm& arm, drivers::FtSensor& ft,
                              FtCalibrationRoutine& routine, controllers::TimeNs start,
                              const CycleTick& tick, double timeout_s) {
  CalibrationCycle cycle(arm, ft, routine);
  const auto limit = start + static_cast<controllers::TimeNs>(timeout_s * 1e9);
  controllers::TimeNs now = start;
  while (!routine.done()) {
    if (now > limit) throw timedOut(timeout_s, routine);
    if (!cycle.step(now) && cycle.failed()) throw std::runtime_error(cycle.failure());
    now = tick();
  }
  return finished(routine, controllers::toSeconds(now - start));
}

CalibrationRun runCalibrationSelfClocked(drivers::Arm& arm, drivers::FtSensor& ft,
                                         FtCalibrationRoutine& routine, double timeout_s) {
  // The arm's loop calls back once per state it delivers, stamped with its own clock; the
  // procedure ends the loop from inside the callback (stopSelfClocked may be called from any
  // thread, its own included) when it is done, has failed or has run out of time.
  class Sink final : public drivers::CycleSink {
   public:
    Sink(drivers::Arm& arm, CalibrationCycle& cycle, double timeout_s)
        : arm_(arm), cycle_(cycle), timeout_(static_cast<controllers::TimeNs>(timeout_s * 1e9)) {}
    void onCycle(controllers::TimeNs now, controllers::TimeNs /*dt*/) noexcept override {
      if (first_ < 0) first_ = now;
      last_ = now;
      if (now - first_ > timeout_) {
        timed_out_ = true;
        arm_.stopSelfClocked();
        return;
      }
      if (!cycle_.step(now)) arm_.stopSelfClocked();
    }
    drivers::Arm& arm_;
    CalibrationCycle& cycle_;
    controllers::TimeNs timeout_;
    controllers::TimeNs first_{-1}, last_{0};
    bool timed_out_{false};
  };
  CalibrationCycle cycle(arm, ft, routine);
  Sink sink(arm, cycle, timeout_s);
  arm.runSelfClocked(sink);  // returns after stopSelfClocked, or throws for a lost connection
  if (cycle.failed()) throw std::runtime_error(cycle.failure());
  if (sink.timed_out_) throw timedOut(timeout_s, routine);
  if (!routine.done()) {
    throw std::runtime_error("calibrate-ft: " + arm.name() +
                             ": its loop ended before the procedure did (at pose " +
                             std::to_string(routine.poseIndex() + 1) + ")");
  }
  return finished(routine, controllers::toSeconds(sink.last_ - sink.first_));
}

}  // namespace hil::calibration
