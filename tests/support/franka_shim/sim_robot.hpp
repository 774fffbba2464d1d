// The robot behind the libfranka stand-in (franka/*.h here): a simulated Panda (hil::sim::SimArm
// in its World) registered at an address, so that franka::Robot("ADDRESS") in a test reaches
// it. Not part of libfranka's API; only tests include it.
//
// Timing, as FCI has it: every state the stand-in delivers (readOnce, each read() and control()
// callback) is a new 1 ms packet, so it steps the World once before delivering it. control()
// starts the motion with one cycle at zero torque (libfranka's Move command, which waits for
// the robot to enter kMove), then per cycle: callback -> [filter, limiter, finiteness check as
// libfranka orders them] -> the torque to the SimArm -> one World step -> the next state; a
// state that is no longer kMove ends control() with franka::ControlException, as libfranka's
// throwOnMotionError does. The SimArm supplies FCI's semantics (reflexes, torque-rate check,
// 20 missed commands, recovery): drivers/sim/sim_arm.hpp.
//
// Paced mode (the second constructor): the World is stepped by someone else, the bench's world
// loop in a real-time run, and the robot is reached through a hil::devices::SimArmPort. The
// stand-in is then clocked as FCI is, by the robot: each state the world loop publishes is
// delivered once, when it comes (the robot's 1 kHz packet), and the command that answers it goes
// into the port for the world's next step. A port that publishes nothing new for 100 ms is a
// lost connection (libfranka's NetworkException).
#pragma once

#include <cstdint>
#include <string>

#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/world.hpp"
#include "hil/devices/sim_arm_port.hpp"

namespace franka_shim {

class SimRobot {
 public:
  /// Configures and activates `arm` (the robot's own firmware is "on"). Both must outlive this.
  SimRobot(hil::sim::World& world, hil::sim::SimArm& arm);
  /// Paced mode. `arm` (the port's, configured and activated by its owner) gives the model.
  SimRobot(hil::devices::SimArmPort& port, hil::sim::SimArm& arm);
  ~SimRobot();
  SimRobot(const SimRobot&) = delete;
  SimRobot& operator=(const SimRobot&) = delete;

  /// Makes franka::Robot(address) reach this robot (until destruction or unregister).
  void registerAt(const std::string& address);
  void unregister();

  /// Fault injection: the next `n` commands of a running motion are lost on the way (FCI's
  /// lost packets: the arm reuses its last torque, and 20 in a row abort the motion).
  void loseCommands(int n) noexcept { lose_ = n; }

  hil::sim::World& world() noexcept { return *world_; }
  hil::sim::SimArm& arm() noexcept { return arm_; }
  /// The port in paced mode, else nullptr.
  hil::devices::SimArmPort* port() noexcept { return port_; }

  // ---- used by the stand-in's franka::Robot -------------------------------------------------
  bool loop_running{false};
  int losing() noexcept { return lose_ > 0 ? lose_-- : 0; }

 private:
  hil::sim::World* world_{nullptr};
  hil::devices::SimArmPort* port_{nullptr};
  hil::sim::SimArm& arm_;
  std::string address_;
  int lose_{0};
};

}  // namespace franka_shim
