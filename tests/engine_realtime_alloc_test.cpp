// Zero heap allocations on every loop thread of the real-time runtime: the world loop's cycles
// (physics, simulated devices, emulators, stations of bench-clocked sides, links, signals, the
// frame for the supervisor) and the self-clocked arm's cycles (its station inside the FCI
// driver's callback over the libfranka stand-in). The scenario goes through a reflex, FCI's
// error recovery and a restart (tests/data/realtime/push-fci.yaml). Counted by the counting
// allocator (tests/support/alloc_counter.hpp) around each cycle through the runtime's cycle
// probe, after each loop's first 100 cycles (first-touch caches of Bullet and KDL). The run is
// recorded with the scene, so the world loop's share of it (the scene's sample ring) is counted.
#include <gtest/gtest.h>

#include <unistd.h>

#include <array>
#include <atomic>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "hil/engine/engine.hpp"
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

}  // namespace
}  // namespace hil::engine
