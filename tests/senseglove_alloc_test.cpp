// The SenseGlove driver's read() and write() allocate nothing (the SGCore calls, which do,
// run on the driver's worker thread, which the counter does not see).
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "drivers/senseglove/sgcore_api.hpp"
#include "drivers/sim/sim_glove.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/sgcore_shim/sim_glove_device.hpp"
#include "tests/support/sim_hand_rig.hpp"

namespace hil::drivers::senseglove {
namespace {

TEST(SenseGloveAlloc, ReadAndWriteAllocateNothing) {
  ASSERT_TRUE(test::allocationCountingActive());
  sim::World world(test::avatarOnlyWorld());
  sim::SimGlove sim_glove(world, "sim/glove", sim::SimGloveConfig{});
  sgcore_shim::SimGloveDevice device(world, sim_glove, true);
  SenseGloveConfig c;
  c.uri = "senseglove://right";
  c.access_fn = [](const char*, int) { return 0; };
  c.list_ports = [] { return std::vector<std::string>{}; };
  SenseGloveDriver glove("glove/right", c);
  glove.configure();
  glove.activate();
  controllers::GloveState s;
  controllers::GloveCommand cmd;
  std::size_t allocations = 0;
  int ok_reads = 0;
  for (int i = 0; i < 2000; ++i) {
    cmd.brake[static_cast<std::size_t>(i / 100 % 5)] = (i / 50) % 2 == 0;
    test::AllocationCounter counter;
    ok_reads += glove.read(0, s).ok();
    (void)glove.write(0, cmd);
    allocations += counter.allocations();
    if (i % 5 == 0) device.step();
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  EXPECT_GT(ok_reads, 1000);  // the worker delivered, and reads took its samples
  EXPECT_GT(glove.hapticsSent(), 1u);
  EXPECT_EQ(allocations, 0u);
  glove.shutdown();
}

}  // namespace
}  // namespace hil::drivers::senseglove
