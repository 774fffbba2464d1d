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
#include <time.h>

#include <array>
#include <cstdint>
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

}  // namespace
}  // namespace hil::link

BENCHMARK_MAIN();
