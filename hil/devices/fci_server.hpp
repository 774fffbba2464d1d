// FciServer: one simulated Panda (sim::SimArm in a sim::World) behind FCI's own wire protocol,
// version 5, so that a libfranka 0.9 program (or any client of that protocol) drives it as it
// drives the robot: TCP port 1337 on a loopback address for commands, a UDP stream of RobotState
// datagrams at 1 kHz answered by RobotCommand datagrams (hil/devices/fci_wire.hpp has the bytes).
//
// What the robot side does here, and where it comes from:
//  - Connect: version 5 accepted (status 0, version 5), any other refused (status 1, version 5)
//    and the connection closed. From then on one RobotState per step goes to the client's TCP
//    address and the UDP port it sent, message_id = the world's time in ms.
//  - Move starts a motion in robot mode Idle (status 1 "motion started" at once; the next state
//    shows robot_mode Move and the requested modes, in the state's own enums); libfranka's
//    first two states of a motion go unanswered, so the success rate counts from the first
//    answer.
//    Each step the newest RobotCommand answering the newest state is taken; a late one (it
//    answers an older state) is dropped, as FCI drops it. Motion generators: joint position and
//    joint velocity, with FCI's motion-generator checks on the commanded trajectory (backward
//    differences over 1 ms against q_d/dq_d/ddq_d: start pose, position limits, velocity
//    limits, velocity and acceleration discontinuities, libfranka.md 5's limits), tracked by the
//    robot's internal joint impedance controller (K from SetJointImpedance) or ignored by the
//    external controller (torque from the client, without gravity: the SimArm adds gravity and
//    checks the torque rate, 1000 Nm/s). The Cartesian pose and velocity generators are checked
//    on the EE's translation and rotation (start pose, 1.7 m/s and 2.5 rad/s, 13 m/s^2 and 25
//    rad/s^2, 6500 m/s^3 and 12500 rad/s^3) and taken to the joints by damped least squares
//    (whose joint position and velocity limits are checked too), then tracked like a joint
//    motion. The internal Cartesian impedance controller (K from SetCartesianImpedance) tracks
//    the EE pose of any generator.
//  - A missed command: the motion generator is extrapolated at constant acceleration, the
//    external controller's last torque reused; control_command_success_rate is the share of the
//    motion's last 100 cycles answered (counted from the first answer); 20 in a row end the
//    motion with communication_constraints_violation. A cycle whose state went out less than
//    0.5 ms (wall clock) before it is not counted: the world loop was catching up after being
//    late, and the client never had the time the robot gives it.
//  - The motion ends: finished (motion_generation_finished: modes back to idle/other, then the
//    second Move response, status 0); a reflex or an error (robot_mode Reflex, flags in
//    errors/reflex_reason, modes idle/other, Move status 6); the user stop (status 7); StopMove
//    (the arm brakes, Move status 2, StopMove status 0). AutomaticErrorRecovery in Reflex
//    starts the SimArm's recovery and answers when the arm is Idle again.
//  - Setters (SetCollisionBehavior, SetJointImpedance, SetCartesianImpedance, SetGuidingMode,
//    SetEEToK, SetNEToEE, SetLoad, SetFilters): refused (status 1) during a motion, status 2 for
//    an invalid argument, else applied and reported in the state. GetCartesianLimit answers an
//    inactive limit.
//  - LoadModelLibrary for x64 and Linux answers status 0 followed by the model library's bytes
//    (header size 12 + 1 + the file's size): hil_franka_model (hil/devices/franka_model/), the
//    bench's Panda model with libfranka 0.9's symbols, read once when the server is built from
//    FciServerConfig::model_library_path, or by default from next to the running executable,
//    else from where the build made it. Any other architecture or system, or no file to serve,
//    answers status 1 (error); a missing file is said on stderr when the server is built.
//    The file goes out as the socket takes it, over as many steps as it needs; responses
//    answered meanwhile follow it.
//
// Bad input: a request whose header names no command or a size that is not its command's, a
// request before Connect, a message that stays incomplete for `partial_timeout_ns`, a client
// that has not sent Connect by then, closes that connection (so does TCP keepalive for a client
// that vanished); the server keeps listening. A second client while one is connected is closed at
// once. Datagrams of the wrong size, from another address, or answering no state are dropped
// and counted.
//
// Clocking: pumped by the loop that steps the world, like the bench's emulators. beforeStep()
// before World::step() (TCP requests, the newest command, the motion step that writes the
// SimArm); afterStep() after it (the state read, motion end, responses, the datagram sent). Both
// are real-time: non-blocking sockets, fixed buffers, no allocation, nothing throws. The world
// loop may run faster than real time, but a client only has the time between two steps to
// answer, so serve it at 1 kHz on the wall clock (hil emulate).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "controllers/arm_model.hpp"
#include "drivers/sim/sim_arm.hpp"
#include "hil/devices/fci_wire.hpp"

namespace hil::devices {

using controllers::TimeNs;

struct FciServerConfig {
  std::uint32_t address{0x7F000001};          ///< IPv4, host order; 127.0.0.0/8 only
  std::uint16_t tcp_port{fci::kCommandPort};  ///< libfranka knows no other; 0 = ephemeral (tests)
  /// An incomplete message this old, or a connection this old without Connect, closes [ns].
  TimeNs partial_timeout_ns{1'000'000'000};
  /// The model library LoadModelLibrary serves; empty: the default (see the file comment).
  std::string model_library_path;
};

/// The model library a server serves (what it read when it was built).
struct FciModelLibrary {
  std::string path;      ///< the file it read, or tried to
  std::size_t bytes{0};  ///< its size; 0: none is served
  std::string error;     ///< why none is served (empty when one is)
};

/// Counters (any thread may read them).
struct FciServerStats {
  std::uint64_t connections{0};          ///< clients accepted
  std::uint64_t refused_connections{0};  ///< closed at once: another client was connected
  std::uint64_t protocol_errors{0};      ///< connections closed for bad framing or order
  std::uint64_t requests{0};             ///< well-formed requests handled
  std::uint64_t states_sent{0};
  std::uint64_t commands_received{0};     ///< datagrams taken as a cycle's command
  std::uint64_t bad_datagrams{0};         ///< wrong size
  std::uint64_t foreign_datagrams{0};     ///< not from the connected client's address and port
  std::uint64_t stale_commands{0};        ///< answered an older state (late) or none sent
  std::uint64_t missed_commands{0};       ///< cycles of a motion without an answer
  std::uint64_t motions{0};               ///< Move commands started
  std::uint64_t model_libraries_sent{0};  ///< LoadModelLibrary answered with the library
  std::uint64_t model_library_errors{0};  ///< LoadModelLibrary answered with status 1
  bool connected{false};                  ///< a client has connected with version 5
  bool in_motion{false};                  ///< between Move accepted and the motion's end
};

class FciServer {
 public:
  /// `arm` is configured and activated by the caller; both outlive the server. Binds TCP
  /// address:tcp_port (listening) and a UDP socket on address. Not real-time.
  /// @throws std::invalid_argument for a non-loopback address; std::runtime_error when a
  /// socket cannot be bound (the port taken).
  FciServer(sim::World& world, sim::SimArm& arm, FciServerConfig config);
  ~FciServer();
  FciServer(const FciServer&) = delete;
  FciServer& operator=(const FciServer&) = delete;

  void beforeStep(TimeNs t) noexcept;
  void afterStep(TimeNs t) noexcept;

  [[nodiscard]] std::uint16_t tcpPort() const noexcept { return tcp_port_; }
  [[nodiscard]] std::uint16_t udpPort() const noexcept { return udp_port_; }
  [[nodiscard]] FciServerStats stats() const noexcept;
  [[nodiscard]] const FciModelLibrary& modelLibrary() const noexcept;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
  std::uint16_t tcp_port_{0};
  std::uint16_t udp_port_{0};
};

}  // namespace hil::devices
