// The pumped emulators' per-step path allocates nothing: EmulatorSet::pump / pumpCommands (the
// RDT emulator answering and sending records from a SimFtSensor; the SMP emulator receiving
// MOVE_POS, driving a SimHand and streaming its states) and the real drivers' read()/write() on
// the other end of the wire, over 2000 cycles after a 500-cycle warm-up. The physics step is
// left out of the window: Bullet's own allocations are engine_alloc_test's subject.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/alloc_counter.hpp"
#include "tests/support/emulation_rig.hpp"

namespace hil::test {
namespace {

TEST(EmulationAlloc, PumpedRdtEmulatorAndDriverAllocateNothingPerStep) {
  ASSERT_TRUE(allocationCountingActive());
  FtRig rig(sim::SimFtSensorConfig{}, sim::pandaReadyPose());
  std::size_t allocations = 0;
  int ok = 0;
  for (int k = 0; k < 2500; ++k) {
    controllers::WrenchSample s;
    const bool counting = k >= 500;
    {
      AllocationCounter counter;
      ok += rig.driver->read(rig.world.time(), s).ok() ? 1 : 0;
      rig.emulators.pumpCommands(rig.world.time());
      if (counting) allocations += counter.allocations();
    }
    rig.world.step();
    {
      AllocationCounter counter;
      rig.emulators.pump(rig.world.time());
      if (counting) allocations += counter.allocations();
    }
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(ok, 2498);  // every cycle from the first sample at 2 ms on
}

TEST(EmulationAlloc, PumpedSmpEmulatorAndDriverAllocateNothingPerStep) {
  ASSERT_TRUE(allocationCountingActive());
  HandRig rig;
  std::size_t allocations = 0;
  int ok = 0;
  controllers::HandCommand cmd;
  for (int k = 0; k < 2500; ++k) {
    // A moving target: a MOVE_POS to every module at 100 Hz, as the avatar station writes.
    const double p = 0.7 + 0.6 * std::sin(2e-3 * k);
    for (std::size_t i = 0; i < 5; ++i) cmd.position_d[i] = p;
    const bool counting = k >= 500;
    {
      AllocationCounter counter;
      controllers::HandState s;
      if (k % 10 == 0) {
        ok += rig.driver->write(rig.world.time(), cmd).ok() ? 1 : 0;
        ok += rig.driver->read(rig.world.time(), s).ok() ? 1 : 0;
      }
      rig.emulators.pumpCommands(rig.world.time());
      if (counting) allocations += counter.allocations();
    }
    rig.world.step();
    {
      AllocationCounter counter;
      rig.emulators.pump(rig.world.time());
      if (counting) allocations += counter.allocations();
    }
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(ok, 500);
  EXPECT_GE(rig.emulator->stats().moves, 240u);  // the target moved at nearly every write
}

}  // namespace
}  // namespace hil::test
