#include "controllers/hand_mapping.hpp"

#include <algorithm>
#include <cmath>

namespace hil::controllers {

namespace {
enum Finger : int { kThumb = 0, kIndex = 1, kMiddle = 2, kRing = 3, kPinky = 4 };
enum GloveJoint : int { kAbduction = 0, kFlexion1 = 1, kFlexion2 = 2, kFlexion3 = 3 };

// Human ranges we calibrate against [rad]: MCP/PIP flexion of a fist about 90 degrees, thumb
// opposition about 60, finger spread about 20 degrees. These are the defaults; per-operator
// values come from a calibration file when the bench has one.
constexpr double kFlexMax = 1.5708;
constexpr double kThumbOppMax = 1.0472;
constexpr double kSpreadMax = 0.3491;
}  // namespace

HandMappingConfig svhHandMapping() noexcept {
  HandMappingConfig c;
  c.channel_count = 9;
  // Channel order and upper limits [rad] of the SVH driver (reference/devices.md, §1).
  c.channels[0] = {gloveJoint(kThumb, kFlexion2), 0.0, kFlexMax, 0.0, 0.9704};  // Thumb_Flexion
  c.channels[1] = {gloveJoint(kThumb, kAbduction), 0.0, kThumbOppMax, 0.0, 0.9879};  // Opposition
  c.channels[2] = {gloveJoint(kIndex, kFlexion2), 0.0, kFlexMax, 0.0, 1.334};        // Index distal
  c.channels[3] = {gloveJoint(kIndex, kFlexion1), 0.0, kFlexMax, 0.0, 0.79849};      // Index prox.
  c.channels[4] = {gloveJoint(kMiddle, kFlexion2), 0.0, kFlexMax, 0.0, 1.334};     // Middle distal
  c.channels[5] = {gloveJoint(kMiddle, kFlexion1), 0.0, kFlexMax, 0.0, 0.79849};   // Middle prox.
  c.channels[6] = {gloveJoint(kRing, kFlexion1), 0.0, kFlexMax, 0.0, 0.98175};     // Ring_Finger
  c.channels[7] = {gloveJoint(kPinky, kFlexion1), 0.0, kFlexMax, 0.0, 0.98175};    // Pinky
  c.channels[8] = {gloveJoint(kPinky, kAbduction), 0.0, kSpreadMax, 0.0, 0.5829};  // Spread
  c.finger_channels = {{{0, 1}, {2, 3}, {4, 5}, {6, -1}, {7, -1}}};
  // Engage at about 60 % of the smaller current limit of the finger's channels (0.3-0.5 A),
  // release at about 35 %: free motion of the SVH draws well below either.
  c.brakes = {{{0.30, 0.18}, {0.20, 0.12}, {0.20, 0.12}, {0.18, 0.11}, {0.18, 0.11}}};
  return c;
}

HandMappingConfig sihHandMapping() noexcept {
  HandMappingConfig c;
  c.channel_count = 5;
  // The bench's SIH model: every channel 0 (open) to 1.5708 rad (closed).
  c.channels[0] = {gloveJoint(kThumb, kAbduction), 0.0, kThumbOppMax, 0.0, 1.5708};
  c.channels[1] = {gloveJoint(kThumb, kFlexion2), 0.0, kFlexMax, 0.0, 1.5708};
  c.channels[2] = {gloveJoint(kIndex, kFlexion1), 0.0, kFlexMax, 0.0, 1.5708};
  c.channels[3] = {gloveJoint(kMiddle, kFlexion1), 0.0, kFlexMax, 0.0, 1.5708};
  c.channels[4] = {gloveJoint(kRing, kFlexion1), 0.0, kFlexMax, 0.0, 1.5708};
  // Ring and little share channel 4, so both fingers feel its current.
  c.finger_channels = {{{0, 1}, {2, -1}, {3, -1}, {4, -1}, {4, -1}}};
  c.brakes = {{{0.25, 0.15}, {0.25, 0.15}, {0.25, 0.15}, {0.25, 0.15}, {0.25, 0.15}}};
  return c;
}

HandCommand HandMapping::map(const GloveState& glove) const noexcept {
  HandCommand command;
  for (std::size_t i = 0; i < config_.channel_count; ++i) {
    const HandChannelMapping& m = config_.channels[i];
    const double x = glove.angle[static_cast<std::size_t>(m.glove_joint)];
    const double span = m.glove_max - m.glove_min;
    double s = span != 0.0 ? (x - m.glove_min) / span : 0.0;
    if (!std::isfinite(s)) s = 0.0;  // a NaN angle opens the channel rather than poisoning it
    s = std::clamp(s, 0.0, 1.0);
    command.position_d[i] = m.channel_min + s * (m.channel_max - m.channel_min);
  }
  return command;
}

FingerFeedback HandMapping::feedback(const HandState& hand) const noexcept {
  FingerFeedback out;
  for (std::size_t f = 0; f < kFingers; ++f) {
    double magnitude = 0.0;
    for (std::int8_t ch : config_.finger_channels[f]) {
      if (ch < 0 || ch >= hand.channel_count) continue;
      magnitude = std::max(magnitude, std::abs(hand.current[static_cast<std::size_t>(ch)]));
    }
    out.current[f] = magnitude;
  }
  return out;
}

const GloveCommand& HapticBrakes::update(const FingerFeedback& feedback) noexcept {
  for (std::size_t f = 0; f < kFingers; ++f) {
    const double i = feedback.current[f];
    if (!std::isfinite(i)) continue;  // keep the last decision on a bad sample
    if (!command_.brake[f] && i > thresholds_[f].engage) command_.brake[f] = true;
    if (command_.brake[f] && i < thresholds_[f].release) command_.brake[f] = false;
  }
  return command_;
}

}  // namespace hil::controllers
