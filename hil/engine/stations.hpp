// One side (left or right) of the operator station and of the avatar robot: the devices behind
// the driver interfaces, the paper's controllers, and the messages between the two (paper,
// Fig. "Control System overview"). The devices are simulated or real; the station code and
// the controllers are the same objects either way, since they only see drivers::Arm & co.
//
// Per 1 kHz cycle (the engine calls step() in lockstep with the physics):
//   operator:  read arm, wrist F/T, glove -> newest avatar message (if fresh) ->
//              OperatorArmController (eq. tau_o) -> torque-rate limit -> write arm;
//              glove -> hand command (hand mapping); avatar finger currents -> haptic brakes ->
//              write glove; send hand pose X_RH_d and hand command up.
//   avatar:    read arm, wrist F/T, hand -> newest operator message -> AvatarArmController
//              (eq. tau_a; stale commands are no commands) -> torque-rate limit -> write arm,
//              automatic error recovery when the controller asks; F/T: remove bias and the
//              hand's weight (calibration), move to H; hand: write the commanded channels at the
//              hand's rate; send wrench in H, q, finger currents and arm status down.
//
// Safe state: a device that reports kDisconnected (or a bad status) is not used: no wrist force
// means no tau_cmd (the arm only carries itself), no avatar data means no feedback torque, no
// glove means no new hand command (the avatar hand holds), an arm that cannot be read is not
// written (FCI then stops it). A message is stale when nothing newer has arrived for
// `stale_timeout` (20 ms: 20 periods of the 1 kHz link, judged on arrival so that latency is
// not an outage) or when it was sent more than the maximum age ago; stale data is ignored.
//
// Real-time: step() is noexcept and allocation-free.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "controllers/arm_model.hpp"
#include "controllers/avatar_arm_controller.hpp"
#include "controllers/device_types.hpp"
#include "controllers/ft_calibration.hpp"
#include "controllers/hand_mapping.hpp"
#include "controllers/operator_arm_controller.hpp"
#include "controllers/vr_controller.hpp"
#include "drivers/arm.hpp"
#include "drivers/ft_sensor.hpp"
#include "drivers/glove.hpp"
#include "drivers/hand.hpp"
#include "hil/link/messages.hpp"

namespace hil::engine {

using controllers::TimeNs;

/// Freshness bookkeeping of a sampled input (F/T sensor, glove, hand).
struct SampleWatch {
  std::uint32_t last_sequence{0};
  TimeNs last_change{-1};  ///< [ns] when the sample last changed; -1 never
};

struct OperatorSideConfig {
  controllers::OperatorArmConfig arm;           ///< includes the wrist calibration and X_RO, X_RA
  std::string sensor_link;                      ///< e.g. "right_ft_sensor_frame"
  std::string hand_link;                        ///< e.g. "right_hand_frame"
  std::string avatar_hand_link;                 ///< the avatar side's hand frame
  controllers::HandMappingConfig hand_mapping;  ///< glove -> the avatar hand of this side
  /// [s] nothing new from the avatar for this long (on arrival): its data is not rendered.
  /// The avatar's own stale_timeout (bench_build copies it).
  double stale_timeout{0.02};
  double max_data_age{0.5};  ///< [s] avatar data sent longer ago than this is not rendered
  double ft_timeout{0.01};   ///< [s] no new F/T sample for this long: sensor not valid
  /// The glove brakes from the avatar's finger currents; off, they stay released (the paper's
  /// user study without haptic feedback).
  bool hand_feedback{true};
  /// Rate-limit against the torque the arm reports it received last cycle (its tau_J_d; zero
  /// outside a motion) instead of the last one written. For self-clocked arms, where a written
  /// torque may not reach the robot (a motion's start, a lost packet), so that the limit is
  /// the one FCI applies. Bench-clocked arms get every write, and keep the written one.
  bool rate_limit_from_state{false};
  /// The user study's mode 3: a VR controller (setVrInput) commands this side instead of the
  /// arm and glove, which are neither written nor rendered to (the arm stays idle on its
  /// brakes). vr_open and vr_closed are the hand's two defined poses.
  bool vr_controller{false};
  controllers::HandCommand vr_open, vr_closed;
};

/// What one operator cycle did (for signals and criteria).
struct OperatorCycle {
  bool arm_ok{false};
  controllers::ArmState arm;
  controllers::ArmCommand command;  ///< as written (after the rate limit)
  bool ft_ok{false};
  controllers::WrenchSample ft;
  bool glove_ok{false};
  controllers::GloveState glove;
  controllers::GloveCommand brakes;
  bool avatar_fresh{false};  ///< a down message arrived within stale_timeout, not too old
  bool rendering{false};     ///< the avatar wrench went into tau_h this cycle
  controllers::Vector6d H_F_avatar{controllers::Vector6d::Zero()};  ///< as received, in H
  double down_age{0.0};                 ///< [s] age of the newest down message (inf if none yet)
  double down_since_arrival{0.0};       ///< [s] since it arrived (inf if none yet)
  controllers::OperatorArmTerms terms;  ///< of the controller's last step (arm_ok cycles)
  bool vr_following{false};             ///< VR controller: the clutch is engaged
  bool vr_closed{false};                ///< VR controller: the hand's closed pose is chosen
};

class OperatorSideStation {
 public:
  /// Not real-time. `glove` may be null (no glove on this side). The models are shared (the
  /// avatar's with the avatar side's station); the controller makes its own data.
  OperatorSideStation(drivers::Arm& arm, drivers::FtSensor& ft, drivers::Glove* glove,
                      std::shared_ptr<const controllers::ArmModel> operator_model,
                      std::shared_ptr<const controllers::ArmModel> avatar_model,
                      OperatorSideConfig config);

  /// Real-time. One cycle at `now`; `down` the newest message the link delivered this cycle,
  /// if any. Fills `up` (the message to send) and returns whether it should be sent.
  bool step(TimeNs now, const std::optional<link::DownMessage>& down, link::UpMessage& up) noexcept;

  /// Real-time. The VR controller's newest sample (config().vr_controller), used from the
  /// next step(); called by the loop that steps this station.
  void setVrInput(const controllers::VrControllerInput& in) noexcept { vr_in_ = in; }

  [[nodiscard]] const OperatorCycle& cycle() const noexcept { return cycle_; }
  [[nodiscard]] const controllers::OperatorArmOutput& output() const noexcept { return *out_; }
  [[nodiscard]] const OperatorSideConfig& config() const noexcept { return config_; }
  [[nodiscard]] const controllers::HandCommand& handCommand() const noexcept { return hand_; }

 private:
  drivers::Arm& arm_;
  drivers::FtSensor& ft_;
  drivers::Glove* glove_;
  OperatorSideConfig config_;
  controllers::OperatorArmController controller_;
  controllers::HandMapping mapping_;
  controllers::HapticBrakes brakes_;
  const controllers::OperatorArmOutput* out_;
  controllers::OperatorArmOutput idle_out_;
  OperatorCycle cycle_;
  SampleWatch ft_watch_;
  std::optional<link::DownMessage> down_;
  TimeNs down_arrived_{0};  ///< [ns] when down_ arrived
  controllers::Vector7d tau_last_{controllers::Vector7d::Zero()};
  controllers::HandCommand hand_;
  bool hand_valid_{false};
  std::uint32_t seq_{0};
  // Mode 3: the controller, its input, and the avatar's model for the pose it starts from.
  bool stepVr(TimeNs now, link::UpMessage& up) noexcept;
  controllers::VrController vr_;
  controllers::VrControllerInput vr_in_;
  std::shared_ptr<const controllers::ArmModel> avatar_model_;
  std::optional<controllers::ArmData> avatar_data_;
  controllers::FrameId avatar_hand_frame_{};
};

struct AvatarSideConfig {
  controllers::AvatarArmConfig arm;
  std::string sensor_link;  ///< e.g. "right_ft_sensor_frame"
  std::string hand_link;    ///< e.g. "right_hand_frame"
  controllers::Isometry3d X_RA{controllers::Isometry3d::Identity()};  ///< arm base in R
  controllers::FtCalibration ft_calibration;    ///< of the avatar wrist sensor (hand mounted)
  controllers::HandMappingConfig hand_mapping;  ///< this side's hand, for finger feedback
  TimeNs hand_period{10'000'000};               ///< [ns] the hand is read and commanded at 100 Hz
  double ft_timeout{0.01};                      ///< [s]
  bool rate_limit_from_state{false};            ///< as OperatorSideConfig's
};

struct AvatarCycle {
  bool arm_ok{false};
  controllers::ArmState arm;
  controllers::ArmCommand command;  ///< as written
  bool wrote{false};                ///< the arm accepted the command
  bool ft_ok{false};
  controllers::WrenchSample ft;
  controllers::Vector6d H_F{controllers::Vector6d::Zero()};  ///< compensated wrench in H
  bool hand_ok{false};
  controllers::HandState hand;
  controllers::HandCommand hand_command;  ///< last written
  bool command_received{false};           ///< any operator message so far
  double command_age{0.0};                ///< [s] since the newest command was sent
  double command_since_arrival{0.0};      ///< [s] since it arrived (inf if none yet)
  controllers::Isometry3d X_RH_d{controllers::Isometry3d::Identity()};  ///< as received
  controllers::AvatarArmTerms terms;  ///< of the controller's last step (arm_ok cycles)
};

class AvatarSideStation {
 public:
  /// Not real-time. `hand` may be null. `model` is shared with the controller (and the operator
  /// side's predictive model); the station and the controller each make their own data.
  AvatarSideStation(drivers::Arm& arm, drivers::FtSensor& ft, drivers::Hand* hand,
                    std::shared_ptr<const controllers::ArmModel> model, AvatarSideConfig config);

  /// Real-time. One cycle; `up` the newest operator message delivered this cycle, if any.
  /// Fills `down` and returns whether it should be sent.
  bool step(TimeNs now, const std::optional<link::UpMessage>& up, link::DownMessage& down) noexcept;

  [[nodiscard]] const AvatarCycle& cycle() const noexcept { return cycle_; }
  [[nodiscard]] const controllers::AvatarArmOutput& output() const noexcept { return *out_; }
  [[nodiscard]] const controllers::AvatarArmController& controller() const noexcept {
    return controller_;
  }
  [[nodiscard]] const AvatarSideConfig& config() const noexcept { return config_; }

 private:
  drivers::Arm& arm_;
  drivers::FtSensor& ft_;
  drivers::Hand* hand_;
  AvatarSideConfig config_;
  std::shared_ptr<const controllers::ArmModel> model_;
  controllers::ArmData data_;  ///< the station's workspace: the sensor pose for the F/T
  controllers::AvatarArmController controller_;
  controllers::HandMapping mapping_;
  controllers::FrameId sensor_frame_;
  controllers::Isometry3d X_SH_{controllers::Isometry3d::Identity()};  ///< hand H in sensor S
  const controllers::AvatarArmOutput* out_;
  controllers::AvatarArmOutput idle_out_;
  AvatarCycle cycle_;
  SampleWatch ft_watch_;
  std::optional<link::UpMessage> up_;
  TimeNs up_arrived_{0};  ///< [ns] when up_ arrived
  controllers::Vector7d tau_last_{controllers::Vector7d::Zero()};
  TimeNs next_hand_{0};
  std::uint32_t seq_{0};
};

/// Real-time. Updates `watch` with a sample read at `now`; true if the sample changed within
/// `timeout_s` (a sensor that streams nothing new for longer is as good as gone).
bool fresh(SampleWatch& watch, std::uint32_t sequence, TimeNs now, double timeout_s) noexcept;

}  // namespace hil::engine
