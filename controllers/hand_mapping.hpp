// Hand control (paper, "Hand Control"): the glove's finger joint angles are mapped to the
// avatar hand's channels by selecting the corresponding joint and mapping it linearly; the
// hand's motor currents come back as per-finger feedback that switches the glove's brakes
// on and off with a threshold.
//
// Glove joint layout (GloveState::angle, index f * 4 + j; f = thumb, index, middle, ring,
// pinky): j = 0 abduction (for the thumb: opposition / CMC abduction), j = 1 first flexion
// (MCP; thumb CMC flexion), j = 2 second flexion (PIP; thumb MCP), j = 3 third flexion (DIP;
// thumb IP), all [rad], 0 = hand flat and fingers together. The simulated glove produces these
// directly; a real glove driver converts its device's angles into this layout.
//
// Real-time: map(), feedback() and HapticBrakes::update() are noexcept and allocation-free.
#pragma once

#include <array>
#include <cstdint>

#include "controllers/device_types.hpp"

namespace hil::controllers {

/// glove joint index f * 4 + j
[[nodiscard]] constexpr int gloveJoint(int finger, int joint) noexcept {
  return finger * static_cast<int>(kGloveJointsPerFinger) + joint;
}

/// One hand channel: which glove joint drives it and the linear calibration between them.
/// glove_min maps to channel_min and glove_max to channel_max; outside, the result is clamped
/// to the channel's range so the hand never gets a target it would refuse.
struct HandChannelMapping {
  int glove_joint{0};       ///< index into GloveState::angle
  double glove_min{0.0};    ///< [rad] glove angle of the open hand
  double glove_max{1.0};    ///< [rad] glove angle of the closed hand
  double channel_min{0.0};  ///< [rad] channel target for glove_min
  double channel_max{0.0};  ///< [rad] channel target for glove_max (the channel's range end)
};

/// Hand feedback sent from avatar to operator: one current magnitude per finger.
struct FingerFeedback {
  std::array<double, kFingers> current{};  ///< |motor current| of the finger's channels [A]
};

/// Brake switching thresholds for one finger: on above `engage`, off below `release`
/// (release < engage: the hysteresis keeps a brake from chattering on current noise).
struct BrakeThreshold {
  double engage{0.2};    ///< [A]
  double release{0.12};  ///< [A]
};

struct HandMappingConfig {
  std::uint8_t channel_count{0};
  std::array<HandChannelMapping, kMaxHandChannels> channels{};
  /// Channels whose currents count for each finger's feedback (max of their magnitudes);
  /// -1 marks an unused slot.
  std::array<std::array<std::int8_t, 2>, kFingers> finger_channels{};
  std::array<BrakeThreshold, kFingers> brakes{};
};

/// The right hand: Schunk SVH, 9 channels (channel order and ranges of the SVH driver).
[[nodiscard]] HandMappingConfig svhHandMapping() noexcept;
/// The left hand: Schunk SIH, 5 channels (thumb opposition, thumb flexion, index, middle,
/// ring + little), positions in [rad] of the bench's hand model.
[[nodiscard]] HandMappingConfig sihHandMapping() noexcept;

class HandMapping {
 public:
  explicit HandMapping(const HandMappingConfig& config) noexcept : config_(config) {}

  /// Glove angles -> hand channel targets ("select and map linearly").
  [[nodiscard]] HandCommand map(const GloveState& glove) const noexcept;
  /// Hand motor currents -> per-finger feedback.
  [[nodiscard]] FingerFeedback feedback(const HandState& hand) const noexcept;
  [[nodiscard]] const HandMappingConfig& config() const noexcept { return config_; }

 private:
  HandMappingConfig config_;
};

/// The glove brakes' switching with hysteresis. Starts with all brakes released.
class HapticBrakes {
 public:
  explicit HapticBrakes(const std::array<BrakeThreshold, kFingers>& thresholds) noexcept
      : thresholds_(thresholds) {}

  const GloveCommand& update(const FingerFeedback& feedback) noexcept;
  void releaseAll() noexcept { command_ = GloveCommand{}; }
  [[nodiscard]] const GloveCommand& command() const noexcept { return command_; }

 private:
  std::array<BrakeThreshold, kFingers> thresholds_;
  GloveCommand command_;
};

}  // namespace hil::controllers
