// Cost of the UDP link's real-time calls (hil/link/udp_endpoint.hpp) on 127.0.0.1.
//
// Budget (issue 17): seal+send and receive+open of one message <= 20 us each.
//   BM_SealSend      OperatorEndpoint::send of one UpMessage (285-byte datagram): serialize,
//                    seal with XChaCha20-Poly1305, one sendto. The receiver is drained outside
//                    the timing every 32 messages, so its socket buffer never fills.
//   BM_ReceiveOpen   AvatarEndpoint::poll + receive when one datagram is waiting: one recvfrom
//                    that returns it, header and length checks, open, decode, replay window,
//                    clock sample, and the recvfrom that finds nothing more (EAGAIN).
//   BM_PollNothing   poll() when nothing arrived: one recvfrom returning EAGAIN.
//   BM_Seal, BM_Open the cryptography and layout alone, without a socket (for the breakdown).
//   BM_TwoProcessOneWay  one-way latency between two processes on loopback (issue 17: p99 <
//                    0.5 ms): this process sends an UpMessage every 1 ms, as an operator station
//                    does, through an OperatorEndpoint; a forked child receives them with an
//                    AvatarEndpoint polling without pause and takes, for each, its CLOCK_MONOTONIC
//                    at the poll that delivered it minus the message's `sent` stamp (one clock on
//                    one machine: the latency itself, no estimate). Seal, sendto, the kernel's
//                    loopback, the wake-up, recvfrom, open. A station polls once per 1 ms tick,
//                    which adds up to a tick on top (link/*/latency shows that sum).
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <vector>

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include <benchmark/benchmark.h>

#include "hil/link/udp_endpoint.hpp"

namespace hil::link {
namespace {

using wire::Side;

TimeNs monoNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

struct Pair {
  Key key = Key::random();
  AvatarEndpoint avatar{{"127.0.0.1:0", "", key}};
  OperatorEndpoint op{{"127.0.0.1:0", "127.0.0.1:" + std::to_string(avatar.port()), key}};
};

UpMessage someUp(std::uint32_t seq) {
  UpMessage m;
  m.seq = seq;
  m.sent = monoNs();
  m.X_RH_d[12] = 0.4;
  m.X_RH_d[13] = -0.1;
  m.X_RH_d[14] = 0.3;
  m.hand.position_d.fill(0.2);
  m.hand_valid = true;
  return m;
}

void BM_SealSend(benchmark::State& state) {
  Pair p;
  std::uint32_t seq = 0;
  for (auto _ : state) {
    p.op.send(monoNs(), Side::kLeft, someUp(++seq));
    if (seq % 32 == 0) {
      state.PauseTiming();
      p.avatar.poll(monoNs());
      (void)p.avatar.receive(Side::kLeft);
      state.ResumeTiming();
    }
  }
  state.counters["send_failed"] = static_cast<double>(p.op.txCounters().send_failed);
}
BENCHMARK(BM_SealSend)->Unit(benchmark::kMicrosecond);

void BM_ReceiveOpen(benchmark::State& state) {
  Pair p;
  std::uint32_t seq = 0;
  std::uint64_t got = 0;
  for (auto _ : state) {
    state.PauseTiming();
    p.op.send(monoNs(), Side::kLeft, someUp(++seq));
    // Loopback delivers within the sendto; wait a little all the same so the datagram is queued.
    timespec pause{0, 2'000};
    nanosleep(&pause, nullptr);
    state.ResumeTiming();
    p.avatar.poll(monoNs());
    const std::optional<UpMessage> m = p.avatar.receive(Side::kLeft);
    benchmark::DoNotOptimize(m);
    got += m.has_value() ? 1 : 0;
  }
  state.counters["received_per_poll"] =
      benchmark::Counter(static_cast<double>(got), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_ReceiveOpen)->Unit(benchmark::kMicrosecond);

void BM_PollNothing(benchmark::State& state) {
  Pair p;
  for (auto _ : state) p.avatar.poll(monoNs());
}
BENCHMARK(BM_PollNothing)->Unit(benchmark::kMicrosecond);

void BM_Seal(benchmark::State& state) {
  Sealer sealer(Key::random());
  std::array<std::uint8_t, wire::kUpPayloadSize> payload{};
  std::array<std::uint8_t, wire::kMaxDatagramSize> d{};
  std::uint32_t seq = 0;
  for (auto _ : state) {
    wire::encodePayload(someUp(++seq), payload);
    wire::Header h;
    benchmark::DoNotOptimize(sealer.seal(h, payload, d));
  }
}
BENCHMARK(BM_Seal)->Unit(benchmark::kMicrosecond);

void BM_Open(benchmark::State& state) {
  const Key key = Key::random();
  Sealer sealer(key);
  std::array<std::uint8_t, wire::kUpPayloadSize> payload{};
  wire::encodePayload(someUp(1), payload);
  std::array<std::uint8_t, wire::kMaxDatagramSize> d{};
  wire::Header sealed;
  const std::size_t n = sealer.seal(sealed, payload, d);
  std::array<std::uint8_t, wire::kMaxPayloadSize> plain{};
  for (auto _ : state) {
    wire::Header h;
    UpMessage m;
    benchmark::DoNotOptimize(
        openDatagram(key, std::span<const std::uint8_t>(d.data(), n), n, plain, h, m));
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK(BM_Open)->Unit(benchmark::kMicrosecond);

void BM_TwoProcessOneWay(benchmark::State& state) {
  constexpr int kMessages = 3000;  // 3 s at 1 kHz
  for (auto _ : state) {
    state.PauseTiming();
    const Key key = Key::random();
    int fds[2];
    if (::pipe(fds) != 0) {
      state.SkipWithError("pipe");
      return;
    }
    // The child's socket first, so its port is known before the fork.
    auto avatar = std::make_unique<AvatarEndpoint>(UdpEndpointConfig{"127.0.0.1:0", "", key});
    const std::uint16_t port = avatar->port();
    const pid_t child = ::fork();
    if (child == 0) {
      ::close(fds[0]);
      std::vector<std::int64_t> lat;
      lat.reserve(kMessages);
      const TimeNs give_up = monoNs() + 10'000'000'000;
      while (static_cast<int>(lat.size()) < kMessages && monoNs() < give_up) {
        const TimeNs now = monoNs();
        avatar->poll(now);
        if (const std::optional<UpMessage> m = avatar->receive(Side::kLeft)) {
          lat.push_back(now - m->sent);
        }
      }
      const std::size_t bytes = lat.size() * sizeof(std::int64_t);
      (void)!::write(fds[1], lat.data(), bytes);
      ::_exit(0);
    }
    ::close(fds[1]);
    avatar.reset();
    OperatorEndpoint op({"127.0.0.1:0", "127.0.0.1:" + std::to_string(port), key});
    const TimeNs t0 = monoNs() + 100'000'000;  // the child is polling by then
    for (int k = 0; k < kMessages; ++k) {
      const TimeNs deadline = t0 + static_cast<TimeNs>(k) * 1'000'000;
      const timespec ts{static_cast<time_t>(deadline / 1'000'000'000),
                        static_cast<long>(deadline % 1'000'000'000)};
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      UpMessage m = someUp(static_cast<std::uint32_t>(k + 1));
      m.sent = monoNs();
      op.send(m.sent, Side::kLeft, m);
    }
    std::vector<std::int64_t> lat(kMessages);
    std::size_t got = 0;
    for (;;) {
      const ssize_t n = ::read(fds[0], reinterpret_cast<char*>(lat.data()) + got,
                               lat.size() * sizeof(std::int64_t) - got);
      if (n <= 0) break;
      got += static_cast<std::size_t>(n);
    }
    ::close(fds[0]);
    ::waitpid(child, nullptr, 0);
    lat.resize(got / sizeof(std::int64_t));
    state.ResumeTiming();
    if (lat.empty()) {
      state.SkipWithError("the child received nothing");
      return;
    }
    std::sort(lat.begin(), lat.end());
    const auto pct = [&lat](double q) {
      return static_cast<double>(
                 lat[static_cast<std::size_t>(q * static_cast<double>(lat.size() - 1))]) *
             1e-3;
    };
    state.counters["received"] = static_cast<double>(lat.size());
    state.counters["p50_us"] = pct(0.5);
    state.counters["p99_us"] = pct(0.99);
    state.counters["max_us"] = static_cast<double>(lat.back()) * 1e-3;
  }
}
BENCHMARK(BM_TwoProcessOneWay)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hil::link

BENCHMARK_MAIN();
