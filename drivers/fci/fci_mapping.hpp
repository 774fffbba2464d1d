// franka::RobotState -> ArmState, field by field, without including libfranka: the functions
// are templates over the state, error and mode types, so they compile against libfranka 0.9's
// headers (the real driver) and against the API-shaped test shim alike, and a field that one
// of them lacks or names differently is a compile error, not a silent zero.
//
// What is mapped (libfranka name -> ArmState name; same unit, frame and sign on both sides):
//   q, dq [rad, rad/s], tau_J, dtau_J, tau_J_d [Nm, Nm/s, Nm],
//   tau_ext_hat_filtered [Nm]                                   copied element by element
//   O_T_EE [16, column-major, m]                                copied (same layout)
//   O_F_ext_hat_K, K_F_ext_hat_K [N, N, N, Nm, Nm, Nm]           copied (libfranka's sign: the
//                                                                force exerted by the robot)
//   joint_contact, cartesian_contact, joint_collision,
//   cartesian_collision                                         libfranka stores a double per
//                                                                axis ("which contact level is
//                                                                activated", 0 when none): any
//                                                                non-zero value is true
//   current_errors, last_motion_errors (franka::Errors)         each of the 41 flags by name
//                                                                (kFrankaErrorNames below)
//   control_command_success_rate [0, 1]                         copied
//   robot_mode (franka::RobotMode)                              enumerator by name
//   time (franka::Duration, ms)                                 toMSec() * 1e6 -> ns
// Not mapped, because no controller of this bench reads them: q_d, dq_d, ddq_d, theta, dtheta,
// the elbow and the desired/commanded Cartesian fields, F_T_EE/NE_T_EE/EE_T_K and the load
// parameters, O_ddP_O.
//
// Real-time: noexcept, no allocation, no branches on the heap.
#pragma once

#include <cstddef>
#include <cstdint>

#include "controllers/device_types.hpp"

namespace hil::drivers::fci {

/// The 41 flags of franka::Errors (libfranka 0.9.2), in libfranka's order, which is also
/// controllers::ArmError's order. X(name) for each.
#define HIL_FRANKA_ERROR_FLAGS(X)                                \
  X(joint_position_limits_violation)                             \
  X(cartesian_position_limits_violation)                         \
  X(self_collision_avoidance_violation)                          \
  X(joint_velocity_violation)                                    \
  X(cartesian_velocity_violation)                                \
  X(force_control_safety_violation)                              \
  X(joint_reflex)                                                \
  X(cartesian_reflex)                                            \
  X(max_goal_pose_deviation_violation)                           \
  X(max_path_pose_deviation_violation)                           \
  X(cartesian_velocity_profile_safety_violation)                 \
  X(joint_position_motion_generator_start_pose_invalid)          \
  X(joint_motion_generator_position_limits_violation)            \
  X(joint_motion_generator_velocity_limits_violation)            \
  X(joint_motion_generator_velocity_discontinuity)               \
  X(joint_motion_generator_acceleration_discontinuity)           \
  X(cartesian_position_motion_generator_start_pose_invalid)      \
  X(cartesian_motion_generator_elbow_limit_violation)            \
  X(cartesian_motion_generator_velocity_limits_violation)        \
  X(cartesian_motion_generator_velocity_discontinuity)           \
  X(cartesian_motion_generator_acceleration_discontinuity)       \
  X(cartesian_motion_generator_elbow_sign_inconsistent)          \
  X(cartesian_motion_generator_start_elbow_invalid)              \
  X(cartesian_motion_generator_joint_position_limits_violation)  \
  X(cartesian_motion_generator_joint_velocity_limits_violation)  \
  X(cartesian_motion_generator_joint_velocity_discontinuity)     \
  X(cartesian_motion_generator_joint_acceleration_discontinuity) \
  X(cartesian_position_motion_generator_invalid_frame)           \
  X(force_controller_desired_force_tolerance_violation)          \
  X(controller_torque_discontinuity)                             \
  X(start_elbow_sign_inconsistent)                               \
  X(communication_constraints_violation)                         \
  X(power_limit_violation)                                       \
  X(joint_p2p_insufficient_torque_for_planning)                  \
  X(tau_j_range_violation)                                       \
  X(instability_detected)                                        \
  X(joint_move_in_wrong_direction)                               \
  X(cartesian_spline_motion_generator_violation)                 \
  X(joint_via_motion_generator_planning_joint_limit_violation)   \
  X(base_acceleration_initialization_timeout)                    \
  X(base_acceleration_invalid_reading)

/// franka::Errors -> ArmErrors, flag by flag by name (Errors exposes each as a const bool&).
template <typename FrankaErrors>
void toArmErrors(const FrankaErrors& errors, controllers::ArmErrors& out) noexcept {
  out.clear();
#define HIL_FCI_MAP_FLAG(name) out.set(controllers::ArmError::name, static_cast<bool>(errors.name));
  HIL_FRANKA_ERROR_FLAGS(HIL_FCI_MAP_FLAG)
#undef HIL_FCI_MAP_FLAG
}

/// franka::RobotMode -> RobotMode, by enumerator name.
template <typename FrankaMode>
[[nodiscard]] controllers::RobotMode toRobotMode(FrankaMode mode) noexcept {
  using controllers::RobotMode;
  switch (mode) {
    case FrankaMode::kOther: return RobotMode::kOther;
    case FrankaMode::kIdle: return RobotMode::kIdle;
    case FrankaMode::kMove: return RobotMode::kMove;
    case FrankaMode::kGuiding: return RobotMode::kGuiding;
    case FrankaMode::kReflex: return RobotMode::kReflex;
    case FrankaMode::kUserStopped: return RobotMode::kUserStopped;
    case FrankaMode::kAutomaticErrorRecovery: return RobotMode::kAutomaticErrorRecovery;
  }
  return RobotMode::kOther;  // a mode a newer libfranka adds: not one we can control in
}

namespace detail {
template <typename Src, typename Dst>
void copyArray(const Src& src, Dst& dst) noexcept {
  static_assert(std::tuple_size_v<Src> == std::tuple_size_v<Dst>, "field sizes differ");
  for (std::size_t i = 0; i < dst.size(); ++i) dst[i] = src[i];
}
template <typename Src, typename Dst>
void nonZeroToBool(const Src& src, Dst& dst) noexcept {
  static_assert(std::tuple_size_v<Src> == std::tuple_size_v<Dst>, "field sizes differ");
  for (std::size_t i = 0; i < dst.size(); ++i) dst[i] = src[i] != 0.0;
}
}  // namespace detail

/// franka::RobotState -> ArmState (see the table at the top of this file).
template <typename FrankaRobotState>
void toArmState(const FrankaRobotState& s, controllers::ArmState& out) noexcept {
  detail::copyArray(s.q, out.q);
  detail::copyArray(s.dq, out.dq);
  detail::copyArray(s.tau_J, out.tau_J);
  detail::copyArray(s.dtau_J, out.dtau_J);
  detail::copyArray(s.tau_J_d, out.tau_J_d);
  detail::copyArray(s.tau_ext_hat_filtered, out.tau_ext_hat_filtered);
  detail::copyArray(s.O_T_EE, out.O_T_EE);
  detail::copyArray(s.O_F_ext_hat_K, out.O_F_ext_hat_K);
  detail::copyArray(s.K_F_ext_hat_K, out.K_F_ext_hat_K);
  detail::nonZeroToBool(s.joint_contact, out.joint_contact);
  detail::nonZeroToBool(s.cartesian_contact, out.cartesian_contact);
  detail::nonZeroToBool(s.joint_collision, out.joint_collision);
  detail::nonZeroToBool(s.cartesian_collision, out.cartesian_collision);
  toArmErrors(s.current_errors, out.current_errors);
  toArmErrors(s.last_motion_errors, out.last_motion_errors);
  out.control_command_success_rate = s.control_command_success_rate;
  out.robot_mode = toRobotMode(s.robot_mode);
  out.time = static_cast<controllers::TimeNs>(s.time.toMSec()) * 1'000'000;
}

}  // namespace hil::drivers::fci
