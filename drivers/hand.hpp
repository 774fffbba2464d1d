// The hand interface: position-controlled channels with motor-current feedback (Schunk SVH:
// 9 channels, Schunk SIH: 5). Channel positions are measured from each channel's soft stop
// (0 = open) in rad; currents in A.
#pragma once

#include <string_view>

#include "controllers/device_types.hpp"
#include "drivers/device.hpp"

namespace hil::drivers {

using controllers::HandCommand;
using controllers::HandState;

/// Static description of one channel, as the device documents it.
struct HandChannelInfo {
  std::string_view name;    ///< e.g. "Thumb_Flexion" (the SVH driver's names)
  double position_max{0};   ///< [rad] upper end of the range; the lower end is 0
  double current_limit{0};  ///< [A] magnitude the device limits the motor current to
};

class Hand : public CommandedDevice<HandState, HandCommand> {
 public:
  using CommandedDevice::CommandedDevice;

  [[nodiscard]] virtual std::size_t channelCount() const noexcept = 0;
  [[nodiscard]] virtual HandChannelInfo channel(std::size_t index) const noexcept = 0;

 protected:
  /// A target outside [0, position_max] of its channel is refused whole (as the SVH driver
  /// does), not clamped.
  [[nodiscard]] Status checkCommand(const HandCommand& command) const noexcept override {
    for (std::size_t i = 0; i < channelCount(); ++i) {
      const double p = command.position_d[i];
      if (!(p >= 0.0 && p <= channel(i).position_max)) {
        return Status::Refused("channel target outside its range");
      }
    }
    return Status::Ok();
  }
};

}  // namespace hil::drivers
