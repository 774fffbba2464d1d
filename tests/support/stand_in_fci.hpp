// The `fci://` factory the real-time tests and benchmarks put into the device registry
// (devices::ScopedFactoryOverride): the FCI driver (drivers/fci) over the libfranka stand-in in
// its paced mode, whose robot is a simulated Panda of the scenario's own world, served by a
// SimArmPort that the world loop pumps. Links the stand-in (hil_franka_shim).
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "drivers/fci/franka_api.hpp"
#include "hil/devices/emulation.hpp"
#include "hil/devices/fci_emulated.hpp"
#include "hil/devices/registry.hpp"
#include "hil/devices/sim_arm_port.hpp"
#include "tests/support/franka_shim/sim_robot.hpp"

namespace hil::test {

/// The simulated Panda behind the stand-in: pumped by the world loop, faultable as an emulator.
class StandInRobot final : public devices::EmulatorHandle, public devices::PumpedDevice {
 public:
  StandInRobot(sim::SimArm& arm, const sim::World& world, const std::string& address)
      : world_(world), port_(arm), robot_(port_, arm) {
    robot_.registerAt(address);
  }
  void pumpCommands() noexcept override { port_.pumpCommands(world_.time()); }
  void pump() noexcept override { port_.pump(world_.time()); }
  void setSilent(bool silent) override { port_.setSilent(silent); }
  void stop() override { port_.setSilent(true); }

 private:
  const sim::World& world_;
  devices::SimArmPort port_;
  franka_shim::SimRobot robot_;
};

inline devices::DeviceInstance makeStandInFci(const devices::DeviceContext& c) {
  devices::DeviceInstance d;
  auto twin = std::make_unique<sim::SimArm>(*c.world, c.name + "/twin", c.sim_arm);
  const std::string host = c.uri.substr(std::string("fci://").size());
  auto robot = std::make_unique<StandInRobot>(*twin, *c.world, host.substr(0, host.find('?')));
  c.emulators->add(static_cast<devices::PumpedDevice&>(*robot));
  auto driver =
      std::make_unique<drivers::fci::FciArm>(c.name, drivers::fci::FciArmConfig{c.uri, {}});
  d.arm = driver.get();
  d.driver = std::move(driver);
  d.emulator = std::move(robot);
  d.twin = std::move(twin);
  return d;
}

inline devices::DeviceInstance refuseRealFci(const devices::DeviceContext& c) {
  throw devices::DeviceError(c.what + ": the stand-in has no real robot");
}

/// While it lives, `fci://` is the stand-in (emulated) and refused (real).
struct StandInFci {
  devices::ScopedFactoryOverride override_{"fci", refuseRealFci, makeStandInFci};
};

/// A real `fci://` arm as `hil run` builds it where libfranka is (registry.cpp, makeFci), the
/// driver compiled against the stand-in: with no simulated robot registered at the address, the
/// stand-in speaks FCI protocol 5 to it (tests/support/franka_shim/wire_robot.hpp), so a server
/// (`hil emulate fci://`, `--station`) must listen there.
inline devices::DeviceInstance makeWireFci(const devices::DeviceContext& c) {
  devices::DeviceInstance d;
  auto driver = std::make_unique<drivers::fci::FciArm>(
      c.name, drivers::fci::FciArmConfig{c.uri, std::nullopt});
  d.arm = driver.get();
  d.driver = std::move(driver);
  return d;
}

/// An emulated `fci://` arm as `hil run --emulate` builds it where libfranka is (registry.cpp,
/// makeFciEmulated): the twin behind the FCI server in this process, pumped by the world loop
/// (hil/devices/fci_emulated.hpp), and the FCI driver over the wire-backed stand-in connecting
/// to it.
inline devices::DeviceInstance makeWireFciEmulated(const devices::DeviceContext& c) {
  if (!c.open) return makeWireFci(c);
  std::string uri;
  devices::DeviceInstance d = devices::serveFciInProcess(c, uri);
  auto driver =
      std::make_unique<drivers::fci::FciArm>(c.name, drivers::fci::FciArmConfig{uri, std::nullopt});
  d.arm = driver.get();
  d.driver = std::move(driver);
  return d;
}

/// While it lives, a real `fci://` is the FCI driver over the wire-backed stand-in; emulated,
/// the paced in-process stand-in.
struct WireFci {
  devices::ScopedFactoryOverride override_{"fci", makeWireFci, makeStandInFci};
};

/// While it lives, `fci://` is the FCI driver over the wire-backed stand-in, real or emulated
/// (emulated: against the FCI server in this process).
struct WireFciEmulated {
  devices::ScopedFactoryOverride override_{"fci", makeWireFci, makeWireFciEmulated};
};

}  // namespace hil::test
