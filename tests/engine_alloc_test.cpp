// The scenario engine's loop allocates nothing once warmed up: a whole bimanual cycle (events,
// the modelled human, both stations with the paper's controllers, faults, the link, signals,
// conditions, criteria, physics) runs without touching the heap. An observer opens the
// counting window after a warm-up second and reads it after every cycle, so it sees exactly
// the cycles from then to the last one, including a reflex, an automatic recovery and a sensor fault.
//
// Bullet itself allocates when a compound pair (URDF links are compounds) appears or goes, and
// whenever a list (overlapping pairs, manifolds, islands, contact rows) grows past its largest
// size so far: World registers its own allocation-free compound algorithm and sizes those lists
// at construction (drivers/sim/bullet/compound_pair_algorithm.hpp: CompoundPairAlgorithm;
// drivers/sim/world_build.cpp: sizeSolverArrays).
// HIL_ALLOC_SCENARIO=<set>/<file>.yaml runs the second test on another scenario (every file of
// scenarios/ci and scenarios/safety passed when this was written).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "hil/engine/engine.hpp"
#include "hil/scenario/parser.hpp"
#include "tests/support/alloc_counter.hpp"

namespace hil::engine {
namespace {

class CountingObserver final : public RunObserver {
 public:
  void onStart(const scenario::Scenario&, const sim::WorldView&, const SignalBus&) override {}
  void onCycle(double t, const SignalBus&) override {
    if (!counter_ && t >= 1.0) counter_.emplace();
    // Read at every cycle, so what the engine allocates after the last one (verdict strings,
    // tear-down) is not counted: that is off the loop.
    if (counter_) allocations_ = counter_->allocations();
    ++cycles_;
  }
  void onEvent(const std::string&, double) override {}
  void onFinish(const ScenarioResult&) override { counter_.reset(); }
  std::size_t allocations_{0};
  std::size_t cycles_{0};

 private:
  std::optional<test::AllocationCounter> counter_;
};

scenario::Scenario load(const std::string& name) {
  scenario::ParseResult r =
      scenario::parseScenarioFile(std::string(HIL_SOURCE_DIR) + "/scenarios/" + name);
  EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors.front().str());
  return *r.scenario;
}

TEST(EngineAlloc, PushReflexRecoveryRunsWithoutAllocating) {
  ASSERT_TRUE(test::allocationCountingActive());
  scenario::Scenario s = load("safety/push-reflex-recovery.yaml");
  s.duration = 12.0;  // push at 5 s, reflex, recovery, fade: all inside the window
  CountingObserver observer;
  RunOptions options;
  options.observer = &observer;
  const ScenarioResult r = runScenario(s, options);
  ASSERT_TRUE(r.completed) << r.error;
  EXPECT_EQ(observer.cycles_, 12000u);
  EXPECT_EQ(observer.allocations_, 0u);
}

TEST(EngineAlloc, SensorFaultsAndLinkOutageRunWithoutAllocating) {
  ASSERT_TRUE(test::allocationCountingActive());
  scenario::Scenario s = load(std::getenv("HIL_ALLOC_SCENARIO") ? std::getenv("HIL_ALLOC_SCENARIO")
                                                                : "safety/ft-sensor-faults.yaml");
  CountingObserver observer;
  RunOptions options;
  options.observer = &observer;
  const ScenarioResult r = runScenario(s, options);
  ASSERT_TRUE(r.completed) << r.error;
  EXPECT_EQ(observer.allocations_, 0u);
}

// Recording with the scene (the default 50 Hz): the loop formats and writes every signal and
// the scene's transforms and contacts without allocating per cycle; writing a chunk may allocate
// a bounded number of times (its index entry, hil/record/README.md), so the count is held to
// two per chunk the file can hold (4 MiB chunks or 1 s of log time, whichever comes first).
TEST(EngineAlloc, RecordingWithTheSceneAllocatesPerChunkOnly) {
  ASSERT_TRUE(test::allocationCountingActive());
  scenario::Scenario s = load("safety/push-reflex-recovery.yaml");
  s.duration = 4.0;
  CountingObserver observer;
  RunOptions options;
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("hil_engine_alloc_" + std::to_string(getpid()));
  options.record_dir = dir.string();
  options.observer = &observer;
  const ScenarioResult r = runScenario(s, options);
  ASSERT_TRUE(r.completed) << r.error;
  ASSERT_TRUE(r.recording_error.empty()) << r.recording_error;
  const auto bytes = std::filesystem::file_size(r.recording);
  std::filesystem::remove_all(dir);
  const std::size_t chunks = static_cast<std::size_t>(bytes >> 22U) + 4;
  EXPECT_GT(bytes, 20'000'000U);  // the scene's 150 transform messages are in it
  EXPECT_LE(observer.allocations_, 2 * chunks)
      << "over the last 3 s (3000 cycles, 150 scene instants), file of " << bytes << " bytes";
}

}  // namespace
}  // namespace hil::engine
