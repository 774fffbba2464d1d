#include "controllers/vr_controller.hpp"

#include <algorithm>

#include "controllers/hand_mapping.hpp"

namespace hil::controllers {

void VrController::start(const Isometry3d& X_RH) noexcept {
  X_RH_d_ = X_RH;
  started_ = true;
  anchored_ = false;
  trigger_last_ = true;  // a trigger already held must be pressed again to follow
}

const Isometry3d& VrController::update(const VrControllerInput& in) noexcept {
  if (in.button && !button_last_) closed_state_ = !closed_state_;
  button_last_ = in.button;
  if (!started_) {
    trigger_last_ = in.trigger;
    return X_RH_d_;
  }
  if (in.trigger && !trigger_last_) {  // press: re-anchor on the current command
    X_RC0_ = in.X_RC;
    X_RH0_ = X_RH_d_;
    anchored_ = true;
  }
  if (!in.trigger) anchored_ = false;
  trigger_last_ = in.trigger;
  if (anchored_) {
    X_RH_d_.translation() = X_RH0_.translation() + (in.X_RC.translation() - X_RC0_.translation());
    X_RH_d_.linear() = in.X_RC.linear() * X_RC0_.linear().transpose() * X_RH0_.linear();
  }
  return X_RH_d_;
}

HandCommand handPoseAtFlexion(const HandMappingConfig& mapping,
                              const std::array<double, kFingers>& flexion) noexcept {
  HandCommand c;
  for (std::size_t i = 0; i < mapping.channel_count && i < kMaxHandChannels; ++i) {
    const HandChannelMapping& ch = mapping.channels[i];
    const auto finger = static_cast<std::size_t>(ch.glove_joint) / kGloveJointsPerFinger;
    const auto joint = static_cast<std::size_t>(ch.glove_joint) % kGloveJointsPerFinger;
    // A finger's abduction (j = 0) is its spread, not its flexion: the defined poses keep the
    // fingers together; the thumb's j = 0 is its opposition, which closes with it.
    const bool spread = joint == 0 && finger != 0;
    const double s = spread || finger >= kFingers ? 0.0 : std::clamp(flexion[finger], 0.0, 1.0);
    c.position_d[i] = ch.channel_min + s * (ch.channel_max - ch.channel_min);
  }
  return c;
}

}  // namespace hil::controllers
