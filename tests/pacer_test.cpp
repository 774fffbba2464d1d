// The absolute-deadline pacer. These check behaviour (deadlines are absolute, a stall does not
// shift the grid, lateness is recorded), not speed; bounds are generous for a loaded CI box.
#include "hil/runtime/pacer.hpp"

#include <gtest/gtest.h>

#include <time.h>

namespace hil::runtime {
namespace {

constexpr TimeNs kMs = 1'000'000;

void busyFor(TimeNs d) {
  const TimeNs end = monotonicNow() + d;
  while (monotonicNow() < end) {}
}

TEST(JitterStats, BucketsAndMoments) {
  JitterStats s;
  s.record(500, kMs);      // < 1 us: bucket 0
  s.record(1'500, kMs);    // [1, 2) us: bucket 1
  s.record(3'000, kMs);    // [2, 4) us: bucket 2
  s.record(2 * kMs, kMs);  // overrun
  EXPECT_EQ(s.cycles, 4u);
  EXPECT_EQ(s.overruns, 1u);
  EXPECT_EQ(s.histogram[0], 1u);
  EXPECT_EQ(s.histogram[1], 1u);
  EXPECT_EQ(s.histogram[2], 1u);
  EXPECT_EQ(s.max_late, 2 * kMs);
  EXPECT_DOUBLE_EQ(s.mean_late, (500.0 + 1500.0 + 3000.0 + 2e6) / 4.0);
  EXPECT_EQ(s.percentileUpperBound(0.5), 2'000);  // half the cycles woke < 2 us
}

TEST(Pacer, DeadlinesAreAbsoluteSoAStallDoesNotShiftTheGrid) {
  Pacer pacer(2 * kMs);
  pacer.start();
  const TimeNs t0 = monotonicNow();
  for (int k = 0; k < 5; ++k) pacer.waitNext();  // deadlines 0, 2, 4, 6, 8 ms
  busyFor(5 * kMs);  // stall: now >= 13 ms, deadline 10 ms missed and 12 ms missed
  const TimeNs late = pacer.waitNext();  // deadline 10 ms: returns at once, late >= 3 ms
  EXPECT_GE(late, 3 * kMs);
  // The 12 ms deadline already passed during the stall: it is skipped rather than returned at
  // once (no bunching), so the grid continues at 14 ms.
  pacer.waitNext();
  const TimeNs elapsed = monotonicNow() - t0;
  EXPECT_GE(elapsed, 14 * kMs);
  EXPECT_LT(elapsed, 14 * kMs + 50 * kMs);  // generous upper bound: rules out a runaway wait
  EXPECT_EQ(pacer.stats().cycles, 7u);
  EXPECT_GE(pacer.stats().overruns, 1u);
}

TEST(Pacer, FactorScalesTheWallPeriod) {
  EXPECT_EQ(Pacer(kMs, 2.0).wallPeriod(), kMs / 2);
  EXPECT_EQ(Pacer(kMs, 0.5).wallPeriod(), 2 * kMs);
  EXPECT_THROW(Pacer(kMs, 0.0), std::invalid_argument);
  EXPECT_THROW(Pacer(0, 1.0), std::invalid_argument);
}

TEST(Pacer, NeverReturnsBeforeItsDeadline) {
  Pacer pacer(1 * kMs);
  pacer.start();
  const TimeNs t0 = monotonicNow();
  for (int k = 0; k < 20; ++k) pacer.waitNext();
  // The 20th wait is for deadline 19 ms after start.
  EXPECT_GE(monotonicNow() - t0, 19 * kMs - kMs / 10);
  EXPECT_EQ(pacer.stats().cycles, 20u);
}

}  // namespace
}  // namespace hil::runtime
