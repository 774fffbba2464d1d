// RdtFtSensor::read() allocates nothing after warm-up: not while streaming, and not on its
// error paths (malformed datagrams and their log line, gaps, status faults, the timeout and the
// re-sent start command). The counting allocator sees this thread only, so the emulator's own
// thread does not count.
#include <array>
#include <cstddef>
#include <string>

#include <gtest/gtest.h>

#include "drivers/monotonic_clock.hpp"
#include "drivers/rdt/rdt_emulator.hpp"
#include "drivers/rdt/rdt_ft_sensor.hpp"
#include "tests/support/alloc_counter.hpp"

namespace hil::drivers {
namespace {

constexpr TimeNs kMs = 1'000'000;

// Reads every 0.5 ms for `ms` milliseconds; returns the number of non-Ok reads.
int readFor(RdtFtSensor& sensor, int ms) {
  int not_ok = 0;
  WrenchSample s;
  for (int i = 0; i < 2 * ms; ++i) {
    not_ok += !sensor.read(monotonicNs(), s).ok();
    sleepNs(kMs / 2);
  }
  return not_ok;
}

TEST(RdtAlloc, ReadAllocatesNothingAfterWarmUp) {
  ASSERT_TRUE(hil::test::allocationCountingActive());
  rdt::RdtEmulatorConfig cfg;
  cfg.rate_hz = 1000;
  cfg.S_F_constant = {1, 2, 3, 0.1, 0.2, 0.3};
  cfg.force_noise_std = 0.05;
  rdt::RdtEmulator emulator(cfg);
  RdtFtSensorConfig sc{"hexe://127.0.0.1:" + std::to_string(emulator.port()) + "?timeout_ms=20"};
  RdtFtSensor sensor("alloc/ft", sc);
  sensor.configure();
  sensor.activate();
  (void)readFor(sensor, 20);  // warm-up

  std::size_t allocations = 0;
  std::array<char, 160> line{};
  {
    hil::test::AllocationCounter counter;
    EXPECT_EQ(readFor(sensor, 200), 0);
    emulator.injectMalformed(rdt::Malformed::kTruncated, 5);
    (void)readFor(sensor, 20);
    emulator.injectMalformed(rdt::Malformed::kHuge, 5);
    (void)readFor(sensor, 20);
    EXPECT_TRUE(sensor.takeLogLine(line));
    emulator.injectGap(3);
    (void)readFor(sensor, 20);
    emulator.setStatus(0x80010000u);
    EXPECT_GT(readFor(sensor, 20), 0);
    emulator.setStatus(0);
    emulator.setSilent(true);  // timeout (20 ms) and re-sent start commands
    EXPECT_GT(readFor(sensor, 80), 0);
    emulator.setSilent(false);
    (void)readFor(sensor, 50);
    allocations = counter.allocations();
  }
  EXPECT_EQ(allocations, 0u);
  const RdtCounters& c = sensor.counters();
  EXPECT_EQ(c.malformed, 10u);
  EXPECT_GE(c.gaps, 1u);
  EXPECT_GT(c.status_errors, 0u);
  EXPECT_GT(c.restarts, 0u);
  WrenchSample s;
  EXPECT_TRUE(sensor.read(monotonicNs(), s).ok());
}

}  // namespace
}  // namespace hil::drivers
