// STAND-IN FOR LIBFRANKA, FOR TESTS ONLY. libfranka is not in Debian and cannot be installed on
// the machines this bench is developed and tested on, so the tests compile the FCI driver
// against this header set instead. It declares the subset of libfranka 0.9's API that
// drivers/fci uses, with libfranka's namespaces, names, signatures, field names and types
// (checked against include/franka/*.h of libfranka 0.9.2), and nothing else. It is on the
// include path of the tests that use it only, never of the real build.
//
// What a Robot(franka_address) is connected to (decided per address, at construction):
//  - in-process: when a test registered a simulated robot at that address
//    (franka_shim::SimRobot::registerAt, sim_robot.hpp), libfranka's C++ behaviour by a test
//    double stepping (or paced by) the bench's simulated Panda, no wire involved;
//  - over the wire, otherwise: FCI protocol 5 to franka_address, TCP port 1337 and the UDP
//    stream, through the tests' protocol client, with libfranka 0.9's client sequence
//    (wire_robot.hpp), so that the driver talks to the bench's FCI server (`hil emulate
//    fci://`, `hil emulate --station`, `hil run --emulate`) exactly as through libfranka;
//    nothing listening there is a NetworkException, as with libfranka.
// So a test chooses by what it builds: a SimRobot at the address, or a server listening on it.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>

#include <franka/control_types.h>
#include <franka/duration.h>
#include <franka/lowpass_filter.h>
#include <franka/robot_state.h>

namespace franka {

class Model;

class Robot {
 public:
  /// @throw NetworkException if no robot answers at franka_address (in-process or on its TCP
  /// port 1337); IncompatibleVersionException if the server refuses protocol version 5. The
  /// stand-in does not check the real-time setup, whatever realtime_config says.
  explicit Robot(const std::string& franka_address,
                 RealtimeConfig realtime_config = RealtimeConfig::kEnforce, size_t log_size = 50);
  Robot(Robot&& other) noexcept;
  Robot& operator=(Robot&& other) noexcept;
  ~Robot() noexcept;

  /// Torque control at 1 kHz until the callback returns MotionFinished.
  /// @throw ControlException when the motion is aborted (reflex, discontinuity, 20 lost
  ///        commands, user stop); InvalidOperationException if another loop runs;
  ///        std::invalid_argument for non-finite torques.
  void control(std::function<Torques(const RobotState&, franka::Duration)> control_callback,
               bool limit_rate = true, double cutoff_frequency = kDefaultCutoffFrequency);

  /// Reads states at 1 kHz until the callback returns false.
  void read(std::function<bool(const RobotState&)> read_callback);
  RobotState readOnce();

  /// @throw CommandException while a motion runs (FCI refuses it then).
  void setCollisionBehavior(const std::array<double, 7>& lower_torque_thresholds,
                            const std::array<double, 7>& upper_torque_thresholds,
                            const std::array<double, 6>& lower_force_thresholds,
                            const std::array<double, 6>& upper_force_thresholds);

  /// Sets the payload the robot's model carries (replacing the one before): mass [kg], its
  /// centre of mass in the flange frame [m], its inertia [kg m^2] column-major. The stand-in
  /// passes it to the simulated arm's setLoad. @throw CommandException while a motion runs, or
  /// for values the robot refuses (non-finite, negative mass).
  void setLoad(double load_mass,
               const std::array<double, 3>& F_x_Cload,  // NOLINT(readability-identifier-naming)
               const std::array<double, 9>& load_inertia);

  /// Blocks until the recovery is done. @throw CommandException if the robot refuses it.
  void automaticErrorRecovery();

  /// The robot's dynamic model: over the wire the served model library (LoadModelLibrary,
  /// dlopen), in-process the simulated arm's own (model.h).
  Model loadModel();

  Robot(const Robot&) = delete;
  Robot& operator=(const Robot&) = delete;

  class Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace franka
