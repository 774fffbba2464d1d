// The lockstep scheduler: rates, order at one instant, first-cycle dt, no drift.
#include "hil/runtime/sim_clock.hpp"

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

namespace hil::runtime {
namespace {

constexpr TimeNs kMs = 1'000'000;

// Writes "<name>@<t>/<dt>" into a shared log, so the tests can read the exact schedule.
struct LoggingLoop : Loop {
  LoggingLoop(std::string n, std::vector<std::string>& l) : name(std::move(n)), log(l) {}
  void step(TimeNs now, TimeNs dt) noexcept override {
    log.push_back(name + "@" + std::to_string(now / 1000) + "/" + std::to_string(dt / 1000));
    ++count;
  }
  std::string name;
  std::vector<std::string>& log;
  int count = 0;
};

TEST(SimClock, RunsEachLoopAtItsRateInLockstep) {
  std::vector<std::string> log;
  LoggingLoop arm("arm", log), ft("ft", log);
  SimClock clock;
  clock.add("arm", arm, 1 * kMs);
  clock.add("ft", ft, 2 * kMs);  // 500 Hz
  clock.advanceTo(10 * kMs);
  // 1 kHz over [0, 10] ms inclusive: 11 cycles; 500 Hz: 0, 2, ..., 10 ms: 6 cycles.
  EXPECT_EQ(arm.count, 11);
  EXPECT_EQ(ft.count, 6);
  EXPECT_EQ(clock.now(), 10 * kMs);
  // Times in us, dt in us; the first call has dt 0 (franka::Duration semantics).
  const std::vector<std::string> head{"arm@0/0",       "ft@0/0",       "arm@1000/1000",
                                      "arm@2000/1000", "ft@2000/2000", "arm@3000/1000"};
  ASSERT_GE(log.size(), head.size());
  EXPECT_EQ(std::vector<std::string>(log.begin(), log.begin() + 6), head);
}

TEST(SimClock, OrderAtOneInstantIsByOrderThenInsertion) {
  std::vector<std::string> log;
  LoggingLoop physics("physics", log), controller("controller", log), reader("reader", log);
  SimClock clock;
  clock.add("physics", physics, kMs, /*order=*/10);
  clock.add("controller", controller, kMs, /*order=*/0);
  clock.add("reader", reader, kMs, /*order=*/0);
  clock.stepOnce();
  EXPECT_EQ(log, (std::vector<std::string>{"controller@0/0", "reader@0/0", "physics@0/0"}));
}

struct CountingLoop : Loop {
  void step(TimeNs now, TimeNs dt) noexcept override {
    if (count == 0) first = {now, dt};
    ++count;
  }
  std::pair<TimeNs, TimeNs> first{-1, -1};
  long count = 0;
};

TEST(SimClock, PhaseDelaysTheFirstCycleAndNoDriftOverAnHour) {
  CountingLoop a;
  SimClock clock;
  clock.add("a", a, 3 * kMs, 0, /*phase=*/1 * kMs);  // 333.33 Hz: not representable in float s
  clock.stepOnce();
  EXPECT_EQ(a.first, std::make_pair(1 * kMs, TimeNs{0}));
  // One simulated hour: cycles land exactly on 1 ms + k * 3 ms, no accumulated rounding.
  const TimeNs hour = 3600LL * 1000 * kMs;
  clock.advanceTo(hour);
  EXPECT_EQ(a.count, 1 + (hour - 1 * kMs) / (3 * kMs));
  EXPECT_EQ(clock.entries().front().last_run, 1 * kMs + ((hour - 1 * kMs) / (3 * kMs)) * 3 * kMs);
}

TEST(SimClock, RejectsBadPeriods) {
  std::vector<std::string> log;
  LoggingLoop a("a", log);
  SimClock clock;
  EXPECT_THROW(clock.add("a", a, 0), std::invalid_argument);
  EXPECT_THROW(clock.add("a", a, kMs, 0, -1), std::invalid_argument);
}

}  // namespace
}  // namespace hil::runtime
