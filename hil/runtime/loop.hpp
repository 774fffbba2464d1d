// A loop: something the runtime steps at a fixed period (a device's read/step/write cycle, the
// physics world, a station's controller). step() is real-time: noexcept, allocation-free,
// non-blocking. It gets the clock's time and the period, never the wall clock.
#pragma once

#include "controllers/device_types.hpp"

namespace hil::runtime {

using controllers::TimeNs;

class Loop {
 public:
  virtual ~Loop() = default;
  /// @param now time of this cycle [ns]; @param dt time since this loop's previous cycle [ns].
  virtual void step(TimeNs now, TimeNs dt) noexcept = 0;
};

}  // namespace hil::runtime
