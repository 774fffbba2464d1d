// Zero heap allocations on every loop thread of the real-time runtime: the world loop's cycles
// (physics, simulated devices, emulators, stations of bench-clocked sides, links, signals, the
// frame for the supervisor) and the self-clocked arm's cycles (its station inside the FCI
// driver's callback over the libfranka stand-in). The scenario goes through a reflex, FCI's
// error recovery and a restart (tests/data/realtime/push-fci.yaml). Counted by the counting
// allocator (tests/support/alloc_counter.hpp) around each cycle through the runtime's cycle
// probe, after each loop's first 100 cycles (first-touch caches of Bullet and KDL).
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <memory>
#include <optional>
#include <string>

#include "drivers/fci/franka_api.hpp"
#include "hil/devices/emulation.hpp"
#include "hil/devices/registry.hpp"
#include "hil/devices/sim_arm_port.hpp"
#include "hil/engine/engine.hpp"
#include "hil/runtime/cycle_probe.hpp"
#include "hil/scenario/parser.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/franka_shim/sim_robot.hpp"

namespace hil::engine {
namespace {

const std::string kRoot = HIL_SOURCE_DIR;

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

devices::DeviceInstance makeStandInFci(const devices::DeviceContext& c) {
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

devices::DeviceInstance refuseReal(const devices::DeviceContext& c) {
  throw devices::DeviceError(c.what + ": the stand-in has no real robot");
}

class CountingProbe final : public runtime::CycleProbe {
 public:
  static constexpr int kWarmUp = 100;
  void begin(runtime::LoopKind) noexcept override { counter().emplace(); }
  void end(runtime::LoopKind loop) noexcept override {
    const auto k = static_cast<std::size_t>(loop);
    const std::size_t n = counter()->allocations();
    counter().reset();
    if (++seen()[k] <= kWarmUp) return;
    cycles[k].fetch_add(1);
    allocations[k].fetch_add(n);
  }
  std::array<std::atomic<std::size_t>, 2> cycles{}, allocations{};

 private:
  static std::optional<test::AllocationCounter>& counter() {
    thread_local std::optional<test::AllocationCounter> c;
    return c;
  }
  static std::array<int, 2>& seen() {
    thread_local std::array<int, 2> s{};
    return s;
  }
};

TEST(RealtimeAlloc, NoLoopCycleAllocates) {
  ASSERT_TRUE(test::allocationCountingActive());
  devices::ScopedFactoryOverride fci("fci", refuseReal, makeStandInFci);
  const scenario::ParseResult p =
      scenario::parseScenarioFile(kRoot + "/tests/data/realtime/push-fci.yaml");
  ASSERT_TRUE(p.ok());
  RunOptions options;
  options.emulate = true;
  CountingProbe probe;
  runtime::g_cycle_probe.store(&probe);
  const ScenarioResult r = runScenario(*p.scenario, options);
  runtime::g_cycle_probe.store(nullptr);
  ASSERT_TRUE(r.completed) << r.error;
  // Both loops ran (the arm's loop, less the seconds of error recovery outside its callback).
  EXPECT_GT(probe.cycles[0].load(), 9'000U);
  EXPECT_GT(probe.cycles[1].load(), 5'000U);
  EXPECT_EQ(probe.allocations[0].load(), 0U) << "world loop";
  EXPECT_EQ(probe.allocations[1].load(), 0U) << "avatar right arm loop";
}

}  // namespace
}  // namespace hil::engine
