// The force/torque sensor interface: a 6D wrench in the sensor frame S (OnRobot HEX-E, ATI
// Net F/T). The sensor streams at its own rate (500 Hz on this system, with its 15 Hz
// low-pass on the sensor side); read() returns the newest sample. Bias and the weight of what
// is mounted after the sensor are *not* removed here: that is the F/T calibration's job.
#pragma once

#include "controllers/device_types.hpp"
#include "drivers/device.hpp"

namespace hil::drivers {

using controllers::WrenchSample;

/// read(): newest sample; kDisconnected once no sample arrived within the sensor's timeout.
/// A sensor takes no command, so activate() starts its stream.
class FtSensor : public SensingDevice<WrenchSample> {
 public:
  using SensingDevice::SensingDevice;

  /// Not real-time. Asks the sensor to zero itself (RDT bias command) where it can.
  virtual void setSensorBias() {}
};

}  // namespace hil::drivers
