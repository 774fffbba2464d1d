// The hand conformance suite's rig for a real hand driver against its emulator, in wall time:
// what the SMP and SVH rigs share (each builds its driver on the emulator's end of the
// transport and gives its tolerances).
#pragma once

#include <memory>

#include "drivers/monotonic_clock.hpp"
#include "tests/hand_conformance.hpp"

namespace hil::test {

/// A HandRig around an `Emulator` (default-constructed, so its transport exists first) and the
/// `Driver` a derived rig makes on it; the driver goes before its emulator.
template <typename Emulator, typename Driver>
class EmulatedHandRig : public HandRig {
 public:
  ~EmulatedHandRig() override { hand_.reset(); }

  drivers::Hand& hand() override { return *hand_; }
  controllers::TimeNs now() override { return drivers::monotonicNs(); }
  void advance(controllers::TimeNs dt) override { drivers::sleepNs(dt); }
  void disconnect() override { emulator_->stop(); }

 protected:
  EmulatedHandRig() : emulator_(std::make_unique<Emulator>()) {}

  std::unique_ptr<Emulator> emulator_;
  std::unique_ptr<Driver> hand_;
};

/// The factory the conformance suite instantiates over, for a default-constructible rig.
template <typename Rig>
struct RigFactory {
  static std::unique_ptr<HandRig> make() { return std::make_unique<Rig>(); }
};

}  // namespace hil::test
