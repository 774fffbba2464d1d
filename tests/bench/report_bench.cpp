// The report of a 20 s scenario: the observer's whole share of a `hil run --report` (20,000
// onCycle calls reducing the key signals, scene snapshots every 100 ms, two events, then
// onFinish: key frames rendered and encoded, the page with the embedded uPlot written). The
// physics is not run: the signal bus of table-contact-feedback's stations is filled with
// moving values and the bimanual world stands still, so only the report's work is timed.
// Target: < 5 s. No video (ffmpeg is not a CI dependency). Run: report_bench
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>

#include <unistd.h>

#include "drivers/sim/world.hpp"
#include "hil/engine/signal_bus.hpp"
#include "hil/report/report_observer.hpp"
#include "hil/scenario/parser.hpp"
#include "hil/scenario/signals.hpp"

namespace {

namespace fs = std::filesystem;

void BM_Report20sScenario(benchmark::State& st) {
  hil::scenario::ParseResult parsed = hil::scenario::parseScenarioFile(
      std::string(HIL_SOURCE_DIR) + "/scenarios/ci/table-contact-feedback.yaml");
  if (!parsed.ok()) {
    st.SkipWithError("cannot read the scenario");
    return;
  }
  hil::scenario::Scenario sc = *parsed.scenario;
  sc.duration = 20.0;
  const hil::sim::World world(hil::sim::loadWorldFile(sc.world.string()));
  hil::engine::SignalBus bus;
  for (const auto& info : hil::scenario::listSignals(sc.stations)) (void)bus.add(info);
  const fs::path dir =
      fs::temp_directory_path() / ("hil_report_bench_" + std::to_string(::getpid()));
  hil::engine::ScenarioResult result;
  result.name = sc.name;
  result.completed = true;
  result.duration_s = result.simulated_s = sc.duration;
  std::size_t page_bytes = 0;
  for (auto _ : st) {
    hil::report::ReportOptions options;
    options.dir = dir;
    options.video = false;
    hil::report::ReportObserver observer(options);
    observer.onStart(sc, world, bus);
    for (int k = 0; k < 20000; ++k) {
      const double t = k * 1e-3;
      for (std::size_t i = 0; i < bus.size(); ++i) {
        const auto v = bus.values(hil::engine::SignalId{static_cast<int>(i)});
        for (std::size_t j = 0; j < v.size(); ++j)
          v[j] = 0.3 * std::sin(t + 0.1 * static_cast<double>(i + j));
      }
      observer.onCycle(t, bus);
      if (k == 5000) observer.onEvent("contact", t);
      if (k == 12000) observer.onEvent("release", t);
    }
    observer.onFinish(result);
    page_bytes = fs::file_size(observer.pagePath());
  }
  st.counters["page_bytes"] = static_cast<double>(page_bytes);
  fs::remove_all(dir);
}
BENCHMARK(BM_Report20sScenario)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
