// The FCI server's own work per 1 ms cycle (hil/devices/fci_server.hpp): beforeStep (TCP
// service, the datagrams drained, the motion step writing the SimArm) plus afterStep (the
// state read, the RobotState datagram filled, encoded and sent), with a client on loopback
// answering every state in a torque motion (external controller, the most common libfranka
// use) or in a joint position motion (the internal impedance controller and the desired pose
// through the model). The physics step between them and the client's work are not timed.
//
// Budget (issue 16): p99 <= 100 us per arm per cycle, so four arms fit one core. Reported as
// manual time per cycle plus p50_us / p99_us counters over the run. BM_StateStreamJitter: the
// stream's period as a client sees it (below).
#include <arpa/inet.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>

#include "drivers/monotonic_clock.hpp"
#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/world.hpp"
#include "hil/devices/fci_server.hpp"
#include "tests/support/fci_test_client.hpp"
#include "tests/support/served_panda.hpp"

namespace hil::devices {
namespace {

void serverCycle(benchmark::State& state, std::uint32_t controller, std::uint32_t generator,
                 std::uint32_t address) {
  test::ServedPandaRig rig(address);
  sim::World& world = rig.world;
  FciServer& server = rig.server;
  std::vector<double> cycle_us;
  cycle_us.reserve(1'000'000);
  auto step = [&](bool timed) {
    const TimeNs t0 = drivers::monotonicNs();
    server.beforeStep(world.time());
    const TimeNs t1 = drivers::monotonicNs();
    world.step();
    const TimeNs t2 = drivers::monotonicNs();
    server.afterStep(world.time());
    const TimeNs t3 = drivers::monotonicNs();
    const double us = static_cast<double>((t1 - t0) + (t3 - t2)) * 1e-3;
    if (timed) {
      state.SetIterationTime(us * 1e-6);
      if (cycle_us.size() < cycle_us.capacity()) cycle_us.push_back(us);
    }
  };
  in_addr ip{};
  ip.s_addr = htonl(address);
  char text[INET_ADDRSTRLEN];
  ::inet_ntop(AF_INET, &ip, text, sizeof text);
  test::FciTestClient client(text, 1337);
  std::vector<std::uint8_t> p(4);
  test::putAt(p.data(), 0, std::uint16_t{5});
  test::putAt(p.data(), 2, client.udpPort());
  client.request(0, p);
  step(false);
  if (!client.receive()) {
    state.SkipWithError("no Connect response");
    return;
  }
  test::State s;
  (void)client.receiveState(s);
  std::vector<std::uint8_t> move(56, 0);
  test::putAt(move.data(), 0, controller);
  test::putAt(move.data(), 4, generator);
  for (std::size_t i = 0; i < 6; ++i) test::putAt(move.data(), 8 + 8 * i, 1.0);
  client.request(1, move);
  step(false);
  (void)client.receive();
  std::array<double, 7> hold{};
  (void)client.newestState(s, 100);
  for (std::size_t i = 0; i < 7; ++i) hold[i] = s.q(i);
  for (auto _ : state) {
    test::CommandOut out;
    out.message_id(s.message_id());
    out.q_c(hold);
    client.send(out);
    step(true);
    if (!client.newestState(s, 100) || s.robot_mode() != 2) {
      state.SkipWithError("the motion ended");
      return;
    }
  }
  std::sort(cycle_us.begin(), cycle_us.end());
  if (!cycle_us.empty()) {
    state.counters["p50_us"] = cycle_us[cycle_us.size() / 2];
    state.counters["p99_us"] = cycle_us[cycle_us.size() * 99 / 100];
    state.counters["max_us"] = cycle_us.back();
  }
  state.counters["missed"] = static_cast<double>(server.stats().missed_commands);
}

void BM_ServerCycleTorqueMotion(benchmark::State& state) {
  serverCycle(state, 2, 1, 0x7F001201);  // external controller, joint velocity; 127.0.18.1
}
BENCHMARK(BM_ServerCycleTorqueMotion)->UseManualTime()->Unit(benchmark::kMicrosecond);

void BM_ServerCycleJointPositionMotion(benchmark::State& state) {
  serverCycle(state, 0, 0, 0x7F001202);  // joint impedance, joint position; 127.0.18.2
}
BENCHMARK(BM_ServerCycleJointPositionMotion)->UseManualTime()->Unit(benchmark::kMicrosecond);

// The state stream's period as a client sees it: the world and the server stepped at 1 kHz
// against absolute wall-clock deadlines in a thread (as `hil emulate` steps them), the client
// timing the arrival of each RobotState. Reports the deviation of the arrival intervals from
// 1 ms (p50, p99, max) over 2 s; the target is p99 <= 200 us (not a real-time kernel here).
void BM_StateStreamJitter(benchmark::State& state) {
  test::ServedPandaRig rig(0x7F001203);  // 127.0.18.3
  sim::World& world = rig.world;
  FciServer& server = rig.server;
  std::atomic<bool> stop{false};
  std::thread loop([&] {
    TimeNs deadline = drivers::monotonicNs();
    while (!stop.load()) {
      server.beforeStep(world.time());
      world.step();
      server.afterStep(world.time());
      deadline += 1'000'000;
      drivers::sleepUntilNs(deadline);
    }
  });
  test::FciTestClient client("127.0.18.3", 1337);
  std::vector<double> dev_us;
  if (client.connect(5)) {
    test::State s;
    for (auto _ : state) {
      dev_us.clear();
      (void)client.receiveState(s);
      TimeNs last = drivers::monotonicNs();
      for (int i = 0; i < 2000; ++i) {
        if (!client.receiveState(s)) break;
        const TimeNs now = drivers::monotonicNs();
        dev_us.push_back(std::abs(static_cast<double>(now - last - 1'000'000)) * 1e-3);
        last = now;
      }
    }
  } else {
    state.SkipWithError("no Connect response");
  }
  stop.store(true);
  loop.join();
  std::sort(dev_us.begin(), dev_us.end());
  if (!dev_us.empty()) {
    state.counters["p50_us"] = dev_us[dev_us.size() / 2];
    state.counters["p99_us"] = dev_us[dev_us.size() * 99 / 100];
    state.counters["max_us"] = dev_us.back();
  }
}
BENCHMARK(BM_StateStreamJitter)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hil::devices

BENCHMARK_MAIN();
