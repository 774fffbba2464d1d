// STAND-IN FOR LIBFRANKA, FOR TESTS ONLY. libfranka is not in Debian and cannot be installed on
// the machines this bench is developed and tested on, so the tests compile the FCI driver
// against this header set instead. It declares the subset of libfranka 0.9's API that
// drivers/fci uses, with libfranka's namespaces, names, signatures, field names and types
// (checked against include/franka/*.h of libfranka 0.9.x), and nothing else. It carries
// libfranka's C++ API, not FCI's wire format: behind it is a test double backed by the
// bench's simulated Panda (tests/support/franka_shim/franka_shim.cpp). It is on the include
// path of the tests that use it only, never of the real build.
#pragma once

#include <array>
#include <string>

namespace franka {

/// The error flags of a franka::Robot (libfranka 0.9.2: 41 of them), each a const bool&.
struct Errors {
 private:
  std::array<bool, 41> errors_{};

 public:
  Errors();
  Errors(const Errors& other);
  Errors& operator=(Errors other);
  Errors(const std::array<bool, 41>& errors);  // NOLINT(google-explicit-constructor): as libfranka
  explicit operator bool() const noexcept;
  /// "[name, name, ...]" of the flags that are set.
  explicit operator std::string() const;

  const bool& joint_position_limits_violation;
  const bool& cartesian_position_limits_violation;
  const bool& self_collision_avoidance_violation;
  const bool& joint_velocity_violation;
  const bool& cartesian_velocity_violation;
  const bool& force_control_safety_violation;
  const bool& joint_reflex;
  const bool& cartesian_reflex;
  const bool& max_goal_pose_deviation_violation;
  const bool& max_path_pose_deviation_violation;
  const bool& cartesian_velocity_profile_safety_violation;
  const bool& joint_position_motion_generator_start_pose_invalid;
  const bool& joint_motion_generator_position_limits_violation;
  const bool& joint_motion_generator_velocity_limits_violation;
  const bool& joint_motion_generator_velocity_discontinuity;
  const bool& joint_motion_generator_acceleration_discontinuity;
  const bool& cartesian_position_motion_generator_start_pose_invalid;
  const bool& cartesian_motion_generator_elbow_limit_violation;
  const bool& cartesian_motion_generator_velocity_limits_violation;
  const bool& cartesian_motion_generator_velocity_discontinuity;
  const bool& cartesian_motion_generator_acceleration_discontinuity;
  const bool& cartesian_motion_generator_elbow_sign_inconsistent;
  const bool& cartesian_motion_generator_start_elbow_invalid;
  const bool& cartesian_motion_generator_joint_position_limits_violation;
  const bool& cartesian_motion_generator_joint_velocity_limits_violation;
  const bool& cartesian_motion_generator_joint_velocity_discontinuity;
  const bool& cartesian_motion_generator_joint_acceleration_discontinuity;
  const bool& cartesian_position_motion_generator_invalid_frame;
  const bool& force_controller_desired_force_tolerance_violation;
  const bool& controller_torque_discontinuity;
  const bool& start_elbow_sign_inconsistent;
  const bool& communication_constraints_violation;
  const bool& power_limit_violation;
  const bool& joint_p2p_insufficient_torque_for_planning;
  const bool& tau_j_range_violation;
  const bool& instability_detected;
  const bool& joint_move_in_wrong_direction;
  const bool& cartesian_spline_motion_generator_violation;
  const bool& joint_via_motion_generator_planning_joint_limit_violation;
  const bool& base_acceleration_initialization_timeout;
  const bool& base_acceleration_invalid_reading;
};

}  // namespace franka
