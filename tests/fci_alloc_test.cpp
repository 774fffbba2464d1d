// The FCI driver's real-time path allocates nothing: on the loop thread, from inside one cycle
// to inside a cycle 500 later, everything in between (the driver's callback and mapping, the
// sink call, and the stand-in's own per-cycle work: filter, the simulated arm, one physics
// step) counts; on the test thread, read() and write(). Both while moving and while reading
// (inactive: the read() loop).
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "tests/support/alloc_counter.hpp"
#include "tests/support/fci_rig.hpp"

namespace hil::test {

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(ArmConformance);  // fci_rig.hpp brings the suite

namespace {

struct LoopCounter {
  // Arms at the next cycle, reads at the one `span` cycles after it.
  void attach(FciArmRig& rig, int span) {
    rig.on_loop_thread = [this, span] {
      if (done) return;
      if (!counter) {
        counter.emplace();
        left = span;
      } else if (--left == 0) {
        allocations = counter->allocations();
        done = true;
      }
    };
  }
  std::optional<AllocationCounter> counter;
  int left{0};
  std::size_t allocations{0};
  bool done{false};
};

TEST(FciAlloc, MovingCyclesAllocateNothing) {
  ASSERT_TRUE(allocationCountingActive());
  FciArmRig rig;
  rig.arm().configure();
  rig.arm().activate();
  controllers::ArmCommand command;
  controllers::ArmState state;
  rig.cycle();
  for (int i = 0; i < 50; ++i) {  // warm-up: the motion starts
    (void)rig.arm().write(rig.now(), command);
    rig.cycle();
  }
  ASSERT_EQ(rig.fci().diagnostics().control_loops, 1u);
  LoopCounter loop;
  loop.attach(rig, 500);
  std::size_t test_thread = 0;
  for (int i = 0; i < 502; ++i) {
    AllocationCounter here;
    command.tau_J[0] = 0.5 * std::sin(0.01 * i);  // keep something changing, within the rate
    ASSERT_TRUE(rig.arm().write(rig.now(), command).ok());
    ASSERT_TRUE(rig.arm().read(rig.now(), state).ok());
    test_thread += here.allocations();
    rig.cycle();
  }
  ASSERT_TRUE(loop.done);
  EXPECT_EQ(state.robot_mode, controllers::RobotMode::kMove);
  EXPECT_EQ(rig.fci().diagnostics().control_loops, 1u);  // one motion throughout
  EXPECT_EQ(loop.allocations, 0u) << "on the loop thread over 500 cycles";
  EXPECT_EQ(test_thread, 0u) << "in read()/write()";
  rig.on_loop_thread = nullptr;
  rig.close();
}

TEST(FciAlloc, ReadingCyclesAllocateNothing) {
  ASSERT_TRUE(allocationCountingActive());
  FciArmRig rig;
  rig.arm().configure();  // inactive: the loop reads
  rig.cycle();
  for (int i = 0; i < 10; ++i) rig.cycle();
  LoopCounter loop;
  loop.attach(rig, 500);
  controllers::ArmState state;
  for (int i = 0; i < 502; ++i) {
    (void)rig.arm().read(rig.now(), state);
    rig.cycle();
  }
  ASSERT_TRUE(loop.done);
  EXPECT_EQ(rig.fci().diagnostics().control_loops, 0u);
  EXPECT_EQ(loop.allocations, 0u);
  rig.on_loop_thread = nullptr;
  rig.close();
}

}  // namespace
}  // namespace hil::test
