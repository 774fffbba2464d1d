// The `senseglove://` factory the real-time tests put into the device registry
// (devices::ScopedFactoryOverride): the SenseGlove driver (drivers/senseglove) over the SGCore
// stand-in in its paced mode (tests/support/sgcore_shim), whose glove is a simulated DK1 in the
// scenario's own world, pumped by the world loop as SenseCom would serve it. Links the
// stand-in (hil_sgcore_shim).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "drivers/senseglove/senseglove_uri.hpp"
#include "drivers/senseglove/sgcore_api.hpp"
#include "hil/devices/emulation.hpp"
#include "hil/devices/registry.hpp"
#include "tests/support/sgcore_shim/sim_glove_device.hpp"

namespace hil::test {

/// The simulated glove behind the stand-in: pumped by the world loop, faultable as an emulator.
class StandInGloveDevice final : public devices::EmulatorHandle, public devices::PumpedDevice {
 public:
  StandInGloveDevice(const sim::World& world, sim::SimGlove& glove, bool right_handed)
      : device_(world, glove, right_handed, true) {}
  void pumpCommands() noexcept override { device_.pumpCommands(); }
  void pump() noexcept override { device_.pump(); }
  void setSilent(bool silent) override { device_.setSilent(silent); }
  void stop() override { device_.setSilent(true); }  // SenseCom losing the glove
  [[nodiscard]] sgcore_shim::SimGloveDevice& device() noexcept { return device_; }

 private:
  sgcore_shim::SimGloveDevice device_;
};

inline devices::DeviceInstance makeStandInGlove(const devices::DeviceContext& c) {
  devices::DeviceInstance d;
  auto twin = std::make_unique<sim::SimGlove>(*c.world, c.name + "/twin", c.sim_glove);
  const bool right = drivers::senseglove::parseGloveUri(c.uri).endpoint.right_handed;
  auto device = std::make_unique<StandInGloveDevice>(*c.world, *twin, right);
  c.emulators->add(static_cast<devices::PumpedDevice&>(*device));
  drivers::senseglove::SenseGloveConfig cfg;
  cfg.uri = c.uri;
  cfg.timeout = 80'000'000;  // as the registry's real glove (hil/devices/registry.cpp)
  cfg.access_fn = [](const char*, int) { return 0; };  // the stand-in's port is always ours
  cfg.list_ports = [] { return std::vector<std::string>{"/dev/ttyACM0"}; };
  auto driver = std::make_unique<drivers::senseglove::SenseGloveDriver>(c.name, cfg);
  d.glove = driver.get();
  d.driver = std::move(driver);
  d.emulator = std::move(device);
  d.twin = std::move(twin);
  return d;
}

inline devices::DeviceInstance refuseRealGlove(const devices::DeviceContext& c) {
  throw devices::DeviceError(c.what + ": the stand-in has no real glove");
}

/// While it lives, `senseglove://` is the stand-in (emulated) and refused (real).
struct StandInGlove {
  devices::ScopedFactoryOverride override_{"senseglove", refuseRealGlove, makeStandInGlove};
};

}  // namespace hil::test
