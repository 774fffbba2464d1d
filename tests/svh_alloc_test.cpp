// SvhHand::read() and write() allocate nothing after activation: not while tracking, and not on
// the error paths (garbage and bad checksums on the line, a silent hand and its timeout, the
// feedback polls, the emulator gone). The counting allocator sees this thread only, so the
// emulator's own thread does not count.
#include <cstddef>
#include <string>

#include <gtest/gtest.h>

#include "drivers/svh/svh_emulator.hpp"
#include "drivers/svh/svh_hand.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/hand_loop.hpp"

namespace hil::drivers {
namespace {

using test::loopHandFor;

TEST(SvhAlloc, ReadAndWriteAllocateNothingAfterActivation) {
  ASSERT_TRUE(hil::test::allocationCountingActive());
  svh::SvhEmulator emulator;
  SvhHandConfig c;
  c.uri = "svh://" + emulator.slavePath();
  SvhHand hand("alloc/svh", c);
  hand.configure();
  hand.activate();
  HandCommand cmd;
  for (std::size_t i = 0; i < 9; ++i) cmd.position_d[i] = 0.3 * hand.channel(i).position_max;
  (void)loopHandFor(hand, cmd, 20);  // warm-up

  std::size_t allocations = 0;
  int not_ok_tracking = 0;
  int not_ok_silent = 0;
  int not_ok_gone = 0;
  {
    hil::test::AllocationCounter counter;
    not_ok_tracking = loopHandFor(hand, cmd, 200);
    emulator.injectGarbage(200);
    emulator.injectBadChecksum(3);
    (void)loopHandFor(hand, cmd, 20);
    (void)loopHandFor(hand, cmd, 30, false);  // read only: feedback polls
    emulator.setSilent(true);
    not_ok_silent = loopHandFor(hand, cmd, 150);
    emulator.setSilent(false);
    (void)loopHandFor(hand, cmd, 30);
    emulator.stop();
    not_ok_gone = loopHandFor(hand, cmd, 150);
    allocations = counter.allocations();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(not_ok_tracking, 0);
  EXPECT_GT(not_ok_silent, 0);
  EXPECT_GT(not_ok_gone, 0);
  EXPECT_GE(hand.counters().parser.bad_checksum, 3u);
  EXPECT_GE(hand.counters().parser.garbage_bytes, 200u);
}

}  // namespace
}  // namespace hil::drivers
