// Cost of RdtFtSensor::read() against a running RdtEmulator on loopback, and the emulator's
// sustained output rate at 1 kHz.
//
// Budget: a sensor read (plus the arm's write, elsewhere) well under 50 us of a 1 ms cycle.
//   BM_ReadOneRecordPending  read() when one record is waiting (the common 1 kHz-loop case at a
//                            1 kHz sensor): one recvmmsg that returns it, one that finds none.
//   BM_ReadNothingPending    read() when nothing arrived since the last one (a 1 kHz loop on a
//                            500 Hz sensor every other cycle): one recvmmsg returning EAGAIN.
//   BM_EmulatorRateAt1kHz    counts the records the driver receives over 2 s at rate=1000 and
//                            reports achieved_hz; late_wakeups are emulator wake-ups more than
//                            a period late (their records sent late), skipped the records it
//                            never sent (more than 16 periods late).
#include <cstdint>
#include <string>

#include <benchmark/benchmark.h>

#include "drivers/monotonic_clock.hpp"
#include "drivers/rdt/rdt_emulator.hpp"
#include "drivers/rdt/rdt_ft_sensor.hpp"

namespace hil::drivers {
namespace {

std::string uriFor(const rdt::RdtEmulator& e, const char* query) {
  return "hexe://127.0.0.1:" + std::to_string(e.port()) + query;
}

void BM_ReadOneRecordPending(benchmark::State& state) {
  rdt::RdtEmulatorConfig cfg;
  cfg.rate_hz = 1000;
  cfg.force_noise_std = 0.05;
  rdt::RdtEmulator emulator(cfg);
  RdtFtSensor sensor("bench/ft", RdtFtSensorConfig{uriFor(emulator, "?rate=1000")});
  sensor.configure();
  sensor.activate();
  WrenchSample s;
  std::uint64_t fresh = 0;
  for (auto _ : state) {
    state.PauseTiming();
    // Untimed: let one 1 ms period pass, so about one record is pending, as at a loop deadline.
    const std::uint64_t before = sensor.counters().received;
    sleepNs(1'000'000);
    state.ResumeTiming();
    const Status st = sensor.read(monotonicNs(), s);
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(s);
    fresh += sensor.counters().received - before;
  }
  state.counters["fresh_per_read"] =
      benchmark::Counter(static_cast<double>(fresh), benchmark::Counter::kAvgIterations);
  state.counters["malformed"] = static_cast<double>(sensor.counters().malformed);
}
BENCHMARK(BM_ReadOneRecordPending)->Unit(benchmark::kMicrosecond)->Iterations(2000);

void BM_ReadNothingPending(benchmark::State& state) {
  rdt::RdtEmulatorConfig cfg;
  cfg.rate_hz = 500;
  rdt::RdtEmulator emulator(cfg);
  RdtFtSensor sensor("bench/ft", RdtFtSensorConfig{uriFor(emulator, "")});
  sensor.configure();
  sensor.activate();
  WrenchSample s;
  for (auto _ : state) {
    const Status st = sensor.read(monotonicNs(), s);
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_ReadNothingPending)->Unit(benchmark::kMicrosecond);

void BM_EmulatorRateAt1kHz(benchmark::State& state) {
  for (auto _ : state) {
    rdt::RdtEmulatorConfig cfg;
    cfg.rate_hz = 1000;
    rdt::RdtEmulator emulator(cfg);
    RdtFtSensor sensor("bench/ft", RdtFtSensorConfig{uriFor(emulator, "?rate=1000")});
    sensor.configure();
    sensor.activate();
    WrenchSample s;
    const std::uint64_t n0 = sensor.counters().received;
    const TimeNs t0 = monotonicNs();
    const TimeNs window = 2'000'000'000;  // [ns]
    while (monotonicNs() - t0 < window) {
      (void)sensor.read(monotonicNs(), s);
      sleepNs(500'000);
    }
    (void)sensor.read(monotonicNs(), s);
    const double seconds = static_cast<double>(monotonicNs() - t0) * 1e-9;
    const double received = static_cast<double>(sensor.counters().received - n0);
    state.counters["achieved_hz"] = received / seconds;
    state.counters["gaps"] = static_cast<double>(sensor.counters().gaps);
    state.counters["late_wakeups"] = static_cast<double>(emulator.stats().late_wakeups);
    state.counters["skipped"] = static_cast<double>(emulator.stats().skipped);
    state.counters["max_late_us"] = static_cast<double>(emulator.stats().max_late) * 1e-3;
  }
}
BENCHMARK(BM_EmulatorRateAt1kHz)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace hil::drivers

BENCHMARK_MAIN();
