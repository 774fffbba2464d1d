// Zero heap allocations on every loop thread of the real-time runtime: the world loop's cycles
// (physics, simulated devices, emulators, stations of bench-clocked sides, links, signals, the
// frame for the supervisor) and the self-clocked arm's cycles (its station inside the FCI
// driver's callback over the libfranka stand-in). The scenario goes through a reflex, FCI's
// error recovery and a restart (tests/data/realtime/push-fci.yaml). Counted by the counting
// allocator (tests/support/alloc_counter.hpp) around each cycle through the runtime's cycle
// probe, after each loop's first 100 cycles (first-touch caches of Bullet and KDL). The run is
// recorded with the scene, so the world loop's share of it (the scene's sample ring) is counted.
// The same for two stations over UDP (RunOptions::station, `hil station`) on two threads: both
// world loops, with the endpoint's send, service and poll, the clock and the station signals.
#include <gtest/gtest.h>

#include <unistd.h>

#include <array>
#include <atomic>
#include <filesystem>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "drivers/monotonic_clock.hpp"
#include "hil/cli/station_command.hpp"
#include "hil/engine/engine.hpp"
#include "hil/link/udp_crypto.hpp"
#include "hil/runtime/cycle_probe.hpp"
#include "hil/scenario/parser.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/stand_in_fci.hpp"

namespace hil::engine {
namespace {

const std::string kRoot = HIL_SOURCE_DIR;

class CountingProbe final : public runtime::CycleProbe {
 public:
  static constexpr int kWarmUp = 100;
  void begin(runtime::LoopKind) noexcept override { counter().emplace(); }
  void end(runtime::LoopKind loop) noexcept override {
    const auto k = static_cast<std::size_t>(loop);
    const std::size_t n = counter()->allocations();
    counter().reset();
    if (++seen()[k] <= kWarmUp) return;
    cycles[k].fetch_add(1);
    allocations[k].fetch_add(n);
  }
  std::array<std::atomic<std::size_t>, 2> cycles{}, allocations{};

 private:
  static std::optional<test::AllocationCounter>& counter() {
    thread_local std::optional<test::AllocationCounter> c;
    return c;
  }
  static std::array<int, 2>& seen() {
    thread_local std::array<int, 2> s{};
    return s;
  }
};

TEST(RealtimeAlloc, NoLoopCycleAllocates) {
  ASSERT_TRUE(test::allocationCountingActive());
  test::StandInFci fci;
  const scenario::ParseResult p =
      scenario::parseScenarioFile(kRoot + "/tests/data/realtime/push-fci.yaml");
  ASSERT_TRUE(p.ok());
  RunOptions options;
  options.emulate = true;
  // Recorded, with the scene: the world loop then also fills the scene's sample ring at 50 Hz
  // (the supervisor, which writes the file, is not a loop and is not counted).
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("hil_rt_alloc_" + std::to_string(::getpid()));
  options.record_dir = dir.string();
  CountingProbe probe;
  runtime::g_cycle_probe.store(&probe);
  const ScenarioResult r = runScenario(*p.scenario, options);
  runtime::g_cycle_probe.store(nullptr);
  std::filesystem::remove_all(dir);
  ASSERT_TRUE(r.completed) << r.error;
  ASSERT_TRUE(r.recording_error.empty()) << r.recording_error;
  // Both loops ran (the arm's loop, less the seconds of error recovery outside its callback).
  EXPECT_GT(probe.cycles[0].load(), 9'000U);
  EXPECT_GT(probe.cycles[1].load(), 5'000U);
  EXPECT_EQ(probe.allocations[0].load(), 0U) << "world loop";
  EXPECT_EQ(probe.allocations[1].load(), 0U) << "avatar right arm loop";
}

TEST(RealtimeAlloc, NoStationLoopCycleAllocates) {
  ASSERT_TRUE(test::allocationCountingActive());
  const std::string text =
      "scenario: two-stations\n"
      "duration: 3.0\n"
      "world: fixtures/worlds/bimanual.yaml\n"
      "link: {latency: 0.001, jitter: 0.0005, loss: 0.01}\n"
      "events:\n"
      "  - {id: cut, at: 1.5, action: link_outage, duration: 0.3}\n"
      "criteria:\n"
      "  - {type: no_reflex, arm: all}\n";
  const scenario::ParseResult p =
      scenario::parseScenarioText(text, std::filesystem::path(kRoot) / "two-stations.yaml");
  ASSERT_TRUE(p.ok());
  const scenario::Scenario av_sc = cli::stationPart(*p.scenario, scenario::Station::kAvatar);
  const scenario::Scenario op_sc = cli::stationPart(*p.scenario, scenario::Station::kOperator);
  const link::Key key = link::Key::random();
  const std::int64_t start_at = drivers::monotonicNs() + 1'500'000'000;
  std::promise<std::uint16_t> port;
  RunOptions av;
  av.station = RunOptions::StationRun{};
  av.station->role = scenario::Station::kAvatar;
  av.station->key = key;
  av.station->start_at = start_at;
  av.station->on_bound = [&port](std::uint16_t n) { port.set_value(n); };
  RunOptions op;
  op.station = RunOptions::StationRun{};
  op.station->role = scenario::Station::kOperator;
  op.station->key = key;
  op.station->start_at = start_at;
  CountingProbe probe;
  runtime::g_cycle_probe.store(&probe);
  ScenarioResult av_result;
  std::thread avatar([&] { av_result = runScenario(av_sc, av); });
  op.station->peer = "127.0.0.1:" + std::to_string(port.get_future().get());
  const ScenarioResult op_result = runScenario(op_sc, op);
  avatar.join();
  runtime::g_cycle_probe.store(nullptr);
  ASSERT_TRUE(op_result.completed) << op_result.error;
  ASSERT_TRUE(av_result.completed) << av_result.error;
  EXPECT_GT(probe.cycles[0].load(), 5'000U);  // both world loops, 3000 cycles each less warm-up
  EXPECT_EQ(probe.allocations[0].load(), 0U) << "the stations' world loops";
}

}  // namespace
}  // namespace hil::engine
