// The round-trip and clock-offset estimator (hil/link/udp_clock.hpp) against stamps worked out
// by hand for a known offset and known path delays.
//
// Peer A's clock runs 2.5 ms ahead of ours (B): theta = +2'500'000 ns. B sends at t1 (B), the
// datagram travels d_ba to A, A holds it 200 us, answers, and the answer travels d_ab back:
//   t2 = t1 + d_ba + theta,  t3 = t2 + 200 us,  t4 = t3 - theta + d_ab.
#include <gtest/gtest.h>

#include <cmath>

#include "hil/link/udp_clock.hpp"

namespace hil::link {
namespace {

constexpr TimeNs kTheta = 2'500'000;

struct Stamps {
  TimeNs t1, t2, t3, t4;
};
Stamps exchange(TimeNs t1, TimeNs d_ba, TimeNs d_ab, TimeNs hold = 200'000) {
  const TimeNs t2 = t1 + d_ba + kTheta;
  const TimeNs t3 = t2 + hold;
  return {t1, t2, t3, t3 - kTheta + d_ab};
}

TEST(LinkClock, NothingBeforeTheFirstSample) {
  ClockEstimator c;
  EXPECT_FALSE(c.valid());
  EXPECT_TRUE(std::isnan(c.rtt()));
  EXPECT_TRUE(std::isnan(c.offset()));
  EXPECT_TRUE(std::isnan(c.oneWayLatency(0, 0)));
}

TEST(LinkClock, SymmetricPathGivesTheExactOffset) {
  // 400 us each way: t1 = 1'000'000'000, t2 = 1'002'900'000, t3 = 1'003'100'000,
  // t4 = 1'001'000'000; delta = 1'000'000 - 200'000 = 800 us; theta = (2.9 ms + 2.1 ms) / 2.
  const Stamps s = exchange(1'000'000'000, 400'000, 400'000);
  ASSERT_EQ(s.t2, 1'002'900'000);
  ASSERT_EQ(s.t3, 1'003'100'000);
  ASSERT_EQ(s.t4, 1'001'000'000);
  ClockEstimator c;
  ASSERT_TRUE(c.add(s.t1, s.t2, s.t3, s.t4));
  EXPECT_DOUBLE_EQ(c.rtt(), 800e-6);
  EXPECT_DOUBLE_EQ(c.offset(), 2.5e-3);
  // A's message stamped at t3 (A's clock) and taken at t4 (ours) was 400 us old.
  EXPECT_NEAR(c.oneWayLatency(s.t3, s.t4), 400e-6, 1e-12);
  // One stamped 1 ms before t3 (queued at A, say) and taken at t4 + 50 us: 1.45 ms old.
  EXPECT_NEAR(c.oneWayLatency(s.t3 - 1'000'000, s.t4 + 50'000), 1.45e-3, 1e-12);
}

TEST(LinkClock, AsymmetricPathErrsByHalfTheDifference) {
  // 300 us there, 500 us back: delta = 800 us; theta' = (2.8 ms + 2.0 ms) / 2 = 2.4 ms, off by
  // (300 - 500) / 2 = -100 us, within the bound |error| <= delta / 2.
  const Stamps s = exchange(1'000'000'000, 300'000, 500'000);
  ASSERT_EQ(s.t2, 1'002'800'000);
  ASSERT_EQ(s.t4, 1'001'000'000);
  ClockEstimator c;
  ASSERT_TRUE(c.add(s.t1, s.t2, s.t3, s.t4));
  EXPECT_DOUBLE_EQ(c.rtt(), 800e-6);
  EXPECT_DOUBLE_EQ(c.offset(), 2.4e-3);
  // The 500 us way back then reads as 400 us: both ways look equal, as NTP must assume.
  EXPECT_NEAR(c.oneWayLatency(s.t3, s.t4), 400e-6, 1e-12);
}

TEST(LinkClock, TheSmallestRoundTripOfTheLastEightWins) {
  ClockEstimator c;
  // Best: 100 us each way (exact offset). Then one queued 5 ms on the way back, whose own
  // offset would be 2.5 ms - 2.45 ms = 0.05 ms: it must not be chosen.
  const Stamps best = exchange(1'000'000'000, 100'000, 100'000);
  ASSERT_TRUE(c.add(best.t1, best.t2, best.t3, best.t4));
  const Stamps queued = exchange(1'001'000'000, 100'000, 5'000'000);
  ASSERT_TRUE(c.add(queued.t1, queued.t2, queued.t3, queued.t4));
  EXPECT_DOUBLE_EQ(c.rtt(), 5.1e-3);     // the newest sample's round trip
  EXPECT_DOUBLE_EQ(c.minRtt(), 200e-6);  // the best one's
  EXPECT_DOUBLE_EQ(c.offset(), 2.5e-3);  // from the best one
  // Six more of 300 us each way (exact offset, delta 600 us): eight samples, the best still
  // among them. A seventh pushes it out of the window (the queued one stays but is worse).
  for (int i = 0; i < 6; ++i) {
    const Stamps s = exchange(1'002'000'000 + i * 1'000'000, 300'000, 300'000);
    ASSERT_TRUE(c.add(s.t1, s.t2, s.t3, s.t4));
  }
  EXPECT_DOUBLE_EQ(c.minRtt(), 200e-6);
  const Stamps seventh = exchange(1'009'000'000, 300'000, 300'000);
  ASSERT_TRUE(c.add(seventh.t1, seventh.t2, seventh.t3, seventh.t4));
  EXPECT_DOUBLE_EQ(c.minRtt(), 600e-6);
  EXPECT_DOUBLE_EQ(c.offset(), 2.5e-3);
  // A skewed sample with a larger delta (250 us there, 450 us back: 700 us) does not win.
  const Stamps skewed = exchange(1'010'000'000, 250'000, 450'000);
  ASSERT_TRUE(c.add(skewed.t1, skewed.t2, skewed.t3, skewed.t4));
  EXPECT_DOUBLE_EQ(c.minRtt(), 600e-6);
  EXPECT_DOUBLE_EQ(c.offset(), 2.5e-3);
  EXPECT_EQ(c.samples(), 10U);
}

TEST(LinkClock, ANegativeRoundTripIsRefused) {
  // An echo that claims A held our datagram longer than it was away: impossible stamps.
  ClockEstimator c;
  EXPECT_FALSE(c.add(1'000'000, 2'000'000, 5'000'000, 2'000'000));
  EXPECT_FALSE(c.valid());
  EXPECT_EQ(c.refused(), 1U);
}

TEST(LinkClock, ClocksFarApart) {
  // Two machines' monotonic clocks, days apart: differences of one clock stay exact.
  constexpr TimeNs kDays = 50LL * 86'400 * 1'000'000'000;  // 50 days [ns], < 2^53
  ClockEstimator c;
  const TimeNs t1 = 5'000'000'000;
  const TimeNs t2 = t1 + 300'000 + kDays;
  const TimeNs t3 = t2 + 100'000;
  const TimeNs t4 = t3 - kDays + 300'000;
  ASSERT_TRUE(c.add(t1, t2, t3, t4));
  EXPECT_DOUBLE_EQ(c.rtt(), 600e-6);
  EXPECT_DOUBLE_EQ(c.offset(), static_cast<double>(kDays) * 1e-9);
  EXPECT_NEAR(c.oneWayLatency(t3, t4), 300e-6, 1e-9);
}

}  // namespace
}  // namespace hil::link
