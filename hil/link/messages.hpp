// The messages between operator station and avatar robot (paper, Fig. "Control System
// overview"), one pair per side (left, right). Everything spatial is in the common hand frame H
// or, for poses, in the side's reference frame R (the same frame on both stations, so poses
// map 1:1). Fixed-size and trivially copyable: they cross the link by value.
#pragma once

#include <array>
#include <cstdint>

#include "controllers/device_types.hpp"
#include "controllers/hand_mapping.hpp"

namespace hil::link {

using controllers::TimeNs;

/// Operator -> avatar, every operator arm cycle.
struct UpMessage {
  std::uint32_t seq{0};  ///< per direction and side, +1 per message sent
  TimeNs sent{0};        ///< sender's clock at sending [ns]
  /// Commanded hand pose X_RH_d, column-major 4x4 [m].
  std::array<double, 16> X_RH_d{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  controllers::HandCommand hand;  ///< hand channel targets [rad]
  bool hand_valid{false};         ///< the glove was read this cycle
};

/// Avatar -> operator, every avatar arm cycle.
struct DownMessage {
  std::uint32_t seq{0};
  TimeNs sent{0};
  std::array<double, 6> H_F{};          ///< external wrench on the avatar hand, in H [N, Nm]
  bool wrench_valid{false};             ///< the avatar F/T sensor is healthy
  std::array<double, 7> q{};            ///< measured avatar joint positions [rad]
  controllers::FingerFeedback fingers;  ///< per-finger motor current magnitude [A]
  std::uint8_t avatar_mode{0};          ///< controllers::AvatarArmMode
  bool arm_stopped{false};              ///< the avatar arm is in a reflex / user stop
};

}  // namespace hil::link
