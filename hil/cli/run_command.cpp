#include "hil/cli/run_command.hpp"

#include <iostream>
#include <stdexcept>

#include "hil/cli/batch.hpp"
#include "hil/cli/commands.hpp"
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
  if (!options.shard.empty()) {
    try {
      files = shard(files, parseShard(options.shard));
    } catch (const std::invalid_argument& e) {
      err << "hil run: --shard " << e.what() << '\n';
      return 2;
    }
  }
  if (options.jobs == 0) {
    err << "hil run: --jobs must be at least 1\n";
    return 2;
  }

  RunOptions run_options;
  run_options.record_dir = options.record_dir;
  run_options.realtime = options.realtime;
  run_options.seed = options.seed;
  run_options.stop = &stopRequested;
  run_options.emulate = options.emulate;

  // Everything is validated, and every bench built once without its real devices, before
  // anything runs: a mistake in the last file must not cost the time of the first ones, and a
  // real device is opened once, by the run (checkRunnable never opens one).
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

  const RunOne run_one = [&run_options, &options](const fs::path& file) {
    scenario::ParseResult parsed = scenario::parseScenarioFile(file);
    if (!parsed.ok()) {
      ScenarioResult r;
      r.name = file.stem().string();
      r.file = file.string();
      r.error = parsed.errors.empty() ? "could not be read" : parsed.errors.front().str();
      return r;
    }
    if (options.report_dir.empty()) return engine::runScenario(*parsed.scenario, run_options);
    // One observer per scenario, made here so that it lives in the process that runs it (a
    // child with --jobs > 1); it writes the scenario's page when the run ends.
    report::ReportObserver observer(report::ReportOptions{options.report_dir});
    RunOptions with_report = run_options;
    with_report.observer = &observer;
    return engine::runScenario(*parsed.scenario, with_report);
  };
  BatchOptions batch;
  batch.jobs = options.jobs;
  batch.progress = options.progress ? &err : nullptr;
  const BatchResult results = runBatch(files, run_one, batch);

  if (!options.junit.empty()) writeJunit(options.junit, results.results);
  if (!options.json.empty()) writeJsonReport(options.json, results.results);
  if (!options.report_dir.empty()) report::writeReportIndex(options.report_dir, results.results);
  printSummary(out, results.results);
  for (const ScenarioResult& r : results.results) {
    if (!r.passed()) return 1;
  }
  return results.interrupted_by != 0 ? 1 : 0;
}

}  // namespace hil::cli
