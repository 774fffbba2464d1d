// SmpHand::read() and write() allocate nothing after activation: not while tracking, and not on
// the error paths (malformed frames, an error impulse, fast stop and the refused moves after
// it, silence with its timeout and stream restarts, the emulator gone). The counting allocator
// sees this thread only, so the emulator's thread does not count.
#include <cstddef>

#include <gtest/gtest.h>

#include "drivers/smp/smp_emulator.hpp"
#include "drivers/smp/smp_hand.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/hand_loop.hpp"

namespace hil::drivers {
namespace {

using test::loopHandFor;

TEST(SmpAlloc, ReadAndWriteAllocateNothingAfterActivation) {
  ASSERT_TRUE(hil::test::allocationCountingActive());
  smp::SmpEmulator emulator;
  SmpHandConfig c;
  c.uri = "smp+can://socketpair?module=12";
  c.transport_fd = emulator.takeHostFd();
  SmpHand hand("alloc/smp", c);
  hand.configure();
  hand.activate();
  HandCommand cmd;
  for (std::size_t i = 0; i < 5; ++i) cmd.position_d[i] = 0.3;
  (void)loopHandFor(hand, cmd, 20);

  std::size_t allocations = 0;
  int not_ok_tracking = 0;
  int not_ok_error = 0;
  int not_ok_silent = 0;
  int not_ok_gone = 0;
  {
    hil::test::AllocationCounter counter;
    not_ok_tracking = loopHandFor(hand, cmd, 200);
    emulator.injectMalformed(30);
    (void)loopHandFor(hand, cmd, 20);
    emulator.injectError(1, smp::ErrorCode::kTow);
    not_ok_error = loopHandFor(hand, cmd, 20);
    (void)hand.fastStop();
    for (std::size_t i = 0; i < 5; ++i) cmd.position_d[i] = 0.7;  // new targets: refused
    (void)loopHandFor(hand, cmd, 20);
    emulator.setSilent(true);
    not_ok_silent = loopHandFor(hand, cmd, 250);  // timeout and restarts
    emulator.stop();
    not_ok_gone = loopHandFor(hand, cmd, 20);
    allocations = counter.allocations();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(not_ok_tracking, 0);
  EXPECT_GT(not_ok_error, 0);
  EXPECT_GT(not_ok_silent, 0);
  EXPECT_EQ(not_ok_gone, 20);
  EXPECT_GE(hand.counters().parser.bad_length, 10u);
  EXPECT_GE(hand.counters().restarts, 1u);
  EXPECT_GE(hand.counters().failures, 1u);
}

}  // namespace
}  // namespace hil::drivers
