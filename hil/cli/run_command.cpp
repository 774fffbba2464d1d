#include "hil/cli/run_command.hpp"

#include <algorithm>
#include <iostream>
#include <optional>
#include <stdexcept>

#include "hil/cli/batch.hpp"
#include "hil/cli/commands.hpp"
#include "hil/cli/two_stations.hpp"
#include "hil/engine/engine.hpp"
#include "hil/report/json_report.hpp"
#include "hil/report/junit.hpp"
#include "hil/report/report_observer.hpp"
#include "hil/report/report_page.hpp"
#include "hil/report/summary.hpp"
#include "hil/scenario/parser.hpp"

namespace hil::cli {

namespace fs = std::filesystem;
using engine::RunOptions;
using engine::SetupError;
using report::printSummary;
using report::writeJsonReport;
using report::writeJunit;

int runCommand(const RunCommandOptions& options, std::ostream& out, std::ostream& err) {
  std::vector<std::string> errors;
  std::vector<fs::path> files = cli::collectScenarioFiles(options.paths, errors);
  for (const std::string& e : errors) err << e << '\n';
  if (!errors.empty()) return 2;
  if (options.seed && options.seeds) {
    err << "hil run: --seed and --seeds exclude each other (--seeds " << *options.seeds
        << " already names every seed to run)\n";
    return 2;
  }
  std::vector<std::uint64_t> seeds;
  if (options.seeds) {
    try {
      seeds = parseSeedList(*options.seeds);
    } catch (const std::invalid_argument& e) {
      err << "hil run: --seeds " << e.what() << '\n';
      return 2;
    }
  }
  if (options.seed) seeds = {*options.seed};
  // One seed is `--seed`: today's names exactly. Two or more: a sweep (report/sweep.hpp).
  const report::RunNaming naming{seeds.size() > 1};
  std::vector<RunItem> runs = sweepRuns(files, seeds);
  if (!options.shard.empty()) {
    try {
      runs = shardRuns(std::move(runs), parseShard(options.shard));
    } catch (const std::invalid_argument& e) {
      err << "hil run: --shard " << e.what() << '\n';
      return 2;
    }
  }
  // This shard's files, each once, for the checks below.
  files.clear();
  for (const RunItem& r : runs) {
    if (std::find(files.begin(), files.end(), r.file) == files.end()) files.push_back(r.file);
  }
  if (options.jobs == 0) {
    err << "hil run: --jobs must be at least 1\n";
    return 2;
  }

  RunOptions run_options;
  run_options.record_dir = options.record_dir;
  run_options.scene_rate_hz = options.scene_rate_hz;
  run_options.realtime = options.realtime;
  run_options.stop = &stopRequested;
  run_options.emulate = options.emulate;
  run_options.rt = options.rt;
  if (options.rt.enabled && !options.rt.enforce) {
    if (const std::string why = runtime::probeRealtime(options.rt); !why.empty()) {
      err << "hil run: --rt: " << why << "; the loops run without real-time scheduling "
          << "(--rt=enforce refuses to run instead)\n";
    }
  }

  // Everything is validated, and every bench built once without its real devices, before
  // anything runs: a mistake in the last file must not cost the time of the first ones, and a
  // real device is opened once, by the run (checkRunnable never opens one). Checked with the
  // file's own seed: what the seed changes (noise, jitter) cannot make a bench unbuildable.
  bool bad = false;
  for (const fs::path& f : files) {
    scenario::ParseResult parsed = scenario::parseScenarioFile(f);
    for (const scenario::Diagnostic& d : parsed.errors) err << d.str() << '\n';
    if (!parsed.ok()) {
      bad = true;
      continue;
    }
    try {
      engine::checkRunnable(*parsed.scenario, run_options);
    } catch (const SetupError& e) {
      err << e.what() << '\n';
      bad = true;
    }
  }
  if (bad) return 2;

  const RunItemFn run_one = [&run_options, &options, naming](const RunItem& item) {
    const fs::path& file = item.file;
    scenario::ParseResult parsed = scenario::parseScenarioFile(file);
    if (!parsed.ok()) {
      ScenarioResult r;
      r.name = file.stem().string();
      r.file = file.string();
      r.seed = item.seed.value_or(0);
      r.error = parsed.errors.empty() ? "could not be read" : parsed.errors.front().str();
      return r;
    }
    RunOptions this_run = run_options;
    this_run.seed = item.seed;
    const std::uint64_t seed = item.seed.value_or(parsed.scenario->seed);
    const std::string suffix = report::runFileSuffix(seed, naming);
    // The engine writes <record_dir>/<scenario>.mcap; in a sweep each run records into a
    // folder of its own (so runs in parallel never share a file) and its file is then moved
    // to <record_dir>/<scenario>-seedN.mcap. A run killed before the move leaves its file in
    // that folder, `.<scenario>-seedN.partial/`.
    fs::path partial;
    if (!options.record_dir.empty() && naming.seed_in_names) {
      partial = fs::path(options.record_dir) / ("." + parsed.scenario->name + suffix + ".partial");
      this_run.record_dir = partial.string();
    }
    std::optional<report::ReportObserver> observer;
    if (!options.report_dir.empty()) {
      // One observer per run, made here so that it lives in the process that runs it (a
      // child with --jobs > 1); it writes the run's page when the run ends.
      report::ReportOptions report_options;
      report_options.dir = options.report_dir;
      report_options.file_suffix = suffix;
      observer.emplace(report_options);
      this_run.observer = &*observer;
    }
    ScenarioResult result = parsed.scenario->link.transport == scenario::LinkTransport::kUdp
                                ? runTwoStations(*parsed.scenario, this_run, selfExecutable())
                                : engine::runScenario(*parsed.scenario, this_run);
    if (!partial.empty() && !result.recording.empty()) {
      const fs::path moved =
          fs::path(options.record_dir) / (parsed.scenario->name + suffix + ".mcap");
      std::error_code ec;
      fs::rename(result.recording, moved, ec);
      if (!ec) {
        result.recording = moved.string();
        fs::remove(partial, ec);  // empty now; an error leaves only an empty folder
      } else {
        result.figures.push_back(
            {"recording not moved to " + moved.string() + ": " + ec.message(), 0.0, ""});
      }
    }
    return result;
  };
  BatchOptions batch;
  batch.jobs = options.jobs;
  batch.progress = options.progress ? &err : nullptr;
  batch.seed_in_names = naming.seed_in_names;
  const BatchResult results = runBatch(runs, run_one, batch);

  if (!options.junit.empty()) writeJunit(options.junit, results.results, naming);
  if (!options.json.empty()) writeJsonReport(options.json, results.results, naming);
  if (!options.report_dir.empty()) {
    report::writeReportIndex(options.report_dir, results.results, naming);
  }
  printSummary(out, results.results, naming);
  for (const ScenarioResult& r : results.results) {
    if (!r.passed()) return 1;
  }
  return results.interrupted_by != 0 ? 1 : 0;
}

}  // namespace hil::cli
