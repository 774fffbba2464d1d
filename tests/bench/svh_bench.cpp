// Cost of SvhHand's loop calls against a running SvhEmulator over a pseudo-terminal, the reply
// round trip, and the emulator sustaining the hand's command rates.
//
// Budget: one read() + write() well under 50 us of a 1 ms cycle.
//   BM_ReadWriteRound      write() (one 72-byte set-targets-all frame) + read() (drains the
//                          reply to the previous frame, parses it, converts to rad and A), with
//                          1 ms (untimed) between rounds so a reply is waiting, as at a loop
//                          deadline.
//   BM_ReadNothingPending  read() alone when nothing arrived (a loop faster than the replies).
//   BM_ReplyRoundTrip      write(), then read() in a tight loop until the reply is in: the pty
//                          and the emulator's wake-up; what a real hand adds is 2 x 782 us of
//                          wire time plus its own processing.
//   BM_EmulatorCommandRate/<period_us>  commands for 2 s on absolute deadlines every period
//                          (8000 us = the ROS 2 driver's 125 Hz; 782 us = one frame's wire
//                          time, the most the serial line carries), reports the replies per
//                          second the driver received (achieved_hz) against the commands sent.
#include <cstdint>
#include <string>

#include <benchmark/benchmark.h>

#include "drivers/monotonic_clock.hpp"
#include "drivers/svh/svh_emulator.hpp"
#include "drivers/svh/svh_hand.hpp"

namespace hil::drivers {
namespace {

struct Bench {
  explicit Bench(TimeNs min_command_interval = svh::kFrameWireTimeNs) {
    SvhHandConfig c;
    c.uri = "svh://" + emulator.slavePath();
    c.min_command_interval = min_command_interval;
    hand = std::make_unique<SvhHand>("bench/svh", c);
    hand->configure();
    hand->activate();
    for (std::size_t i = 0; i < svh::kChannels; ++i) {
      cmd.position_d[i] = 0.3 * hand->channel(i).position_max;
    }
  }
  ~Bench() { hand.reset(); }
  svh::SvhEmulator emulator;
  std::unique_ptr<SvhHand> hand;
  HandCommand cmd;
  HandState state;
};

void BM_ReadWriteRound(benchmark::State& st) {
  Bench b;
  std::uint64_t fresh = 0;
  int not_ok = 0;
  for (auto _ : st) {
    st.PauseTiming();
    const std::uint64_t before = b.hand->counters().feedback_received;
    sleepNs(1'000'000);
    st.ResumeTiming();
    const Status w = b.hand->write(monotonicNs(), b.cmd);
    const Status r = b.hand->read(monotonicNs(), b.state);
    benchmark::DoNotOptimize(w);
    benchmark::DoNotOptimize(b.state);
    not_ok += !(w.ok() && r.ok());
    fresh += b.hand->counters().feedback_received - before;
  }
  st.counters["fresh_per_round"] =
      benchmark::Counter(static_cast<double>(fresh), benchmark::Counter::kAvgIterations);
  st.counters["not_ok"] = not_ok;
}
BENCHMARK(BM_ReadWriteRound)->Unit(benchmark::kMicrosecond)->Iterations(2000);

void BM_ReadNothingPending(benchmark::State& st) {
  Bench b;
  (void)b.hand->read(monotonicNs(), b.state);
  for (auto _ : st) {
    const Status r = b.hand->read(monotonicNs(), b.state);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(b.state);
  }
}
BENCHMARK(BM_ReadNothingPending)->Unit(benchmark::kMicrosecond)->MinTime(0.2);

void BM_ReplyRoundTrip(benchmark::State& st) {
  Bench b(0);
  int lost = 0;
  for (auto _ : st) {
    const std::uint64_t before = b.hand->counters().feedback_received;
    (void)b.hand->write(monotonicNs(), b.cmd);
    const TimeNs t0 = monotonicNs();
    while (b.hand->counters().feedback_received == before) {
      (void)b.hand->read(monotonicNs(), b.state);
      if (monotonicNs() - t0 > 50'000'000) {
        ++lost;
        break;
      }
    }
  }
  st.counters["lost"] = lost;
}
BENCHMARK(BM_ReplyRoundTrip)->Unit(benchmark::kMicrosecond)->Iterations(2000);

void BM_EmulatorCommandRate(benchmark::State& st) {
  const TimeNs period = st.range(0) * 1000;
  for (auto _ : st) {
    Bench b(0);
    const svh::SvhEmulatorStats e0 = b.emulator.stats();
    const std::uint64_t sent0 = b.hand->counters().frames_sent;
    const std::uint64_t got0 = b.hand->counters().feedback_received;
    const TimeNs t0 = monotonicNs();
    const TimeNs window = 2'000'000'000;
    TimeNs next = t0;
    int not_ok = 0;
    while (next - t0 < window) {
      not_ok += !b.hand->write(monotonicNs(), b.cmd).ok();
      not_ok += !b.hand->read(monotonicNs(), b.state).ok();
      next += period;
      sleepUntilNs(next);
    }
    const double seconds = static_cast<double>(monotonicNs() - t0) * 1e-9;
    const std::uint64_t sent = b.hand->counters().frames_sent - sent0;
    // Collect the last replies (this read may also send a feedback poll; it is not counted).
    sleepUntilNs(monotonicNs() + 5'000'000);
    (void)b.hand->read(monotonicNs(), b.state);
    const SvhCounters& c = b.hand->counters();
    st.counters["commanded_hz"] = static_cast<double>(sent) / seconds;
    st.counters["achieved_hz"] = static_cast<double>(c.feedback_received - got0) / seconds;
    st.counters["lost"] =
        static_cast<double>(sent) - static_cast<double>(c.feedback_received - got0);
    st.counters["not_ok"] = not_ok;
    st.counters["tx_skipped"] = static_cast<double>(c.tx_skipped);
    const svh::SvhEmulatorStats e1 = b.emulator.stats();
    st.counters["emu_received"] = static_cast<double>(e1.frames_received - e0.frames_received);
    st.counters["emu_replied"] = static_cast<double>(e1.replies_sent - e0.replies_sent);
  }
}
BENCHMARK(BM_EmulatorCommandRate)
    ->Arg(8000)
    ->Arg(782)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
}  // namespace hil::drivers

BENCHMARK_MAIN();
