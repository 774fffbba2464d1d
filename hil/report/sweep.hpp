// Seed sweeps (`hil run --seeds`): how the runs of one scenario over several seeds are named in
// the reports, and how they are grouped, with the worst seed named.
//
// Naming. A run of a sweep (two seeds or more) is `<scenario>[seed=N]` in JUnit (suite name
// and test case class name, so CI reporters keep the seeds apart) and in progress lines; its
// files are `<stem>-seedN.html` / `.mp4` (report) and `<scenario>-seedN.mcap` (recording).
// Without a sweep (no --seeds, --seed, or --seeds naming one seed) every name is what it was
// before sweeps existed: the scenario's name, `<stem>.html`, `<scenario>.mcap`.
//
// Worst seed of a scenario: the run that broke off, else the one with most failed criteria;
// ties go to the lowest seed. No margin decides ties: the results carry no common measure of
// how close a criterion came (figures are per criterion type, in their own units), so any
// ranking by margin would compare metres with seconds. A scenario whose runs all passed has no
// worst seed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hil/engine/result.hpp"

namespace hil::report {

/// Whether run names carry their seeds (a sweep of two seeds or more).
struct RunNaming {
  bool seed_in_names{false};
};

/// `name` or `name[seed=N]`.
[[nodiscard]] std::string runName(const engine::ScenarioResult& result, RunNaming naming);
/// "" or "-seedN": what a run's files add to their stem.
[[nodiscard]] std::string runFileSuffix(std::uint64_t seed, RunNaming naming);

/// The runs of one scenario (same name and file), in the order of the results.
struct SweepGroup {
  std::string name;
  std::string file;
  std::vector<std::size_t> runs;  ///< indexes into the results
  std::size_t passed{0};
  /// Index of the worst run (see above); none when every run passed.
  std::optional<std::size_t> worst;
};

/// Groups `results` by scenario, in the order each scenario first appears.
[[nodiscard]] std::vector<SweepGroup> groupBySweep(
    const std::vector<engine::ScenarioResult>& results);

/// Failed criteria of a run; a run that broke off counts as worse than any number of them.
[[nodiscard]] std::size_t failedCriteria(const engine::ScenarioResult& result);

}  // namespace hil::report
