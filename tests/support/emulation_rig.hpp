// Rigs for the emulators pumped in lockstep with a world (hil/devices/emulation.hpp), opened the
// way the scenario engine opens them: the simulated device, its pumped wire emulator, the real
// driver configured and activated while the emulators are pumped, then the run's clock.
#pragma once

#include <memory>
#include <string>

#include "drivers/rdt/rdt_emulator.hpp"
#include "drivers/rdt/rdt_ft_sensor.hpp"
#include "drivers/sim/sim_ft_sensor.hpp"
#include "drivers/sim/sim_hand.hpp"
#include "drivers/sim/world.hpp"
#include "drivers/smp/smp_emulator.hpp"
#include "drivers/smp/smp_hand.hpp"
#include "hil/devices/emulation.hpp"
#include "tests/support/sim_hand_rig.hpp"

namespace hil::test {

using devices::EmulatorSet;
using devices::SimFtSampleSource;
using devices::SimHandModulePhysics;
using sim::Vector7d;

inline const std::string kPandaFtHand =
    std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/panda_ft_hand.urdf";

inline sim::WorldDescription singleArm() {
  sim::WorldDescription d;
  sim::AssemblyDescription a;
  a.urdf_path = kPandaFtHand;
  d.assemblies.push_back(a);
  return d;
}

/// The one-arm world (no arm device: the brakes hold it), its simulated wrist sensor, the RDT
/// emulator backed by it and the real driver, opened as the engine opens it.
struct FtRig {
  explicit FtRig(sim::SimFtSensorConfig sim_config, const Vector7d& q) : world(singleArm()) {
    world.setArmState(world.arm("panda_link0"), q);
    sensor = std::make_unique<sim::SimFtSensor>(world, "sim/ft", sim_config);
    sensor->configure();
    sensor->activate();
    drivers::rdt::RdtEmulatorConfig ec;
    ec.pumped = true;
    ec.source_filters = true;
    ec.sample_source = SimFtSampleSource(*sensor, world);
    emulator = std::make_unique<drivers::rdt::RdtEmulator>(std::move(ec));
    emulators.add(*emulator);
    driver = std::make_unique<drivers::RdtFtSensor>(
        "emulated/ft",
        drivers::RdtFtSensorConfig{"hexe://127.0.0.1:" + std::to_string(emulator->port())});
    emulators.runWhilePumping([this] {
      driver->configure();
      driver->activate();
    });
    emulators.startRun();
    emulators.pump(world.time());
    // The run's clock starts on the next whole second after set-up: the grid instants in
    // between were never simulated and are skipped once.
    skipped_at_start = emulator->stats().skipped;
  }
  ~FtRig() {
    driver.reset();
    emulator.reset();
  }
  /// One engine cycle's worth of pumping around one physics step.
  void step() {
    emulators.pumpCommands(world.time());
    world.step();
    emulators.pump(world.time());
  }
  sim::Isometry3d X_WS() const { return world.pose(world.body("ft_sensor_frame")); }

  sim::World world;
  std::unique_ptr<sim::SimFtSensor> sensor;
  std::unique_ptr<drivers::rdt::RdtEmulator> emulator;
  std::unique_ptr<drivers::RdtFtSensor> driver;
  EmulatorSet emulators;
  std::uint64_t skipped_at_start{0};
};

struct HandRig {
  HandRig() : world(test::avatarOnlyWorld()) {
    sim::SimHandConfig hc;
    hc.kind = sim::SimHandConfig::Kind::kSih;
    hc.arm_base_link = "avatar/left_panda_link0";
    hc.current_noise_std = 0.0;
    hand = std::make_unique<sim::SimHand>(world, "sim/hand", hc);
    hand->configure();
    hand->activate();
    drivers::smp::SmpEmulatorConfig ec;
    ec.pumped = true;
    ec.first_module = 12;
    ec.modules = drivers::smp::kSihChannels;
    ec.referenced_at_start = true;
    ec.physics = std::make_unique<SimHandModulePhysics>(*hand, world);
    emulator = std::make_unique<drivers::smp::SmpEmulator>(std::move(ec));
    emulators.add(*emulator);
    drivers::SmpHandConfig dc;
    dc.uri = "smp+can://can0?module=12";
    dc.transport_fd = emulator->takeHostFd();
    dc.min_command_interval = 0;
    driver = std::make_unique<drivers::SmpHand>("emulated/hand", dc);
    emulators.runWhilePumping([this] {
      driver->configure();
      driver->activate();
    });
    emulators.startRun();
    emulators.pump(world.time());
  }
  ~HandRig() {
    driver.reset();
    emulator.reset();
  }
  void step() {
    emulators.pumpCommands(world.time());
    world.step();
    emulators.pump(world.time());
  }
  sim::World world;
  std::unique_ptr<sim::SimHand> hand;
  std::unique_ptr<drivers::smp::SmpEmulator> emulator;
  std::unique_ptr<drivers::SmpHand> driver;
  EmulatorSet emulators;
};

}  // namespace hil::test
