// A 20 s bimanual scenario with contacts (table-contact-feedback, stretched to 20 s: both
// stations, 4 arms, 4 F/T sensors, 2 hands, 2 gloves, the link, the modelled human, every
// criterion), against the bare physics of the same world (World::step without devices or
// gravity, the same 20 000 steps, braked as an undriven world is, and once more with the brakes
// released) in the same run, so the engine's share shows as a ratio.
// Target (issue #5): at least 20x faster than real time on one core.
// The scenario and the released bare physics run twice: with a world per station (the bench's
// layout) and with both stations in one world (before issue #17), so the split's gain shows as
// the ratio of the two (issue #17's target: at least 1.3x).
// Run: engine_bench --benchmark_repetitions=3
#include <benchmark/benchmark.h>

#include <memory>
#include <string>
#include <vector>

#include "drivers/sim/world.hpp"
#include "hil/engine/engine.hpp"
#include "hil/scenario/parser.hpp"

namespace {

hil::scenario::Scenario load() {
  hil::scenario::ParseResult r = hil::scenario::parseScenarioFile(
      std::string(HIL_SOURCE_DIR) + "/scenarios/ci/table-contact-feedback.yaml");
  hil::scenario::Scenario s = *r.scenario;
  s.duration = 20.0;
  return s;
}

void scenario20s(benchmark::State& st, hil::engine::RunOptions::WorldLayout layout) {
  const hil::scenario::Scenario s = load();
  hil::engine::RunOptions options;
  options.world_layout = layout;
  double simulated = 0.0;
  for (auto _ : st) {
    const hil::engine::ScenarioResult r = hil::engine::runScenario(s, options);
    if (!r.completed) st.SkipWithError(r.error.c_str());
    simulated += r.simulated_s;
    benchmark::DoNotOptimize(r.criteria.size());
  }
  st.counters["realtime_factor"] =
      benchmark::Counter(simulated, benchmark::Counter::kIsRate);  // simulated s per wall s
}
void BM_Scenario20s(benchmark::State& st) {
  scenario20s(st, hil::engine::RunOptions::WorldLayout::kPerStation);
}
BENCHMARK(BM_Scenario20s)->Unit(benchmark::kMillisecond)->UseRealTime();
void BM_Scenario20sOneWorld(benchmark::State& st) {
  scenario20s(st, hil::engine::RunOptions::WorldLayout::kShared);
}
BENCHMARK(BM_Scenario20sOneWorld)->Unit(benchmark::kMillisecond)->UseRealTime();

// Bare physics of the scenario's world: without devices nothing holds the arms, so gravity is
// off (as in sim_world_bench): the solver steps the same bodies and contact pairs, only the
// devices' and the engine's work is missing. `release_brakes`: as the scenario's devices keep
// them while the arms move; braked, the world solves 28 brake rows (7 per arm) every step that
// the scenario does not, so the released world is the closer baseline for its physics.
void barePhysics20s(benchmark::State& st, bool release_brakes, bool per_station = false) {
  const hil::scenario::Scenario s = load();
  double simulated = 0.0;
  for (auto _ : st) {
    st.PauseTiming();
    hil::sim::WorldDescription d = hil::sim::loadWorldFile(s.world.string());
    d.gravity_W.setZero();
    std::vector<std::unique_ptr<hil::sim::World>> worlds;
    if (per_station) {
      for (const auto station : {hil::sim::Station::kOperator, hil::sim::Station::kAvatar}) {
        worlds.push_back(std::make_unique<hil::sim::World>(hil::sim::stationWorld(d, station)));
      }
    } else {
      worlds.push_back(std::make_unique<hil::sim::World>(d));
    }
    for (auto& world : worlds) {
      for (int k = 0; release_brakes && k < world->armCount(); ++k) {
        world->setArmBrakes(hil::sim::ArmId{k}, hil::sim::Vector7d::Zero());
      }
    }
    st.ResumeTiming();
    for (int k = 0; k < 20000; ++k) {
      for (auto& world : worlds) world->step();
    }
    simulated += 20.0;
  }
  st.counters["realtime_factor"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
void BM_BarePhysics20s(benchmark::State& st) { barePhysics20s(st, false); }
BENCHMARK(BM_BarePhysics20s)->Unit(benchmark::kMillisecond)->UseRealTime();
void BM_BarePhysicsReleased20s(benchmark::State& st) { barePhysics20s(st, true); }
BENCHMARK(BM_BarePhysicsReleased20s)->Unit(benchmark::kMillisecond)->UseRealTime();
void BM_BarePhysicsReleasedPerStation20s(benchmark::State& st) { barePhysics20s(st, true, true); }
BENCHMARK(BM_BarePhysicsReleasedPerStation20s)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
