// Cost of SmpHand's loop calls against a running SmpEmulator over a socket pair of 16-byte CAN
// frames, and the emulator sustaining the modules' state streams.
//
// Budget: one read() + write() well under 50 us of a 1 ms cycle.
//   BM_ReadWriteRound      write() with a new target for all 5 channels (5 MOVE_POS frames; the
//                          rate limit is off, the worst case) + read() (receives the replies and
//                          the streamed states that came in the 1 ms between rounds, reassembles
//                          the fragments, converts to rad and A).
//   BM_ReadNothingPending  read() alone when nothing arrived.
//   BM_StateStream/<period_ms>  2 s of read() every 1 ms with the modules streaming at that
//                          period; reports states per second received (5 modules x 1000 /
//                          period expected) against the emulator's sent count.
#include <cstdint>
#include <memory>

#include <benchmark/benchmark.h>

#include "drivers/monotonic_clock.hpp"
#include "drivers/smp/smp_emulator.hpp"
#include "drivers/smp/smp_hand.hpp"

namespace hil::drivers {
namespace {

struct Bench {
  explicit Bench(const char* uri = "smp+can://bench?module=12") {
    SmpHandConfig c;
    c.uri = uri;
    c.transport_fd = emulator.takeHostFd();
    c.min_command_interval = 0;
    hand = std::make_unique<SmpHand>("bench/smp", c);
    hand->configure();
    hand->activate();
  }
  ~Bench() { hand.reset(); }
  smp::SmpEmulator emulator;
  std::unique_ptr<SmpHand> hand;
  HandCommand cmd;
  HandState state;
};

void BM_ReadWriteRound(benchmark::State& st) {
  Bench b;
  int not_ok = 0;
  std::uint64_t k = 0;
  for (auto _ : st) {
    st.PauseTiming();
    for (std::size_t i = 0; i < 5; ++i)
      b.cmd.position_d[i] = 0.2 + 0.6 * static_cast<double>((k % 100)) / 100.0;
    ++k;
    sleepNs(1'000'000);
    st.ResumeTiming();
    const Status w = b.hand->write(monotonicNs(), b.cmd);
    const Status r = b.hand->read(monotonicNs(), b.state);
    benchmark::DoNotOptimize(b.state);
    not_ok += !(w.ok() && r.ok());
  }
  st.counters["not_ok"] = not_ok;
  st.counters["frames_per_round"] =
      static_cast<double>(b.hand->counters().frames_sent + b.hand->counters().frames_received) /
      static_cast<double>(st.iterations());
}
BENCHMARK(BM_ReadWriteRound)->Unit(benchmark::kMicrosecond)->Iterations(2000);

void BM_ReadNothingPending(benchmark::State& st) {
  Bench b("smp+can://bench?module=12&period_ms=1000");
  (void)b.hand->read(monotonicNs(), b.state);
  for (auto _ : st) {
    const Status r = b.hand->read(monotonicNs(), b.state);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_ReadNothingPending)->Unit(benchmark::kMicrosecond)->MinTime(0.2);

void BM_StateStream(benchmark::State& st) {
  const std::string uri = "smp+can://bench?module=12&period_ms=" + std::to_string(st.range(0));
  Bench b(uri.c_str());
  for (auto _ : st) {
    const std::uint64_t s0 = b.hand->counters().states;
    const std::uint64_t e0 = b.emulator.stats().states_sent;
    const TimeNs t0 = monotonicNs();
    int not_ok = 0;
    for (int k = 0; k < 2000; ++k) {
      not_ok += !b.hand->read(monotonicNs(), b.state).ok();
      sleepNs(1'000'000);
    }
    const double s = static_cast<double>(monotonicNs() - t0) * 1e-9;
    st.counters["states_per_s"] = static_cast<double>(b.hand->counters().states - s0) / s;
    st.counters["sent_per_s"] = static_cast<double>(b.emulator.stats().states_sent - e0) / s;
    st.counters["expected_per_s"] = 5.0 * 1000.0 / static_cast<double>(st.range(0));
    st.counters["not_ok"] = not_ok;
  }
}
BENCHMARK(BM_StateStream)->Arg(10)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace hil::drivers

BENCHMARK_MAIN();
