// The real-time runtime's loops on this machine (hil/engine/realtime.cpp): wake-up lateness of
// the world loop and of a self-clocked FCI arm's loop (the FCI driver over the libfranka
// stand-in, tests/support/stand_in_fci.hpp), and the arm callback's compute time, which FCI
// bounds (user code has less than 300 us of its 1 ms). One run per benchmark of
// tests/data/realtime/push-fci.yaml cut to 4 s (the push, the reflex, the recovery's start),
// with and without --rt. Put a CPU hog beside it to see what --rt buys, e.g.
//   for i in 1 2; do yes > /dev/null & done; build/tests/realtime_bench; kill %1 %2
// Counters are in microseconds.
#include <benchmark/benchmark.h>

#include <string>

#include "hil/engine/engine.hpp"
#include "hil/runtime/realtime_config.hpp"
#include "hil/scenario/parser.hpp"
#include "tests/support/stand_in_fci.hpp"

namespace {

double figure(const hil::engine::ScenarioResult& r, const std::string& name) {
  for (const hil::engine::Figure& f : r.figures) {
    if (f.name == name) return f.value;
  }
  return -1.0;
}

void BM_RealtimeLoops(benchmark::State& state) {
  const bool rt = state.range(0) != 0;
  hil::test::StandInFci fci;
  hil::scenario::ParseResult p = hil::scenario::parseScenarioFile(
      std::string(HIL_SOURCE_DIR) + "/tests/data/realtime/push-fci.yaml");
  if (!p.ok()) {
    state.SkipWithError("scenario does not parse");
    return;
  }
  p.scenario->duration = 4.0;
  hil::engine::RunOptions options;
  options.emulate = true;
  options.rt.enabled = rt;
  if (rt && !hil::runtime::probeRealtime(options.rt).empty()) {
    state.SkipWithError("--rt not permitted here");
    return;
  }
  hil::engine::ScenarioResult r;
  for (auto _ : state) r = hil::engine::runScenario(*p.scenario, options);
  if (!r.completed) {
    state.SkipWithError(r.error.c_str());
    return;
  }
  for (const char* loop : {"world", "avatar_right_arm"}) {
    const std::string l = std::string("loop_") + loop;
    state.counters[std::string(loop) + "_late_p99_us"] = figure(r, l + "_late_p99") * 1e6;
    state.counters[std::string(loop) + "_late_max_us"] = figure(r, l + "_late_max") * 1e6;
    state.counters[std::string(loop) + "_compute_p99_us"] = figure(r, l + "_compute_p99") * 1e6;
    state.counters[std::string(loop) + "_overruns"] = figure(r, l + "_overruns");
  }
}
BENCHMARK(BM_RealtimeLoops)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
