// FCI's wire format, protocol version 5 (the Panda's, libfranka 0.9.x), the robot's side: TCP
// command framing and requests decoded, responses and the 1 kHz RobotState datagram encoded,
// RobotCommand datagrams decoded. Little-endian, packed, no padding, field for field in the
// order of libfranka-common's research_interface::robot headers (at the commit libfranka 0.9.2
// pins). Pure functions on byte ranges: no sockets, no allocation, nothing throws, so the TCP
// and UDP decoders are what the fuzz targets feed (tests/fuzz/fci_fuzz.cpp).
//
// One thing the layout alone does not say: the 41 flags of `errors` and `reflex_reason` are
// indexed by research_interface::robot::Error, whose order differs from the order in which
// franka::Errors declares its members (and controllers::ArmError follows the members): e.g.
// communication_constraints_violation is flag 25 on the wire but member 31. wireErrorIndex()
// maps one to the other (libfranka's src/errors.cpp binds each member to its wire index).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "controllers/device_types.hpp"

namespace hil::devices::fci {

inline constexpr std::uint16_t kVersion = 5;         ///< research_interface::robot::kVersion
inline constexpr std::uint16_t kCommandPort = 1337;  ///< libfranka always connects here
inline constexpr std::size_t kHeaderSize = 12;
inline constexpr std::size_t kStateSize = 2373;   ///< RobotState datagram [bytes]
inline constexpr std::size_t kCommandSize = 370;  ///< RobotCommand datagram [bytes]

enum class Command : std::uint32_t {
  kConnect,
  kMove,
  kStopMove,
  kGetCartesianLimit,
  kSetCollisionBehavior,
  kSetJointImpedance,
  kSetCartesianImpedance,
  kSetGuidingMode,
  kSetEEToK,
  kSetNEToEE,
  kSetLoad,
  kSetFilters,
  kAutomaticErrorRecovery,
  kLoadModelLibrary,
};
inline constexpr std::uint32_t kCommandCount = 14;

/// Request payload of each command [bytes]: a request is exactly header + this.
inline constexpr std::array<std::uint32_t, kCommandCount> kRequestPayload{
    4, 56, 0, 4, 416, 56, 48, 7, 128, 128, 104, 40, 0, 2};

struct Header {
  std::uint32_t command{0};
  std::uint32_t command_id{0};
  std::uint32_t size{0};  ///< the whole message, header included [bytes]
};

enum class HeaderCheck : std::uint8_t { kOk, kUnknownCommand, kWrongSize };

[[nodiscard]] Header decodeHeader(std::span<const std::uint8_t, kHeaderSize> bytes) noexcept;
/// A request header is good when it names a command and its size is that command's.
[[nodiscard]] HeaderCheck checkRequestHeader(const Header& header) noexcept;

/// The TCP byte stream's next request, from what has been received so far.
struct Framing {
  enum class Kind : std::uint8_t {
    kIncomplete,  ///< fewer bytes than a header, or than the header's size: wait for more
    kBad,         ///< the header names no command, or a size that is not its command's
    kRequest,     ///< a whole request: header, then header.size - 12 payload bytes
  };
  Kind kind{Kind::kIncomplete};
  Header header;
  HeaderCheck check{HeaderCheck::kOk};  ///< why kBad
};
[[nodiscard]] Framing frameRequest(std::span<const std::uint8_t> received) noexcept;

// --- requests (payloads of the sizes kRequestPayload gives; shorter input reads as zeros) -----

struct ConnectRequest {
  std::uint16_t version{0};
  std::uint16_t udp_port{0};
};
/// Move's request enums (they differ from the state's, below).
enum class MoveController : std::uint32_t { kJointImpedance, kCartesianImpedance, kExternal };
enum class MoveGenerator : std::uint32_t {
  kJointPosition,
  kJointVelocity,
  kCartesianPosition,
  kCartesianVelocity
};
struct MoveRequest {
  std::uint32_t controller_mode{0};                     ///< MoveController
  std::uint32_t motion_generator_mode{0};               ///< MoveGenerator
  std::array<double, 3> maximum_path_deviation{};       ///< translation [m], rotation, elbow [rad]
  std::array<double, 3> maximum_goal_pose_deviation{};  ///< the same
};
struct CollisionBehaviorRequest {
  std::array<double, 7> lower_torque_acceleration{}, upper_torque_acceleration{};  ///< [Nm]
  std::array<double, 7> lower_torque_nominal{}, upper_torque_nominal{};            ///< [Nm]
  std::array<double, 6> lower_force_acceleration{}, upper_force_acceleration{};    ///< [N, Nm]
  std::array<double, 6> lower_force_nominal{}, upper_force_nominal{};              ///< [N, Nm]
};
struct GuidingModeRequest {
  std::array<bool, 6> guiding_mode{};
  bool nullspace{false};
};
struct LoadRequest {
  double m_load{0.0};                 ///< [kg]
  std::array<double, 3> F_x_Cload{};  ///< [m] in F
  std::array<double, 9> I_load{};     ///< [kg m^2] column-major
};
struct LoadModelLibraryRequest {
  std::uint8_t architecture{0};  ///< 0 x64, 1 x86, 2 ARM, 3 ARM64
  std::uint8_t system{0};        ///< 0 Linux, 1 Windows
};

using Payload = std::span<const std::uint8_t>;
[[nodiscard]] ConnectRequest decodeConnect(Payload p) noexcept;
[[nodiscard]] MoveRequest decodeMove(Payload p) noexcept;
[[nodiscard]] CollisionBehaviorRequest decodeCollisionBehavior(Payload p) noexcept;
[[nodiscard]] GuidingModeRequest decodeGuidingMode(Payload p) noexcept;
[[nodiscard]] LoadRequest decodeLoad(Payload p) noexcept;
[[nodiscard]] LoadModelLibraryRequest decodeLoadModelLibrary(Payload p) noexcept;
[[nodiscard]] std::int32_t decodeInt32(Payload p) noexcept;  ///< GetCartesianLimit's id
/// `n` doubles (SetJointImpedance 7, SetCartesianImpedance 6, SetEEToK/SetNEToEE 16,
/// SetFilters 5) into out[0..n).
void decodeDoubles(Payload p, std::span<double> out) noexcept;

/// A response: header (same command and id, size = 12 + payload + `tail_size`) and `payload`
/// into `out`; the `tail_size` bytes that follow (LoadModelLibrary's file, after its status)
/// are the caller's to send. Returns the bytes written, or 0 if `out` is too small.
[[nodiscard]] std::size_t encodeResponse(Command command, std::uint32_t command_id,
                                         std::span<const std::uint8_t> payload,
                                         std::span<std::uint8_t> out,
                                         std::size_t tail_size = 0) noexcept;

// --- the 1 kHz stream ---------------------------------------------------------------------------

/// The state's enums (research_interface::robot::MotionGeneratorMode, ControllerMode).
enum class StateGenerator : std::uint8_t {
  kIdle,
  kJointPosition,
  kJointVelocity,
  kCartesianPosition,
  kCartesianVelocity
};
enum class StateController : std::uint8_t {
  kJointImpedance,
  kCartesianImpedance,
  kExternal,
  kOther
};

using Pose = std::array<double, 16>;  ///< column-major 4x4
inline constexpr Pose kIdentity{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

/// RobotState, field for field in wire order.
struct WireState {
  std::uint64_t message_id{0};  ///< [ms]
  Pose O_T_EE{kIdentity}, O_T_EE_d{kIdentity}, F_T_EE{kIdentity}, EE_T_K{kIdentity},
      F_T_NE{kIdentity}, NE_T_EE{kIdentity};
  double m_ee{0.0};
  std::array<double, 9> I_ee{};
  std::array<double, 3> F_x_Cee{};
  double m_load{0.0};
  std::array<double, 9> I_load{};
  std::array<double, 3> F_x_Cload{};
  std::array<double, 2> elbow{}, elbow_d{};
  std::array<double, 7> tau_J{}, tau_J_d{}, dtau_J{}, q{}, q_d{}, dq{}, dq_d{}, ddq_d{};
  std::array<double, 7> joint_contact{};
  std::array<double, 6> cartesian_contact{};
  std::array<double, 7> joint_collision{};
  std::array<double, 6> cartesian_collision{};
  std::array<double, 7> tau_ext_hat_filtered{};
  std::array<double, 6> O_F_ext_hat_K{}, K_F_ext_hat_K{}, O_dP_EE_d{};
  std::array<double, 3> O_ddP_O{};
  std::array<double, 2> elbow_c{}, delbow_c{}, ddelbow_c{};
  Pose O_T_EE_c{kIdentity};
  std::array<double, 6> O_dP_EE_c{}, O_ddP_EE_c{};
  std::array<double, 7> theta{}, dtheta{};
  StateGenerator motion_generator_mode{StateGenerator::kIdle};
  StateController controller_mode{StateController::kOther};
  std::array<bool, controllers::kArmErrorCount> errors{}, reflex_reason{};  ///< wire order
  controllers::RobotMode robot_mode{controllers::RobotMode::kIdle};
  double control_command_success_rate{0.0};
};

/// Writes `s` into `out` (kStateSize bytes). Real-time.
void encodeState(const WireState& s, std::span<std::uint8_t, kStateSize> out) noexcept;

/// RobotCommand.
struct WireCommand {
  std::uint64_t message_id{0};  ///< the state it answers
  std::array<double, 7> q_c{}, dq_c{};
  Pose O_T_EE_c{kIdentity};
  std::array<double, 6> O_dP_EE_c{};
  std::array<double, 2> elbow_c{};
  bool valid_elbow{false};
  bool motion_generation_finished{false};
  std::array<double, 7> tau_J_d{};  ///< [Nm], without gravity
};

/// Decodes one datagram; false (and `out` untouched) unless it is exactly kCommandSize bytes.
[[nodiscard]] bool decodeCommand(std::span<const std::uint8_t> datagram, WireCommand& out) noexcept;

/// The wire index (research_interface::robot::Error) of `error`.
[[nodiscard]] std::size_t wireErrorIndex(controllers::ArmError error) noexcept;
/// `errors` in wire order.
[[nodiscard]] std::array<bool, controllers::kArmErrorCount> toWire(
    const controllers::ArmErrors& errors) noexcept;

}  // namespace hil::devices::fci
