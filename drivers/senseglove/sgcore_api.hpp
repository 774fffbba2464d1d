// The bundle of SGCore v1.x types SenseGloveT is instantiated with, and the driver itself.
// The one glove header that includes SGCore: compiled only where its headers are on the include
// path (the SDK's, for hil_senseglove; the tests' stand-in under tests/support/sgcore_shim/).
#pragma once

#include "DeviceList.h"
#include "SG_FFBCmd.h"
#include "SG_SensorData.h"
#include "SenseGlove.h"

#include "drivers/senseglove/senseglove.hpp"

namespace hil::drivers::senseglove {

struct SgcoreApi {
  using SenseGlove = SGCore::SG::SenseGlove;
  using SensorData = SGCore::SG::SG_SensorData;
  using FFBCmd = SGCore::Haptics::SG_FFBCmd;
  static bool senseComRunning() { return SGCore::DeviceList::SenseCommRunning(); }
};

using SenseGloveDriver = SenseGloveT<SgcoreApi>;

}  // namespace hil::drivers::senseglove
