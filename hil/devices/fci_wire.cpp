#include "hil/devices/fci_wire.hpp"

#include <cstring>
#include <limits>

#include "drivers/byte_io.hpp"

namespace hil::devices::fci {

namespace {

using controllers::ArmError;
using drivers::ByteReader;
using drivers::ByteWriter;

template <std::size_t N>
void readArray(ByteReader& r, std::array<double, N>& out) noexcept {
  for (double& v : out) v = r.f64();
}

template <std::size_t N>
void writeArray(ByteWriter& w, const std::array<double, N>& in) noexcept {
  for (const double v : in) w.f64(v);
}

template <std::size_t N>
void writeFlags(ByteWriter& w, const std::array<bool, N>& in) noexcept {
  for (const bool v : in) w.u8(v ? 1 : 0);
}

// research_interface::robot::Error's order, as ArmError values: entry i is the flag at wire
// index i (libfranka-common's include/research_interface/robot/error.h).
constexpr std::array<ArmError, controllers::kArmErrorCount> kWireOrder{
    ArmError::joint_position_limits_violation,
    ArmError::cartesian_position_limits_violation,
    ArmError::self_collision_avoidance_violation,
    ArmError::joint_velocity_violation,
    ArmError::cartesian_velocity_violation,
    ArmError::force_control_safety_violation,
    ArmError::joint_reflex,
    ArmError::cartesian_reflex,
    ArmError::max_goal_pose_deviation_violation,
    ArmError::max_path_pose_deviation_violation,
    ArmError::cartesian_velocity_profile_safety_violation,
    ArmError::joint_position_motion_generator_start_pose_invalid,
    ArmError::joint_motion_generator_position_limits_violation,
    ArmError::joint_motion_generator_velocity_limits_violation,
    ArmError::joint_motion_generator_velocity_discontinuity,
    ArmError::joint_motion_generator_acceleration_discontinuity,
    ArmError::cartesian_position_motion_generator_start_pose_invalid,
    ArmError::cartesian_motion_generator_elbow_limit_violation,
    ArmError::cartesian_motion_generator_velocity_limits_violation,
    ArmError::cartesian_motion_generator_velocity_discontinuity,
    ArmError::cartesian_motion_generator_acceleration_discontinuity,
    ArmError::cartesian_motion_generator_elbow_sign_inconsistent,
    ArmError::cartesian_motion_generator_start_elbow_invalid,
    ArmError::force_controller_desired_force_tolerance_violation,
    ArmError::start_elbow_sign_inconsistent,
    ArmError::communication_constraints_violation,
    ArmError::power_limit_violation,
    ArmError::cartesian_motion_generator_joint_position_limits_violation,
    ArmError::cartesian_motion_generator_joint_velocity_limits_violation,
    ArmError::cartesian_motion_generator_joint_velocity_discontinuity,
    ArmError::cartesian_motion_generator_joint_acceleration_discontinuity,
    ArmError::cartesian_position_motion_generator_invalid_frame,
    ArmError::controller_torque_discontinuity,
    ArmError::joint_p2p_insufficient_torque_for_planning,
    ArmError::tau_j_range_violation,
    ArmError::instability_detected,
    ArmError::joint_move_in_wrong_direction,
    ArmError::cartesian_spline_motion_generator_violation,
    ArmError::joint_via_motion_generator_planning_joint_limit_violation,
    ArmError::base_acceleration_initialization_timeout,
    ArmError::base_acceleration_invalid_reading,
};

constexpr std::array<std::size_t, controllers::kArmErrorCount> invertWireOrder() {
  std::array<std::size_t, controllers::kArmErrorCount> index{};
  for (std::size_t i = 0; i < kWireOrder.size(); ++i) {
    index[static_cast<std::size_t>(kWireOrder[i])] = i;
  }
  return index;
}
constexpr std::array<std::size_t, controllers::kArmErrorCount> kWireIndex = invertWireOrder();

}  // namespace

Header decodeHeader(std::span<const std::uint8_t, kHeaderSize> bytes) noexcept {
  ByteReader r(std::span<const std::uint8_t>(bytes.data(), bytes.size()));
  Header h;
  h.command = r.u32();
  h.command_id = r.u32();
  h.size = r.u32();
  return h;
}

HeaderCheck checkRequestHeader(const Header& header) noexcept {
  if (header.command >= kCommandCount) return HeaderCheck::kUnknownCommand;
  if (header.size != kHeaderSize + kRequestPayload[header.command]) return HeaderCheck::kWrongSize;
  return HeaderCheck::kOk;
}

Framing frameRequest(std::span<const std::uint8_t> received) noexcept {
  Framing f;
  if (received.size() < kHeaderSize) return f;
  f.header = decodeHeader(received.first<kHeaderSize>());
  f.check = checkRequestHeader(f.header);
  if (f.check != HeaderCheck::kOk) {
    f.kind = Framing::Kind::kBad;
  } else if (received.size() >= f.header.size) {
    f.kind = Framing::Kind::kRequest;
  }
  return f;
}

ConnectRequest decodeConnect(Payload p) noexcept {
  ByteReader r(p);
  ConnectRequest c;
  c.version = r.u16();
  c.udp_port = r.u16();
  return c;
}

MoveRequest decodeMove(Payload p) noexcept {
  ByteReader r(p);
  MoveRequest m;
  m.controller_mode = r.u32();
  m.motion_generator_mode = r.u32();
  readArray(r, m.maximum_path_deviation);
  readArray(r, m.maximum_goal_pose_deviation);
  return m;
}

CollisionBehaviorRequest decodeCollisionBehavior(Payload p) noexcept {
  ByteReader r(p);
  CollisionBehaviorRequest c;
  readArray(r, c.lower_torque_acceleration);
  readArray(r, c.upper_torque_acceleration);
  readArray(r, c.lower_torque_nominal);
  readArray(r, c.upper_torque_nominal);
  readArray(r, c.lower_force_acceleration);
  readArray(r, c.upper_force_acceleration);
  readArray(r, c.lower_force_nominal);
  readArray(r, c.upper_force_nominal);
  return c;
}

GuidingModeRequest decodeGuidingMode(Payload p) noexcept {
  ByteReader r(p);
  GuidingModeRequest g;
  for (bool& b : g.guiding_mode) b = r.u8() != 0;
  g.nullspace = r.u8() != 0;
  return g;
}

LoadRequest decodeLoad(Payload p) noexcept {
  ByteReader r(p);
  LoadRequest l;
  l.m_load = r.f64();
  readArray(r, l.F_x_Cload);
  readArray(r, l.I_load);
  return l;
}

LoadModelLibraryRequest decodeLoadModelLibrary(Payload p) noexcept {
  ByteReader r(p);
  LoadModelLibraryRequest l;
  l.architecture = r.u8();
  l.system = r.u8();
  return l;
}

std::int32_t decodeInt32(Payload p) noexcept {
  ByteReader r(p);
  return r.i32();
}

void decodeDoubles(Payload p, std::span<double> out) noexcept {
  ByteReader r(p);
  for (double& v : out) v = r.f64();
}

std::size_t encodeResponse(Command command, std::uint32_t command_id,
                           std::span<const std::uint8_t> payload, std::span<std::uint8_t> out,
                           std::size_t tail_size) noexcept {
  const std::size_t size = kHeaderSize + payload.size();
  if (out.size() < size || tail_size > std::numeric_limits<std::uint32_t>::max() - size) return 0;
  ByteWriter w(out);
  w.u32(static_cast<std::uint32_t>(command));
  w.u32(command_id);
  w.u32(static_cast<std::uint32_t>(size + tail_size));
  if (!payload.empty()) std::memcpy(out.data() + kHeaderSize, payload.data(), payload.size());
  return size;
}

void encodeState(const WireState& s, std::span<std::uint8_t, kStateSize> out) noexcept {
  ByteWriter w(std::span<std::uint8_t>(out.data(), out.size()));
  w.u64(s.message_id);
  writeArray(w, s.O_T_EE);
  writeArray(w, s.O_T_EE_d);
  writeArray(w, s.F_T_EE);
  writeArray(w, s.EE_T_K);
  writeArray(w, s.F_T_NE);
  writeArray(w, s.NE_T_EE);
  w.f64(s.m_ee);
  writeArray(w, s.I_ee);
  writeArray(w, s.F_x_Cee);
  w.f64(s.m_load);
  writeArray(w, s.I_load);
  writeArray(w, s.F_x_Cload);
  writeArray(w, s.elbow);
  writeArray(w, s.elbow_d);
  writeArray(w, s.tau_J);
  writeArray(w, s.tau_J_d);
  writeArray(w, s.dtau_J);
  writeArray(w, s.q);
  writeArray(w, s.q_d);
  writeArray(w, s.dq);
  writeArray(w, s.dq_d);
  writeArray(w, s.ddq_d);
  writeArray(w, s.joint_contact);
  writeArray(w, s.cartesian_contact);
  writeArray(w, s.joint_collision);
  writeArray(w, s.cartesian_collision);
  writeArray(w, s.tau_ext_hat_filtered);
  writeArray(w, s.O_F_ext_hat_K);
  writeArray(w, s.K_F_ext_hat_K);
  writeArray(w, s.O_dP_EE_d);
  writeArray(w, s.O_ddP_O);
  writeArray(w, s.elbow_c);
  writeArray(w, s.delbow_c);
  writeArray(w, s.ddelbow_c);
  writeArray(w, s.O_T_EE_c);
  writeArray(w, s.O_dP_EE_c);
  writeArray(w, s.O_ddP_EE_c);
  writeArray(w, s.theta);
  writeArray(w, s.dtheta);
  w.u8(static_cast<std::uint8_t>(s.motion_generator_mode));
  w.u8(static_cast<std::uint8_t>(s.controller_mode));
  writeFlags(w, s.errors);
  writeFlags(w, s.reflex_reason);
  w.u8(static_cast<std::uint8_t>(s.robot_mode));
  w.f64(s.control_command_success_rate);
}

bool decodeCommand(std::span<const std::uint8_t> datagram, WireCommand& out) noexcept {
  if (datagram.size() != kCommandSize) return false;
  ByteReader r(datagram);
  out.message_id = r.u64();
  readArray(r, out.q_c);
  readArray(r, out.dq_c);
  readArray(r, out.O_T_EE_c);
  readArray(r, out.O_dP_EE_c);
  readArray(r, out.elbow_c);
  out.valid_elbow = r.u8() != 0;
  out.motion_generation_finished = r.u8() != 0;
  readArray(r, out.tau_J_d);
  return true;
}

std::size_t wireErrorIndex(controllers::ArmError error) noexcept {
  return kWireIndex[static_cast<std::size_t>(error)];
}

std::array<bool, controllers::kArmErrorCount> toWire(
    const controllers::ArmErrors& errors) noexcept {
  std::array<bool, controllers::kArmErrorCount> out{};
  for (std::size_t i = 0; i < kWireOrder.size(); ++i) out[i] = errors.test(kWireOrder[i]);
  return out;
}

}  // namespace hil::devices::fci
