// The glove interface: 20 finger joint angles in, 5 finger brakes out (SenseGlove DK1).
// A brake resists further flexion while engaged; it never moves a finger.
#pragma once

#include "controllers/device_types.hpp"
#include "drivers/device.hpp"

namespace hil::drivers {

using controllers::GloveCommand;
using controllers::GloveState;

/// read(): angles, readable while inactive or active. write(): brake commands, which latch
/// until replaced (as SGCore's do).
class Glove : public CommandedDevice<GloveState, GloveCommand> {
 public:
  using CommandedDevice::CommandedDevice;
};

}  // namespace hil::drivers
