// Two stations of one scenario as two real-time runs on two threads of one process, joined by
// the UDP endpoint on loopback (RunOptions::station: what `hil station` and `link: {transport:
// udp}` run), so that ThreadSanitizer sees the station runtime: each run's world loop, its
// supervisor, the endpoint in the world loop. Both take t = 0 at one CLOCK_MONOTONIC instant, so
// their bench clocks are the same clock and the true offset between them is exactly 0: each
// side's offset estimate must be within half of its smallest round trip of 0 (NTP's bound,
// udp_clock.hpp), plus the 20 us a poll's single receive stamp may be early by. The avatar fades in over 1 s and tracks the operator's still hand, nothing is
// refused, and each station judged only its own criteria (4 s of wall time plus set-up).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <future>
#include <string>
#include <thread>

#include "drivers/monotonic_clock.hpp"
#include "hil/cli/station_command.hpp"
#include "hil/engine/engine.hpp"
#include "hil/link/udp_crypto.hpp"
#include "hil/scenario/parser.hpp"
#include "tests/support/scenario_results.hpp"

namespace hil::engine {
namespace {

using test::figure;

const std::string kRoot = HIL_SOURCE_DIR;

TEST(EngineStationThreads, TwoStationsOverUdpInOneProcess) {
  const std::string text =
      "scenario: two-threads\n"
      "duration: 4.0\n"
      "world: fixtures/worlds/bimanual.yaml\n"
      "link: {latency: 0.001}\n"
      "controllers: {avatar: {init_duration: 1.0}}\n"
      "criteria:\n"
      "  - {id: teleop, type: signal, signal: avatar/right/ctrl/state, reaches: 2,\n"
      "     during: [1.1, 3.5]}\n"
      "  - {id: tracks, type: tracking, arm: avatar/right, max_error: 0.02, during: [2.5, 3.9]}\n"
      "  - {id: op-limits, type: within_limits, arm: operator/right}\n"
      "  - {type: no_reflex, arm: all}\n";
  const scenario::ParseResult r =
      scenario::parseScenarioText(text, std::filesystem::path(kRoot) / "two-threads.yaml");
  ASSERT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors.front().str());
  const scenario::Scenario av_sc = cli::stationPart(*r.scenario, scenario::Station::kAvatar);
  const scenario::Scenario op_sc = cli::stationPart(*r.scenario, scenario::Station::kOperator);
  ASSERT_EQ(av_sc.criteria.size(), 3U);  // teleop, tracks, no_reflex
  ASSERT_EQ(op_sc.criteria.size(), 2U);  // op-limits, no_reflex

  const link::Key key = link::Key::random();
  const std::int64_t start_at = drivers::monotonicNs() + 1'500'000'000;
  std::promise<std::uint16_t> port;
  RunOptions av;
  av.station = RunOptions::StationRun{};
  av.station->role = scenario::Station::kAvatar;
  av.station->bind = "127.0.0.1:0";
  av.station->key = key;
  av.station->start_at = start_at;
  av.station->on_bound = [&port](std::uint16_t p) { port.set_value(p); };
  ScenarioResult av_result;
  std::thread avatar([&] { av_result = runScenario(av_sc, av); });

  RunOptions op;
  op.station = RunOptions::StationRun{};
  op.station->role = scenario::Station::kOperator;
  op.station->key = key;
  op.station->start_at = start_at;
  op.station->peer = "127.0.0.1:" + std::to_string(port.get_future().get());
  const ScenarioResult op_result = runScenario(op_sc, op);
  avatar.join();

  for (const ScenarioResult* res : {&op_result, static_cast<const ScenarioResult*>(&av_result)}) {
    ASSERT_TRUE(res->completed) << res->error;
    for (const CriterionResult& c : res->criteria)
      EXPECT_TRUE(c.passed) << c.id << ": " << c.actual;
    EXPECT_EQ(figure(*res, "station_start_late"), 0.0);
    for (const char* side : {"left", "right"}) {
      const std::string p = std::string("udp_") + side + "_";
      const double offset = figure(*res, p + "clock_offset");
      const double rtt_min = figure(*res, p + "rtt_min");
      ASSERT_TRUE(std::isfinite(offset) && std::isfinite(rtt_min)) << side;
      // + 20 us: a poll stamps every datagram it reads with the time it began, so one that
      // arrives during the reads (microseconds) is stamped a little early.
      EXPECT_LE(std::abs(offset), rtt_min / 2 + 20e-6) << side;
    }
  }
  EXPECT_GT(figure(op_result, "udp_down_received"), 3000.0);
  EXPECT_GT(figure(av_result, "udp_up_received"), 3000.0);
  for (const char* cause : {"bad_tag", "replay", "truncated", "oversized", "malformed"}) {
    EXPECT_EQ(figure(op_result, std::string("udp_down_") + cause), 0.0) << cause;
    EXPECT_EQ(figure(av_result, std::string("udp_up_") + cause), 0.0) << cause;
  }
}

}  // namespace
}  // namespace hil::engine
