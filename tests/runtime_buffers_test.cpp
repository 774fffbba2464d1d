// The lock-free hand-overs between loop threads (hil/runtime/triple_buffer.hpp, spsc_queue.hpp)
// and the loop figures' histogram (loop_stats.hpp). The two-thread cases are what
// ThreadSanitizer checks in CI (the TSan build runs every test with "threads" in its name
// and this one).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <random>
#include <thread>
#include <vector>

#include "hil/runtime/loop_stats.hpp"
#include "hil/runtime/spsc_queue.hpp"
#include "hil/runtime/triple_buffer.hpp"

namespace hil::runtime {
namespace {

// Every field is a function of seq, so a torn read (fields of two writes) shows.
struct Frame {
  std::uint64_t seq{0};
  std::array<std::uint64_t, 31> payload{};
  void fill(std::uint64_t s) {
    seq = s;
    for (std::size_t i = 0; i < payload.size(); ++i) payload[i] = s * 2654435761U + i;
  }
  [[nodiscard]] bool consistent() const {
    for (std::size_t i = 0; i < payload.size(); ++i) {
      if (payload[i] != seq * 2654435761U + i) return false;
    }
    return true;
  }
};

TEST(TripleBuffer, NothingFetchedBeforeThePrototypeIsReplaced) {
  Frame proto;
  proto.fill(0);
  TripleBuffer<Frame> b(proto);
  EXPECT_FALSE(b.fetch());
  EXPECT_EQ(b.front().seq, 0U);
  EXPECT_TRUE(b.front().consistent());
}

TEST(TripleBuffer, TheReaderGetsTheNewestAndSkipsTheRest) {
  TripleBuffer<Frame> b;
  for (std::uint64_t s = 1; s <= 5; ++s) {
    b.back().fill(s);
    b.publish();
  }
  ASSERT_TRUE(b.fetch());
  EXPECT_EQ(b.front().seq, 5U);
  EXPECT_FALSE(b.fetch());  // nothing newer: the front stays
  EXPECT_EQ(b.front().seq, 5U);
  b.back().fill(6);
  b.publish();
  ASSERT_TRUE(b.fetch());
  EXPECT_EQ(b.front().seq, 6U);
  EXPECT_EQ(b.published(), 6U);
}

TEST(TripleBuffer, VectorSlotsAreReusedWithoutGrowing) {
  const std::vector<double> proto(300, 0.0);
  TripleBuffer<std::vector<double>> b(proto);
  const double* slot_data[3];
  for (int i = 0; i < 3; ++i) {
    b.back()[0] = i;
    slot_data[i] = b.back().data();
    b.publish();
  }
  // Whatever slot the writer holds now is one of the three it started with.
  EXPECT_TRUE(b.back().data() == slot_data[0] || b.back().data() == slot_data[1] ||
              b.back().data() == slot_data[2]);
  ASSERT_TRUE(b.fetch());
  EXPECT_EQ(b.front()[0], 2.0);
  EXPECT_EQ(b.front().size(), 300U);
}

TEST(TripleBufferThreads, NoTornFramesAndSequenceNeverGoesBack) {
  TripleBuffer<Frame> b;
  constexpr std::uint64_t kWrites = 200'000;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::uint64_t s = 1; s <= kWrites; ++s) {
      b.back().fill(s);
      b.publish();
    }
    done.store(true, std::memory_order_release);
  });
  std::uint64_t last = 0, fetched = 0, torn = 0, backwards = 0;
  for (;;) {
    const bool finished = done.load(std::memory_order_acquire);
    if (b.fetch()) {
      ++fetched;
      if (!b.front().consistent()) ++torn;
      if (b.front().seq <= last) ++backwards;
      last = b.front().seq;
    }
    if (finished && !b.fetch()) break;
  }
  writer.join();
  if (b.fetch()) last = b.front().seq;
  EXPECT_EQ(torn, 0U);
  EXPECT_EQ(backwards, 0U);
  EXPECT_EQ(last, kWrites);  // the newest is never lost
  EXPECT_GT(fetched, 0U);
}

TEST(SpscQueue, FirstInFirstOutAndRefusesWhenFull) {
  SpscQueue<int, 4> q;
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(q.push(i));
  EXPECT_FALSE(q.push(99));
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(q.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(q.pop(v));
  // Wrapping around the ring keeps the order.
  for (int round = 0; round < 10; ++round) {
    EXPECT_TRUE(q.push(round));
    EXPECT_TRUE(q.push(round + 100));
    ASSERT_TRUE(q.pop(v));
    EXPECT_EQ(v, round);
    ASSERT_TRUE(q.pop(v));
    EXPECT_EQ(v, round + 100);
  }
}

TEST(SpscQueueThreads, EveryAcceptedValueArrivesOnceInOrder) {
  SpscQueue<std::uint64_t, 64> q;
  constexpr std::uint64_t kValues = 300'000;
  std::vector<std::uint64_t> refused;
  refused.reserve(kValues);
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (std::uint64_t v = 0; v < kValues; ++v) {
      if (!q.push(v)) refused.push_back(v);
    }
    done.store(true, std::memory_order_release);
  });
  std::vector<std::uint64_t> got;
  got.reserve(kValues);
  std::uint64_t v = 0;
  for (;;) {
    const bool finished = done.load(std::memory_order_acquire);
    while (q.pop(v)) got.push_back(v);
    if (finished) {
      while (q.pop(v)) got.push_back(v);
      break;
    }
  }
  producer.join();
  // got and refused partition 0..kValues-1, got in increasing order.
  EXPECT_EQ(got.size() + refused.size(), kValues);
  EXPECT_TRUE(std::is_sorted(got.begin(), got.end()));
  EXPECT_EQ(std::adjacent_find(got.begin(), got.end()), got.end());
  std::vector<std::uint64_t> all = got;
  all.insert(all.end(), refused.begin(), refused.end());
  std::sort(all.begin(), all.end());
  for (std::uint64_t i = 0; i < kValues; ++i) ASSERT_EQ(all[i], i);
}

// The histogram's percentile against the exact one of the sorted samples: the reported edge is
// the upper edge of the bin holding the exact quantile, so it lies in [exact, exact + bin).
TEST(LatencyHistogram, PercentilesBracketTheSortedSamples) {
  std::mt19937_64 gen(7);
  std::lognormal_distribution<double> dist(std::log(40e3), 1.2);  // ~40 us median, long tail
  LatencyHistogram h;
  std::vector<TimeNs> xs;
  for (int i = 0; i < 20'000; ++i) {
    const auto x = static_cast<TimeNs>(dist(gen));
    xs.push_back(x);
    h.record(x);
  }
  std::sort(xs.begin(), xs.end());
  for (double f : {0.5, 0.9, 0.99, 0.999}) {
    const auto rank = static_cast<std::size_t>(std::ceil(f * static_cast<double>(xs.size()))) - 1;
    const TimeNs exact = xs[rank];
    const TimeNs bin = exact < 1'000'000 ? 1000 : 100'000;
    EXPECT_GE(h.percentile(f), exact) << f;
    EXPECT_LE(h.percentile(f), exact + bin) << f;
  }
  EXPECT_EQ(h.max(), xs.back());
  EXPECT_EQ(h.percentile(1.0), xs.back());  // the top bin's edge is clamped to the maximum
  EXPECT_EQ(h.count(), 20'000U);
}

TEST(LoopStats, OverrunsAreCyclesWhoseWorkEndsAfterTheNextDeadline) {
  LoopStats s;
  s.cycle(100'000, 800'000, 1'000'000);  // ends at 0.9 ms: fine
  s.cycle(300'000, 800'000, 1'000'000);  // ends at 1.1 ms: overrun
  s.cycle(0, 1'000'000, 1'000'000);      // ends exactly on the deadline: fine
  EXPECT_EQ(s.overruns, 1U);
  EXPECT_EQ(s.lateness.max(), 300'000);
  EXPECT_EQ(s.compute.max(), 1'000'000);
}

}  // namespace
}  // namespace hil::runtime
