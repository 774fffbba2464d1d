// The scenario engine: builds the bench a scenario describes (world, devices simulated or real,
// both stations, the link, the modelled human), runs it in lockstep at 1 kHz, fires the events,
// evaluates the criteria online and records every signal at its rate.
//
// One cycle at simulated time t (the order is the lockstep contract of drivers/sim/README.md):
//   1. time-triggered events due at t fire; the actions in force apply (pushes, moves, link
//      changes, faults, stops, stalls)
//   2. the modelled human pulls each simulated operator handle toward its target
//   3. each operator side: newest avatar message -> station step -> message up the link
//   4. each avatar side: newest operator message -> station step -> message down the link
//   5. the signals are updated; condition triggers see them (rising edge, then `delay`); the
//      criteria observe; signals due at their rate are recorded
//   6. one physics step (1 ms)
//
// Bad input (SetupError) is found before anything runs: checkRunnable builds the bench and
// resolves every name without stepping it.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>

#include "hil/engine/result.hpp"
#include "hil/engine/run_observer.hpp"
#include "hil/scenario/scenario.hpp"

namespace hil::engine {

/// A scenario that parses but cannot run here: `file:line:column: message`.
class SetupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RunOptions {
  /// Write `<record_dir>/<scenario name>.mcap` with every signal; empty: no recording.
  std::string record_dir;
  /// 0: as fast as the CPU allows; otherwise pace to the wall clock, `realtime` simulated
  /// seconds per wall second (1 = real time), with absolute deadlines.
  double realtime{0.0};
  /// Replaces the scenario's seed.
  std::optional<std::uint64_t> seed;
  /// Polled every cycle: true breaks the run off (SIGINT/SIGTERM, see batch.hpp's
  /// stopRequested); the recording is closed and the result says why.
  bool (*stop)() noexcept {nullptr};
  /// Called about once per simulated second with the simulated time [s] (not on the loop's
  /// time budget: keep it cheap).
  std::function<void(double)> progress;
  /// Sees the run (report, viewer); may be null. Must outlive runScenario.
  RunObserver* observer{nullptr};
};

/// Runs one scenario to its end (or until it breaks off). Never throws: a failure to set up
/// or to run becomes a not-completed result with the reason.
[[nodiscard]] ScenarioResult runScenario(const scenario::Scenario& scenario,
                                         const RunOptions& options = {});

/// Builds the bench without stepping it. @throws SetupError naming the file and position.
void checkRunnable(const scenario::Scenario& scenario);

}  // namespace hil::engine
