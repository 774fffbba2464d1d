// The user study's third control mode (paper, "User Study", mode 3): a handheld VR controller
// (HTC Vive) as the only input of one side, replacing the operator arm and glove there.
//
//   - Clutch: while the trigger is held the avatar hand follows the controller's motion since
//     the trigger was pressed; released, the commanded pose holds. Each press re-anchors: the
//     controller's pose at the press and the commanded hand pose at that instant become the new
//     origin, so the hand never jumps and the operator can ratchet through a large motion.
//       p_RH_d = p_RH0 + (p_RC - p_RC0)                  [m]  (R: the side's reference frame)
//       R_RH_d = (R_RC R_RC0^T) R_RH0                          (the controller's rotation since
//                                                               the press, about R's axes)
//   - A second button toggles the hand between two defined poses, open and closed (rising edge).
//
// The commanded pose starts at `start` (the avatar hand's measured pose, which the station
// supplies once it knows it). No haptic feedback of any kind reaches the operator in this mode.
//
// Real-time: update() is noexcept and allocation-free.
#pragma once

#include "controllers/device_types.hpp"
#include "controllers/hand_mapping.hpp"
#include "controllers/types.hpp"

namespace hil::controllers {

/// One sample of the tracked controller.
struct VrControllerInput {
  Isometry3d X_RC{Isometry3d::Identity()};  ///< controller pose in R (tracker after calibration)
  bool trigger{false};                      ///< the clutch: held = the avatar follows
  bool button{false};                       ///< the hand-pose toggle (acts on press)
};

class VrController {
 public:
  /// `open` and `closed`: the hand's two defined poses (channel targets); the hand starts open.
  VrController(const HandCommand& open, const HandCommand& closed) noexcept
      : open_(open), closed_(closed) {}

  /// Real-time. Sets the commanded pose to X_RH (the avatar hand's measured pose) and drops the
  /// anchor: a trigger still held follows from here only after its next press.
  void start(const Isometry3d& X_RH) noexcept;
  [[nodiscard]] bool started() const noexcept { return started_; }

  /// Real-time. One sample; returns the commanded hand pose X_RH_d (unchanged before start()).
  const Isometry3d& update(const VrControllerInput& in) noexcept;

  [[nodiscard]] const Isometry3d& X_RH_d() const noexcept { return X_RH_d_; }
  [[nodiscard]] bool following() const noexcept { return anchored_; }
  [[nodiscard]] bool closed() const noexcept { return closed_state_; }
  [[nodiscard]] const HandCommand& handCommand() const noexcept {
    return closed_state_ ? closed_ : open_;
  }

 private:
  HandCommand open_, closed_;
  Isometry3d X_RH_d_{Isometry3d::Identity()};
  Isometry3d X_RC0_{Isometry3d::Identity()};  ///< controller at the last press
  Isometry3d X_RH0_{Isometry3d::Identity()};  ///< commanded hand at the last press
  bool started_{false};
  bool anchored_{false};     ///< trigger held since a press seen after start()
  bool trigger_last_{true};  ///< a trigger held at start counts as pressed before it
  bool button_last_{false};
  bool closed_state_{false};
};

/// The defined hand pose of a flexion per finger (thumb .. pinky, 0 open .. 1 closed): each
/// channel of `mapping` at channel_min + flexion (channel_max - channel_min) of the finger its
/// glove joint belongs to, i.e. where the glove mapping puts it for a glove at that flexion with
/// its joints at the calibrated open and closed angles; spread channels (a finger's abduction)
/// stay at channel_min, the fingers together.
[[nodiscard]] HandCommand handPoseAtFlexion(const HandMappingConfig& mapping,
                                            const std::array<double, kFingers>& flexion) noexcept;

}  // namespace hil::controllers
