// The libfranka stand-in over the wire: franka::Robot("ADDRESS") where no in-process simulated
// robot is registered at ADDRESS (sim_robot.hpp) speaks FCI protocol 5 to ADDRESS, TCP port
// 1337 and the UDP stream, through the tests' protocol client (tests/support/fci_test_client.hpp,
// written from the protocol page, not from the server's codec). So the FCI driver, compiled
// against the stand-in, talks to the bench's FCI server (hil/devices/fci_server.hpp: `hil
// emulate fci://ADDRESS`, `hil emulate --station`, `hil run --emulate`) as it would talk to
// a Panda through libfranka 0.9.2. Not part of libfranka's API; only the stand-in includes it.
//
// The sequence is libfranka 0.9's own client sequence (src/robot_impl.cpp, src/control_loop.cpp,
// src/network.h of that release), written from what it does:
//  - Connect with version 5 and the UDP port; status 1 is IncompatibleVersionException.
//  - Each state delivered is the newest one queued with a message_id above the last delivered
//    (0 before the first, as libfranka's), waiting for one when none is (1 s without a state:
//    NetworkException).
//  - control(torques): Move (external controller, joint velocity generator, libfranka's default
//    deviations); status 1 expected (a rejection is a CommandException); states until they show
//    the requested modes; then each cycle the callback on the newest state -> [low-pass filter,
//    rate limiter, finiteness check, in libfranka's order] -> a RobotCommand answering that state
//    (zero joint velocities, the torque) -> the next state. A state no longer in Move (or in the
//    motion's modes) waits for the Move response and throws ControlException with its reason.
//    MotionFinished: the command is sent with motion_generation_finished until the Move
//    response comes (status 0: return; else ControlException). An exception from the callback
//    cancels the motion with StopMove before it propagates.
//  - setCollisionBehavior (4 arrays: sent as both the acceleration and the nominal thresholds,
//    as libfranka's 4-argument overload does), setLoad, automaticErrorRecovery: the command and
//    its response; any status but 0 is a CommandException naming it.
//  - loadModel(): LoadModelLibrary (x64, Linux); the bytes written to a temporary file and
//    dlopen()ed, libfranka 0.9.2's symbols resolved (what franka::Model calls).
//  - libfranka's RobotState fields m_total, F_x_Ctotal, I_total: the end effector and the load
//    combined (masses added, centres of mass weighted, inertias by the parallel-axis theorem).
//
// Threads: one thread at a time (the driver's loop thread), as libfranka's Robot is used.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <franka/control_types.h>
#include <franka/duration.h>
#include <franka/robot_state.h>

#include "tests/support/fci_test_client.hpp"

namespace franka_shim {

/// FCI's command port (libfranka knows no other).
inline constexpr std::uint16_t kFciCommandPort = 1337;

class WireRobot {
 public:
  /// @throw franka::NetworkException when nothing answers at address:1337;
  ///        franka::IncompatibleVersionException when the server refuses version 5.
  explicit WireRobot(const std::string& address);

  franka::RobotState readOnce();
  void read(const std::function<bool(const franka::RobotState&)>& read_callback);
  void control(
      const std::function<franka::Torques(const franka::RobotState&, franka::Duration)>& callback,
      bool limit_rate, double cutoff_frequency);
  void setCollisionBehavior(const std::array<double, 7>& lower_torque,
                            const std::array<double, 7>& upper_torque,
                            const std::array<double, 6>& lower_force,
                            const std::array<double, 6>& upper_force);
  void setLoad(double m_load, const std::array<double, 3>& F_x_Cload,  // NOLINT
               const std::array<double, 9>& I_load);                   // NOLINT
  void automaticErrorRecovery();
  /// The model library's bytes (LoadModelLibrary). @throw franka::ModelException.
  std::vector<std::uint8_t> loadModelLibrary();

 private:
  /// The newest state above the last delivered (waits up to 1 s for one).
  franka::RobotState update();
  /// Sends `command` for `payload` and waits for its response (up to `timeout_ms`).
  hil::test::Response execute(std::uint32_t command, const std::vector<std::uint8_t>& payload,
                              int timeout_ms = 2000);
  /// The response to `command_id` if it has come (queued or readable now), without waiting.
  std::optional<hil::test::Response> poll(std::uint32_t command_id);
  /// Waits up to `timeout_ms` for the response to `command_id`.
  std::optional<hil::test::Response> await(std::uint32_t command_id, int timeout_ms);
  void sendCommand(const std::array<double, 7>& tau_J_d, bool finished);
  [[noreturn]] void throwMotionEnd(std::uint32_t move_id);
  void cancelMotion(std::uint32_t move_id);
  [[nodiscard]] bool inMotionModes() const noexcept;

  hil::test::FciTestClient client_;
  std::vector<hil::test::Response> responses_;  // received, not yet asked for
  hil::test::State raw_;                        // the newest state delivered
  std::uint64_t last_id_{0};
  bool have_state_{false};
  bool loop_running_{false};
};

/// The model library a WireRobot fetched, loaded (dlopen) and its symbols resolved.
class WireModelLibrary {
 public:
  /// @throw franka::ModelException when it cannot be written, loaded or a symbol is missing.
  explicit WireModelLibrary(const std::vector<std::uint8_t>& bytes);
  ~WireModelLibrary();
  WireModelLibrary(const WireModelLibrary&) = delete;
  WireModelLibrary& operator=(const WireModelLibrary&) = delete;

  using PoseNoQ = void (*)(double*);                              // O_J_J1(J)
  using ofQ = void (*)(const double*, double*);                   // O_J_Jk(q, J)
  using ofQEE = void (*)(const double*, const double*, double*);  // O_J_J9(q, F_T_EE, J)
  using Coriolis = void (*)(const double*, const double*, const double*, double, const double*,
                            double*);  // c_NE(q, dq, I_load, m_load, F_x_Cload, c)

  PoseNoQ O_J_J1{nullptr};        // NOLINT(readability-identifier-naming)
  std::array<ofQ, 7> O_J_J2_8{};  // NOLINT(readability-identifier-naming) joints 2-7, flange
  ofQEE O_J_J9{nullptr};          // NOLINT(readability-identifier-naming)
  Coriolis c_NE{nullptr};         // NOLINT(readability-identifier-naming)

 private:
  void* handle_{nullptr};
};

}  // namespace franka_shim
