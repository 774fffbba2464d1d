// The in-process link: latency, jitter bounds, loss rate, outages, reordering and determinism,
// against the parameters (statistics with tolerances from the binomial/uniform variances).
#include "hil/link/in_process_link.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "hil/link/messages.hpp"

namespace hil::link {
namespace {

constexpr TimeNs kMs = 1'000'000;

TEST(Rng, EngineIsTheStandardsMt19937_64) {
  // [rand.predef]: the 10000th invocation of a default-constructed mt19937_64 is
  // 9981545732273789042; its default seed is 5489.
  runtime::Rng rng(5489);
  std::mt19937_64 reference;  // only to get the raw value the conversion must use
  for (int i = 0; i < 9999; ++i) (void)rng.uniform(), reference();
  EXPECT_EQ(reference(), 9981545732273789042ULL);
  EXPECT_EQ(rng.uniform(), static_cast<double>(9981545732273789042ULL >> 11) * 0x1.0p-53);
}

TEST(Rng, UniformAndNormalMoments) {
  runtime::Rng rng(42);
  const int n = 200000;
  double su = 0, suu = 0, sn = 0, snn = 0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform(), z = rng.normal();
    su += u, suu += u * u, sn += z, snn += z * z;
  }
  // Standard errors: uniform mean 0.29/sqrt(n) = 6.5e-4, normal mean 1/sqrt(n) = 2.2e-3.
  EXPECT_NEAR(su / n, 0.5, 4e-3);
  EXPECT_NEAR(suu / n - (su / n) * (su / n), 1.0 / 12.0, 2e-3);
  EXPECT_NEAR(sn / n, 0.0, 1e-2);
  EXPECT_NEAR(snn / n, 1.0, 1e-2);
}

UpMessage msg(std::uint32_t seq, TimeNs t) {
  UpMessage m;
  m.seq = seq;
  m.sent = t;
  return m;
}

TEST(InProcessLink, DeliversAfterTheLatencyAndNotBefore) {
  InProcessLink<UpMessage> link({0.200, 0.0, 0.0}, runtime::Rng(1));
  link.send(0, msg(1, 0));
  EXPECT_FALSE(link.receive(200 * kMs - 1).has_value());
  const auto m = link.receive(200 * kMs);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->seq, 1u);
}

TEST(InProcessLink, JitterIsGaussianWithTheGivenStandardDeviation) {
  // One message every 50 ms (no overtaking), each received by polling every 10 us: the delays'
  // mean is the latency and their standard deviation the jitter, within 5 standard errors for
  // n = 4000 (mean: 2 ms / sqrt(n) = 0.03 ms; std: 2 ms / sqrt(2n) = 0.022 ms).
  InProcessLink<UpMessage> link({0.010, 0.002, 0.0}, runtime::Rng(2));
  const int n = 4000;
  double sum = 0, sum_sq = 0;
  for (int k = 0; k < n; ++k) {
    const TimeNs t0 = k * 50 * kMs;
    link.send(t0, msg(static_cast<std::uint32_t>(k + 1), t0));
    TimeNs t = t0;
    while (!link.receive(t).has_value()) t += 10'000;
    const double d = static_cast<double>(t - t0) * 1e-9 - 5e-6;  // mid-poll-interval
    sum += d, sum_sq += d * d;
  }
  const double mean = sum / n;
  const double std_dev = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_NEAR(mean, 0.010, 0.00015);
  EXPECT_NEAR(std_dev, 0.002, 0.00011);
}

TEST(InProcessLink, JitterAboveTheSendPeriodReordersButReceiverKeepsNewest) {
  InProcessLink<UpMessage> link({0.010, 0.004, 0.0}, runtime::Rng(2));
  std::vector<std::uint32_t> received;
  for (int k = 0; k < 20000; ++k) {
    const TimeNs now = k * kMs;
    link.send(now, msg(static_cast<std::uint32_t>(k + 1), now));
    if (auto m = link.receive(now)) received.push_back(m->seq);
  }
  // A 4 ms standard deviation at 1 ms spacing reorders most messages; the receiver drops them.
  EXPECT_GT(link.counters().stale, 1000u);
  for (std::size_t i = 1; i < received.size(); ++i) ASSERT_GT(received[i], received[i - 1]);
  EXPECT_EQ(link.counters().delivered + link.counters().stale + link.inFlight(), 20000u);
}

TEST(InProcessLink, ReorderHoldsAMessageBehindItsSuccessor) {
  // Constant 10 ms delay, 1 ms spacing: only the reorder probability changes the order. A held
  // message arrives 1 ns after the next one, which the receiver has then already taken, so it
  // is dropped as stale, unless the next one was held too (then it is merely late): held / sent
  // ~ 0.2 and stale / sent ~ 0.2 * 0.8 = 0.16 (binomial sd at n = 20000: 0.0028 and 0.0026).
  InProcessLink<UpMessage> link({0.010, 0.0, 0.0, 0.2}, runtime::Rng(5));
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const TimeNs now = k * kMs;
    link.send(now, msg(static_cast<std::uint32_t>(k + 1), now));
    (void)link.receive(now);
  }
  (void)link.receive(n * kMs + 20 * kMs);
  const double held = static_cast<double>(link.counters().held) / n;
  const double stale = static_cast<double>(link.counters().stale) / n;
  EXPECT_NEAR(held, 0.2, 0.014);
  EXPECT_NEAR(stale, 0.16, 0.013);
  EXPECT_EQ(link.counters().delivered + link.counters().stale + link.inFlight(),
            static_cast<std::uint64_t>(n));
}

TEST(InProcessLink, LossRateMatchesTheProbability) {
  InProcessLink<UpMessage> link({0.0, 0.0, 0.3}, runtime::Rng(3));
  const int n = 100000;
  for (int k = 0; k < n; ++k) {
    link.send(k * kMs, msg(static_cast<std::uint32_t>(k + 1), k * kMs));
    (void)link.receive(k * kMs);
  }
  // Binomial: sd = sqrt(0.3 * 0.7 / n) = 0.00145; allow 4 sd.
  EXPECT_NEAR(static_cast<double>(link.counters().lost) / n, 0.3, 0.006);
}

TEST(InProcessLink, OutageBlocksExactlyTheMessagesSentInIt) {
  InProcessLink<UpMessage> link({0.002, 0.0, 0.0}, runtime::Rng(4));
  link.setOutage(1000 * kMs, 2500 * kMs);
  TimeNs last_gap_start = -1;
  TimeNs newest_sent = 0;
  for (int k = 0; k < 4000; ++k) {
    const TimeNs now = k * kMs;
    link.send(now, msg(static_cast<std::uint32_t>(k + 1), now));
    if (auto m = link.receive(now)) newest_sent = m->sent;
    if (k == 2400) last_gap_start = newest_sent;
  }
  EXPECT_EQ(link.counters().blocked, 1500u);  // sent at 1000 .. 2499 ms
  EXPECT_EQ(last_gap_start, 999 * kMs);       // mid-outage the newest is from before it
  EXPECT_EQ(newest_sent, 3997 * kMs);         // 2 ms latency after it
}

TEST(InProcessLink, SameSeedSameArrivalsDifferentSeedDifferent) {
  auto run = [](std::uint64_t seed) {
    InProcessLink<UpMessage> link({0.005, 0.003, 0.1}, runtime::Rng::stream(seed, 7));
    std::vector<std::uint32_t> got;
    for (int k = 0; k < 3000; ++k) {
      link.send(k * kMs, msg(static_cast<std::uint32_t>(k + 1), k * kMs));
      if (auto m = link.receive(k * kMs)) got.push_back(m->seq);
    }
    return got;
  };
  EXPECT_EQ(run(11), run(11));
  EXPECT_NE(run(11), run(12));
}

}  // namespace
}  // namespace hil::link
