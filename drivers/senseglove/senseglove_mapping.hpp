// SGCore (v1.x C++ API) data <-> the glove interface's value types, without including SGCore:
// templates over the SDK's types, so the real driver and the test stand-in share them.
//
//   SG_SensorData::sensorAngles[f][j] [rad, float]  ->  GloveState::angle[f * 4 + j] [rad]
//     f = 0..4 thumb, index, middle, ring, pinky (SGCore's Finger order); j = 0..3 proximal to
//     distal, as SGCore sorts them. Anything but 5 fingers of at least 4 angles is malformed.
//   GloveCommand::brake[f]  ->  SG_FFBCmd level of finger f: `engaged_level` (0..100 %) when
//     engaged, 0 (free) when released. The DK1's brake either holds or not; a level below 100
//     gives a brake that slips, which a bench may want for a softer "contact" feel.
#pragma once

#include <array>
#include <cstddef>

#include "controllers/device_types.hpp"

namespace hil::drivers::senseglove {

inline constexpr int kFfbLevelMax = 100;  ///< SG_FFBCmd's full brake [%]

template <typename SensorData>
[[nodiscard]] bool toGloveAngles(const SensorData& data, controllers::GloveState& out) noexcept {
  if (data.sensorAngles.size() != controllers::kFingers) return false;
  for (std::size_t f = 0; f < controllers::kFingers; ++f) {
    if (data.sensorAngles[f].size() < controllers::kGloveJointsPerFinger) return false;
  }
  for (std::size_t f = 0; f < controllers::kFingers; ++f) {
    for (std::size_t j = 0; j < controllers::kGloveJointsPerFinger; ++j) {
      out.angle[f * controllers::kGloveJointsPerFinger + j] =
          static_cast<double>(data.sensorAngles[f][j]);
    }
  }
  return true;
}

[[nodiscard]] constexpr std::array<int, controllers::kFingers> ffbLevels(
    const std::array<bool, controllers::kFingers>& brake, int engaged_level) noexcept {
  const int level =
      engaged_level < 0 ? 0 : (engaged_level > kFfbLevelMax ? kFfbLevelMax : engaged_level);
  std::array<int, controllers::kFingers> levels{};
  for (std::size_t f = 0; f < controllers::kFingers; ++f) levels[f] = brake[f] ? level : 0;
  return levels;
}

}  // namespace hil::drivers::senseglove
