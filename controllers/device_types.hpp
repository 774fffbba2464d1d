// State and command value types that cross the seam between devices and controllers.
//
// Drivers (real or simulated) fill these; controllers read them and fill the commands. They live
// here, beside the controllers, because controllers may depend on nothing but Eigen, KDL and
// urdfdom, while drivers may depend on controllers' value types (DESIGN.md). Every type is
// fixed-size and trivially copyable, so a loop step copies them without touching the heap.
//
// The arm types follow libfranka 0.9's franka::RobotState and franka::Torques field for field
// where they overlap (names, frames, units, signs), so the FCI driver maps them by copying.
// Poses are 4x4 homogeneous transforms in column-major order (translation in elements 12..14),
// exactly as libfranka stores them.
#pragma once

#include <array>
#include <bitset>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace hil::controllers {

/// Device time stamp [ns]: strictly increasing, from the device's own clock (simulated time in
/// simulation). libfranka's RobotState::time counts ms; we keep ns so 500 Hz and 1 kHz devices
/// and the bench clock share one integer time base without rounding.
using TimeNs = std::int64_t;

inline constexpr TimeNs kNsPerSecond = 1'000'000'000;
[[nodiscard]] constexpr double toSeconds(TimeNs t) noexcept {
  return static_cast<double>(t) * 1e-9;
}

// ---------------------------------------------------------------------------------------------
// Arm (Franka Panda, FCI semantics)

/// franka::RobotMode.
enum class RobotMode : std::uint8_t {
  kOther,
  kIdle,
  kMove,
  kGuiding,
  kReflex,
  kUserStopped,
  kAutomaticErrorRecovery,
};

[[nodiscard]] constexpr std::string_view toString(RobotMode mode) noexcept {
  switch (mode) {
    case RobotMode::kOther: return "other";
    case RobotMode::kIdle: return "idle";
    case RobotMode::kMove: return "move";
    case RobotMode::kGuiding: return "guiding";
    case RobotMode::kReflex: return "reflex";
    case RobotMode::kUserStopped: return "user_stopped";
    case RobotMode::kAutomaticErrorRecovery: return "automatic_error_recovery";
  }
  return "?";
}

/// The 41 flags of franka::Errors, in libfranka's order.
enum class ArmError : std::uint8_t {
  joint_position_limits_violation,
  cartesian_position_limits_violation,
  self_collision_avoidance_violation,
  joint_velocity_violation,
  cartesian_velocity_violation,
  force_control_safety_violation,
  joint_reflex,
  cartesian_reflex,
  max_goal_pose_deviation_violation,
  max_path_pose_deviation_violation,
  cartesian_velocity_profile_safety_violation,
  joint_position_motion_generator_start_pose_invalid,
  joint_motion_generator_position_limits_violation,
  joint_motion_generator_velocity_limits_violation,
  joint_motion_generator_velocity_discontinuity,
  joint_motion_generator_acceleration_discontinuity,
  cartesian_position_motion_generator_start_pose_invalid,
  cartesian_motion_generator_elbow_limit_violation,
  cartesian_motion_generator_velocity_limits_violation,
  cartesian_motion_generator_velocity_discontinuity,
  cartesian_motion_generator_acceleration_discontinuity,
  cartesian_motion_generator_elbow_sign_inconsistent,
  cartesian_motion_generator_start_elbow_invalid,
  cartesian_motion_generator_joint_position_limits_violation,
  cartesian_motion_generator_joint_velocity_limits_violation,
  cartesian_motion_generator_joint_velocity_discontinuity,
  cartesian_motion_generator_joint_acceleration_discontinuity,
  cartesian_position_motion_generator_invalid_frame,
  force_controller_desired_force_tolerance_violation,
  controller_torque_discontinuity,
  start_elbow_sign_inconsistent,
  communication_constraints_violation,
  power_limit_violation,
  joint_p2p_insufficient_torque_for_planning,
  tau_j_range_violation,
  instability_detected,
  joint_move_in_wrong_direction,
  cartesian_spline_motion_generator_violation,
  joint_via_motion_generator_planning_joint_limit_violation,
  base_acceleration_initialization_timeout,
  base_acceleration_invalid_reading,
};
inline constexpr std::size_t kArmErrorCount = 41;
static_assert(static_cast<std::size_t>(ArmError::base_acceleration_invalid_reading) + 1 ==
              kArmErrorCount);

/// Name of a flag as libfranka prints it (franka::Errors to string).
[[nodiscard]] std::string_view toString(ArmError error) noexcept;

/// franka::Errors: a set of ArmError flags. Converts to true when any flag is set.
class ArmErrors {
 public:
  constexpr ArmErrors() noexcept = default;
  void set(ArmError e, bool value = true) noexcept { bits_.set(index(e), value); }
  [[nodiscard]] bool test(ArmError e) const noexcept { return bits_.test(index(e)); }
  [[nodiscard]] bool any() const noexcept { return bits_.any(); }
  explicit operator bool() const noexcept { return any(); }
  void clear() noexcept { bits_.reset(); }
  [[nodiscard]] std::size_t count() const noexcept { return bits_.count(); }
  friend bool operator==(const ArmErrors&, const ArmErrors&) = default;

 private:
  static constexpr std::size_t index(ArmError e) noexcept { return static_cast<std::size_t>(e); }
  std::bitset<kArmErrorCount> bits_;
};

/// Snapshot of one arm, one cycle. Names and meanings follow franka::RobotState.
struct ArmState {
  std::array<double, 7> q{};                     ///< measured joint position [rad]
  std::array<double, 7> dq{};                    ///< measured joint velocity [rad/s]
  std::array<double, 7> tau_J{};                 ///< measured link-side joint torque [Nm]
  std::array<double, 7> dtau_J{};                ///< derivative of tau_J [Nm/s]
  std::array<double, 7> tau_J_d{};               ///< last desired torque, without gravity [Nm]
  std::array<double, 7> tau_ext_hat_filtered{};  ///< filtered external torque estimate [Nm]
  /// Pose of the end effector EE in the base O, column-major 4x4.
  std::array<double, 16> O_T_EE{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  /// External wrench on the stiffness frame K, expressed in O [N, N, N, Nm, Nm, Nm]; the force
  /// exerted *by* the robot on the environment is positive (libfranka's sign).
  std::array<double, 6> O_F_ext_hat_K{};
  /// The same wrench expressed in K [N, N, N, Nm, Nm, Nm].
  std::array<double, 6> K_F_ext_hat_K{};
  std::array<bool, 7> joint_contact{};        ///< |tau_ext| above the lower (contact) threshold
  std::array<bool, 6> cartesian_contact{};    ///< |F_ext| above the lower (contact) threshold
  std::array<bool, 7> joint_collision{};      ///< above the upper threshold; latches until reset
  std::array<bool, 6> cartesian_collision{};  ///< above the upper threshold; latches until reset
  ArmErrors current_errors;                   ///< errors active now
  ArmErrors last_motion_errors;               ///< errors that aborted the last motion
  double control_command_success_rate{0.0};   ///< fraction of the last 100 commands received
  RobotMode robot_mode{RobotMode::kUserStopped};  ///< libfranka's default
  TimeNs time{0};                                 ///< device clock [ns], strictly increasing
};

/// franka::Torques: the commanded joint torque for one cycle.
struct ArmCommand {
  /// Desired link-side torque [Nm], *without* gravity and friction: the device adds those,
  /// as FCI does (tau_c = tau_d + tau_f + tau_g).
  std::array<double, 7> tau_J{};
  bool motion_finished{false};  ///< ends the control loop (franka::MotionFinished)
};

/// setCollisionBehavior in its 4-array form (acceleration and nominal phases share values).
/// Between lower and upper a contact is flagged; above upper the arm stops in a reflex.
struct CollisionThresholds {
  std::array<double, 7> lower_torque{20, 20, 18, 18, 16, 14, 12};  ///< [Nm] contact
  std::array<double, 7> upper_torque{20, 20, 18, 18, 16, 14, 12};  ///< [Nm] reflex
  std::array<double, 6> lower_force{20, 20, 20, 25, 25, 25};       ///< [N, N, N, Nm, Nm, Nm]
  std::array<double, 6> upper_force{20, 20, 20, 25, 25, 25};       ///< [N, N, N, Nm, Nm, Nm]
};

// ---------------------------------------------------------------------------------------------
// Hand (Schunk SVH: 9 channels, Schunk SIH: 5 channels)

inline constexpr std::size_t kMaxHandChannels = 9;

struct HandState {
  std::array<double, kMaxHandChannels> position{};  ///< channel position [rad] from its soft stop
  std::array<double, kMaxHandChannels> current{};   ///< motor current [A], signed
  std::uint8_t channel_count{0};                    ///< channels in use (9 SVH, 5 SIH)
  bool homed{false};                                ///< channels referenced (SVH homing done)
  TimeNs time{0};                                   ///< device clock [ns]
};

struct HandCommand {
  std::array<double, kMaxHandChannels> position_d{};  ///< desired channel position [rad]
};

// ---------------------------------------------------------------------------------------------
// Glove (SenseGlove DK1: 4 angles per finger, one brake per finger)

inline constexpr std::size_t kFingers = 5;  ///< thumb, index, middle, ring, pinky
inline constexpr std::size_t kGloveJointsPerFinger = 4;
inline constexpr std::size_t kGloveJoints = kFingers * kGloveJointsPerFinger;

struct GloveState {
  /// Finger joint angles [rad], finger-major, proximal to distal: index f*4 + j
  /// (SGCore's sensorAngles[f][j]).
  std::array<double, kGloveJoints> angle{};
  std::array<bool, kFingers> brake_engaged{};  ///< brakes as the glove reports them
  TimeNs time{0};                              ///< device clock [ns]
};

struct GloveCommand {
  std::array<bool, kFingers> brake{};  ///< engage the finger's brake (resists flexion only)
};

// ---------------------------------------------------------------------------------------------
// Force/torque sensor (OnRobot HEX-E, ATI Net F/T RDT)

/// One wrench sample in the sensor frame S, as the sensor reports it (bias not removed).
struct WrenchSample {
  std::array<double, 6> S_F{};  ///< [Fx, Fy, Fz, Tx, Ty, Tz] in S [N, N, N, Nm, Nm, Nm]
  std::uint32_t sequence{0};    ///< sample counter (RDT sequence), to detect gaps
  TimeNs time{0};               ///< device clock [ns] at sampling
};

}  // namespace hil::controllers
