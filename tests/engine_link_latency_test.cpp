// link/up/latency and link/down/latency on the in-process link (lockstep): the one-way latency
// of the newest message delivered, from its sending to its delivery. With a constant 3 ms up and
// 5 ms down (no jitter) every message sent at tick k is delivered at tick k + 3 (k + 5): the
// signals are NaN until the first delivery (t = 3 ms, 5 ms) and exactly 0.003 s and 0.005 s
// after, by hand from the link's definition (in_process_link.hpp). During a 0.2 s outage in
// both directions nothing is delivered, so they keep the last value; the age of the newest
// message (link/*/delay) grows meanwhile: the latency is not the staleness.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "hil/engine/engine.hpp"
#include "hil/engine/signal_bus.hpp"
#include "hil/scenario/parser.hpp"

namespace hil::engine {
namespace {

const std::string kRoot = HIL_SOURCE_DIR;

class Watch final : public RunObserver {
 public:
  void onStart(const scenario::Scenario&, const sim::WorldView&, const SignalBus& bus) override {
    up_ = bus.find("link/up/latency");
    down_ = bus.find("link/down/latency");
    delay_ = bus.find("link/up/delay");
    ASSERT_TRUE(up_.valid());
    ASSERT_TRUE(down_.valid());
  }
  void onCycle(double t, const SignalBus& bus) override {
    const double up = bus.values(up_)[0], down = bus.values(down_)[0];
    const long ms = std::lround(t * 1e3);
    ++cycles;
    if (ms < 3) {
      nan_before_up += std::isnan(up) ? 1 : 0;
    } else if (up != 0.003) {
      ++up_wrong;
    }
    if (ms < 5) {
      nan_before_down += std::isnan(down) ? 1 : 0;
    } else if (down != 0.005) {
      ++down_wrong;
    }
    if (ms == 699) delay_in_outage = bus.values(delay_)[0];
  }
  void onEvent(const std::string&, double) override {}
  void onFinish(const ScenarioResult&) override {}

  int cycles{0}, nan_before_up{0}, nan_before_down{0}, up_wrong{0}, down_wrong{0};
  double delay_in_outage{0.0};

 private:
  SignalId up_, down_, delay_;
};

TEST(EngineLinkLatency, InProcessLatencyIsTheScriptedDelayExactly) {
  const std::string text =
      "scenario: latency\n"
      "duration: 1.0\n"
      "world: fixtures/worlds/bimanual.yaml\n"
      "link: {up: {latency: 0.003}, down: {latency: 0.005}}\n"
      "events:\n"
      "  - {id: cut, at: 0.5, action: link_outage, direction: both, duration: 0.2}\n"
      "criteria:\n"
      "  - {type: signal, signal: link/up/latency, min: 0.003, max: 0.003, during: [0.1, 1.0]}\n"
      "  - {type: signal, signal: link/down/latency, min: 0.005, max: 0.005, during: [0.1, 1.0]}\n";
  const scenario::ParseResult r =
      scenario::parseScenarioText(text, std::filesystem::path(kRoot) / "latency.yaml");
  ASSERT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors.front().str());
  Watch watch;
  RunOptions options;
  options.observer = &watch;
  const ScenarioResult result = runScenario(*r.scenario, options);
  ASSERT_TRUE(result.completed) << result.error;
  EXPECT_TRUE(result.passed());  // the criteria read the signals as scenarios do
  EXPECT_EQ(watch.cycles, 1000);
  EXPECT_EQ(watch.nan_before_up, 3);    // t = 0, 1, 2 ms
  EXPECT_EQ(watch.nan_before_down, 5);  // t = 0 .. 4 ms
  EXPECT_EQ(watch.up_wrong, 0);
  EXPECT_EQ(watch.down_wrong, 0);
  // 199 ms into the outage the newest command was sent at 0.499 s: 0.2 s old, latency 3 ms.
  EXPECT_NEAR(watch.delay_in_outage, 0.2, 1.5e-3);
}

}  // namespace
}  // namespace hil::engine
