// The arm interface: a 7-joint torque-controlled arm with FCI semantics.
//
// Semantics every implementation keeps (the conformance suite checks them):
//  - write() takes the desired torque *without* gravity: the device adds gravity compensation
//    for the arm and its mounted load, as FCI does.
//  - A command whose torque changes faster than 1000 Nm/s is a controller_torque_discontinuity;
//    joint position, velocity and torque limits hold; 20 consecutive missed cycles are a
//    communication_constraints_violation.
//  - Above the upper collision threshold the arm stops in a reflex (robot_mode kReflex,
//    joint_reflex or cartesian_reflex in last_motion_errors) and refuses commands until
//    requestAutomaticErrorRecovery() has brought it back; state stays readable throughout.
//
// Two ways to clock an arm, one interface:
//
//  Bench-clocked (Clocking::kBench: the Bullet arm, and any device the bench paces):
//    every tick of the bench's clock the runtime does
//        status = arm.read(now, state);   controller.step(state, dt, command);
//        status = arm.write(now, command);
//
//  Self-clocked (Clocking::kSelf: FCI, whose franka::Robot::control() owns the 1 kHz loop and
//  calls a callback with each new RobotState):
//        arm.runSelfClocked(cycle);   // blocks on the loop thread until stop
//    The driver calls cycle.onCycle(time, dt) from inside libfranka's callback. There
//    read() returns the RobotState libfranka just delivered and write() stores the torque
//    that the callback then returns to libfranka. The controller thus sees the same
//    read -> step -> write once per cycle, stamped with the device's own time; only who
//    calls whom differs. A reflex ends libfranka's control() with an exception; the driver
//    catches it, reports the errors through read(), and restarts control() after recovery.
#pragma once

#include <array>

#include "controllers/device_types.hpp"
#include "drivers/device.hpp"

namespace hil::drivers {

using controllers::ArmCommand;
using controllers::ArmState;
using controllers::CollisionThresholds;

/// A payload on the flange, as FCI's setLoad takes it (libfranka: load_mass, F_x_Cload,
/// load_inertia). On a real Panda the load comes on top of the end effector configured in Desk;
/// a bench station whose hand is not a Franka Hand sets Desk's end effector to none and gives
/// everything beyond the flange (sensor and hand) as the load.
struct ArmLoad {
  double mass{0.0};                   ///< m_load [kg]
  std::array<double, 3> F_x_Cload{};  ///< its centre of mass in the flange frame F [m]
  /// Its inertia about the centre of mass, F's axes, column-major 3x3 [kg m^2].
  std::array<double, 9> I_load{};
};

/// What a self-clocked device calls once per cycle, on its loop thread. Real-time.
class CycleSink {
 public:
  virtual ~CycleSink() = default;
  /// @param now device time of this cycle [ns]; @param dt time since the previous cycle [ns]
  ///        (0 on the first call, as franka::Duration; more than one period after a loss).
  virtual void onCycle(TimeNs now, TimeNs dt) noexcept = 0;
};

class Arm : public CommandedDevice<ArmState, ArmCommand> {
 public:
  using CommandedDevice::CommandedDevice;

  // read(now, state): newest snapshot, readable while inactive, in a reflex, in a user stop.
  // write(now, command): one torque command (gravity excluded). Refused while inactive, in a
  // reflex or a user stop; the device then holds (brakes) as the real arm does.

  /// Real-time, non-blocking. Asks for franka's automaticErrorRecovery(); the arm reports
  /// kAutomaticErrorRecovery while it runs and accepts commands again only when it is done.
  [[nodiscard]] virtual Status requestAutomaticErrorRecovery() noexcept = 0;

  /// Not real-time (a blocking call on the real arm). setCollisionBehavior's meaning.
  virtual void setCollisionBehavior(const CollisionThresholds& thresholds) = 0;

  /// Not real-time (a blocking call on the real arm: at configure time, never in a loop step).
  /// FCI's setLoad: replaces the payload the arm's model carries, so that from then on the
  /// gravity compensation write() adds (and the external-torque estimate) include `load`.
  /// @throws std::invalid_argument for a negative mass or a non-finite value (checkArmLoad).
  virtual void setLoad(const ArmLoad& load) = 0;

  /// The user stop (the external activation device's button): pressed, the arm brakes and
  /// reports kUserStopped, commands are refused; released, it returns to idle (or to its
  /// reflex). On a real Panda a person presses it and no program can, so the default refuses;
  /// a simulated arm presses it for a scenario's user_stop. Real-time, non-blocking.
  [[nodiscard]] virtual Status pressUserStop(bool /*pressed*/) noexcept {
    return Status::Refused(kUserStopNotScriptable);
  }
  /// Whether pressUserStop() can press this arm's button (so a scenario may script it).
  [[nodiscard]] virtual bool userStopScriptable() const noexcept { return false; }
  static constexpr const char* kUserStopNotScriptable =
      "the user stop of this arm is a button a person presses";

  /// Only for Clocking::kSelf. Runs the device's own loop, calling `sink` every cycle, until
  /// stopSelfClocked() or a fatal error. Blocks the calling (loop) thread.
  virtual void runSelfClocked(CycleSink& /*sink*/) {}
  virtual void stopSelfClocked() noexcept {}

 protected:
  /// Non-finite torques are refused (libfranka throws std::invalid_argument for them).
  [[nodiscard]] Status checkCommand(const ArmCommand& command) const noexcept override;
};

/// What every arm's setCollisionBehavior() accepts (FCI's rule): each threshold finite and
/// 0 <= lower <= upper. Not real-time. @throws std::invalid_argument naming the first offender.
void checkCollisionThresholds(const CollisionThresholds& t);

/// What every arm's setLoad() accepts: mass >= 0 and every value finite. Not real-time.
/// @throws std::invalid_argument naming the first offender.
void checkArmLoad(const ArmLoad& load);

}  // namespace hil::drivers
