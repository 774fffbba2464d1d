// Avatar arm control (paper, section "Avatar Arm Control"):
//
//   tau_a = tau_cmd + tau_init + tau_na + tau_ca                                  (eq. tau_a)
//   tau_cmd = J^T (-S Delta p - D (J dq))                                         (eq. tau_cmd)
//
// J is the zero Jacobian at the hand frame H, S and D the Cartesian stiffness and damping,
// Delta p the translation and rotation error between the current and the goal hand pose.
// tau_init is the same law toward a pose that fades linearly from where the arm was to the
// commanded pose over about 3 s; tau_na pulls the elbow toward a convenient pose in the null
// space of J; tau_ca is the Coriolis term. Gravity is not here: FCI adds it.
//
// The state machine (logged in transitions()):
//
//   kHold ----fresh command----> kInit --fade done--> kTeleop
//     ^  ^                        |                     |
//     |  +--------command stale---+---------------------+
//     |       (hold where the arm was when the last command arrived)
//     |
//   kRecovering <--recovery_delay-- kStopped <--reflex / user stop-- (any)
//     (arm back in idle/move: hold the pose it is in, then fade in again)
//
//  kHold      no (fresh) command: hold the pose captured on entry (a safe state).
//  kInit      fade from the held pose to the (moving) commanded pose over init_duration.
//  kTeleop    follow the commanded pose.
//  kStopped   the arm stopped in a reflex (or a user stop); report it to the operator side.
//  kRecovering after recovery_delay, ask once for automatic error recovery and wait.
//
// Stale commands. The operator sends a command every 1 ms cycle, so the avatar judges a command
// on its arrival: stale once nothing new has arrived for `stale_timeout` (20 ms, 20 missed link
// periods, the same number of missed packets after which FCI itself aborts a motion). A link's
// latency delays every message alike and leaves the arrivals 1 ms apart, so latency alone never
// reads as an outage; a real gap does after 20 ms. Random loss at the worst rate the bench
// soaks (50 %) has 20 in a row with probability 0.5^20 = 1e-6 per cycle, and a jitter of a few
// ms cannot open a 20 ms gap. The message's age (latency included) is bounded separately and
// generously (`max_command_age`): a link that delivers steadily but half a second late is not an
// outage, and is still not one to act on.
//
// The hold taken on a stale command is the measured hand pose of the last cycle in which a
// command arrived: where the arm was at the cut, not where it is when the cut is noticed (it
// moved on for 20 ms) nor the last commanded pose (which the arm trails by about v D/S plus
// the latency, 2 mm at 3 cm/s, and which may lie inside what the arm was pressing on). The arm
// overshoots that pose by what it travels in the 20 ms and is pulled back to it, so the drift
// after a cut is bounded by about v * 20 ms plus the spring's overshoot, and ends near zero.
//
// Bad input: a non-finite arm state or goal never reaches the torque; see
// AvatarArmOutput::input_fault.
//
// Real-time: step() is noexcept and allocation-free.
#pragma once

#include <cstdint>
#include <memory>
#include <string_view>

#include "controllers/arm_model.hpp"
#include "controllers/device_types.hpp"
#include "controllers/transition_log.hpp"
#include "controllers/types.hpp"

namespace hil::controllers {

struct AvatarArmConfig {
  /// S: translational [N/m] then rotational [Nm/rad] stiffness of the hand-frame spring.
  Vector6d stiffness{(Vector6d() << 800, 800, 800, 40, 40, 40).finished()};
  /// D: damping [N s/m, Nm s/rad]; 2 sqrt(S) (critical for a unit apparent mass) by default.
  Vector6d damping{(Vector6d() << 56.6, 56.6, 56.6, 12.6, 12.6, 12.6).finished()};
  double init_duration{3.0};  ///< [s] fade from the held pose to the command
  /// [s] no new command arrived for this long: the command is stale (20 periods of the 1 kHz
  /// link; judged on arrival, see above)
  double stale_timeout{0.02};
  double max_command_age{0.5};  ///< [s] a command sent longer ago than this is stale too
  double recovery_delay{0.5};   ///< [s] from the reflex to the recovery request (operator told)
  double recovery_retry{2.0};   ///< [s] ask again if the arm is still stopped after this
  /// Convenient joint pose for the null-space pull: elbow slightly stretched out [rad].
  Vector7d q_nullspace{(Vector7d() << 0.0, -0.3, 0.0, -1.8, 0.0, 1.6, 0.785).finished()};
  double nullspace_stiffness{5.0};  ///< [Nm/rad]
  double nullspace_damping{1.0};    ///< [Nm s/rad]
  /// lambda of the damped pseudo-inverse in the null-space projector. The hand feels a leak of
  /// about lambda^2 / sigma_min^2 of the elbow pull; 0.01 keeps it under 1 % for the Panda's
  /// working poses while staying finite at a singularity.
  double singularity_damping{0.01};
};

enum class AvatarArmMode : std::uint8_t { kHold, kInit, kTeleop, kStopped, kRecovering };
[[nodiscard]] std::string_view toString(AvatarArmMode mode) noexcept;

/// The operator's command as the avatar station has it this cycle.
struct AvatarArmCommandInput {
  bool received{false};       ///< any command has arrived since start
  double age{0.0};            ///< [s] since the newest command was sent (link latency included)
  double since_arrival{0.0};  ///< [s] since the newest command arrived (0: this cycle)
  Isometry3d X_OH_goal{Isometry3d::Identity()};  ///< goal hand pose in the arm base O
};

/// Real-time. Whether `input` is a command to act on: received, arrived within stale_timeout
/// and sent within max_command_age (the goal's finiteness is the controller's own check). The
/// station asks the same of the hand command that came with it.
[[nodiscard]] bool commandFresh(const AvatarArmConfig& config,
                                const AvatarArmCommandInput& input) noexcept;

/// The terms of eq. tau_a as one cycle computed them (the signals avatar/<side>/ctrl/*):
/// tau_a = tau_cmd + tau_init + tau_na + tau_ca. tau_cmd is the spring in kTeleop, tau_init the
/// same law toward the fading pose in kHold and kInit; all zero while stopped.
struct AvatarArmTerms {
  Vector7d tau_cmd{Vector7d::Zero()};   ///< [Nm]
  Vector7d tau_init{Vector7d::Zero()};  ///< [Nm]
  Vector7d tau_na{Vector7d::Zero()};    ///< null-space pull [Nm]
  Vector7d tau_ca{Vector7d::Zero()};    ///< Coriolis [Nm]
};

struct AvatarArmOutput {
  ArmCommand command;  ///< tau_a, to the arm (gravity excluded)
  AvatarArmMode mode{AvatarArmMode::kHold};
  bool request_recovery{false};  ///< this cycle: call the arm's automatic error recovery
  bool stopped{false};           ///< the arm is stopped (reflex / user stop): tell the operator
  /// This cycle's input was not finite: a NaN/inf arm state gives a zero torque command (the
  /// device's gravity compensation holds the arm), a NaN/inf goal counts as no command (hold).
  bool input_fault{false};
  double init_progress{0.0};  ///< fade s in [0, 1] (1 outside kInit once teleoperating)
  Isometry3d X_OH_d{Isometry3d::Identity()};  ///< the spring's equilibrium this cycle
  Isometry3d X_OH{Isometry3d::Identity()};    ///< measured hand pose
  AvatarArmTerms terms;
};

class AvatarArmController {
 public:
  /// @param model the avatar arm's model (not null; shared, the controller makes its own data)
  /// @param hand_link the common hand frame's link on the model's chain
  /// @throws ModelError if hand_link is not on the chain (construction is off the loop).
  AvatarArmController(std::shared_ptr<const ArmModel> model, std::string_view hand_link,
                      AvatarArmConfig config = {});

  /// Real-time. One 1 kHz cycle.
  const AvatarArmOutput& step(const ArmState& state, const AvatarArmCommandInput& input) noexcept;

  [[nodiscard]] AvatarArmMode mode() const noexcept { return out_.mode; }
  [[nodiscard]] const TransitionLog& transitions() const noexcept { return log_; }
  [[nodiscard]] const AvatarArmConfig& config() const noexcept { return config_; }
  [[nodiscard]] const ArmModel& model() const noexcept { return *model_; }

 private:
  void enter(AvatarArmMode to, TimeNs now, const char* reason) noexcept;

  std::shared_ptr<const ArmModel> model_;
  ArmData data_;  // this controller's workspace for model_
  FrameId hand_;
  AvatarArmConfig config_;
  AvatarArmOutput out_;
  TransitionLog log_;
  Isometry3d X_OH_hold_{Isometry3d::Identity()};     // kHold's equilibrium
  Isometry3d X_OH_start_{Isometry3d::Identity()};    // kInit's starting pose
  Isometry3d X_OH_arrival_{Isometry3d::Identity()};  // measured when the last command arrived
  bool have_arrival_{false};
  TimeNs mode_since_{0};
  TimeNs last_request_{0};
  bool first_step_{true};
  Jacobian O_J_H_;
};

}  // namespace hil::controllers
