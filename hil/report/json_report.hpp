// `hil run --json F`: the same verdicts as the JUnit file, machine-readable, with the figures.
//
//   {
//     "format": "hil-run", "version": 1,
//     "passed": BOOL,                       // every scenario passed
//     "totals": {"scenarios", "passed", "failed", "incomplete", "criteria",
//                "criteria_passed", "criteria_failed", "simulated_s", "wall_s"},
//     "sweep": {                            // only for a seed sweep (--seeds, 2 seeds or more)
//       "seeds": [N, ...],                  // the seeds of these results, ascending
//       "scenarios": [{"name", "file", "runs", "passed", "failed", "seeds": [N],
//                      "failed_seeds": [N], "worst_seed" (N or null when all passed),
//                      "worst_completed", "worst_failed_criteria"}]   // sweep.hpp: worst
//     },
//     "scenarios": [{
//       "name", "file", "seed", "passed", "completed", "error" (string, "" when none),
//       "duration_s", "simulated_s", "wall_s", "recording" ("" when none),
//       "figures": [{"name", "value", "unit"}],
//       "criteria": [{"id", "type", "description", "passed", "expected", "actual",
//                     "t" (s or null), "message", "line", "column",
//                     "figures": [{"name", "value", "unit"}]}]
//     }]
//   }
//
// Numbers are the shortest text that reads back as the same double; NaN and infinities are
// null (JSON has no such numbers). Figures are lists, not objects, so their order is kept.
// "seed" is written exactly (a reader in JavaScript loses digits above 2^53). In a sweep,
// "scenarios" keeps one entry per run (name without the seed, "seed" says which) in the order
// run; "sweep" groups them, in the order each scenario first appears.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "hil/engine/result.hpp"
#include "hil/report/sweep.hpp"

namespace hil::report {

using engine::CriterionResult;
using engine::Figure;
using engine::ScenarioResult;

/// `text` as a JSON string literal, quotes included: " and \ escaped, control characters as
/// \n \t \r \b \f or \u00XX, U+2028/U+2029 as \u2028/\u2029 (so the text is also valid
/// JavaScript), well-formed UTF-8 kept, and every byte of invalid UTF-8 as the text `\xNN`
/// (written `\\xNN` in the literal).
[[nodiscard]] std::string jsonString(std::string_view text);

/// `v` as a JSON number (shortest round-trip form), or null when it is NaN or infinite.
[[nodiscard]] std::string jsonNumber(double v);

/// The whole document for `results`, in their order; pretty-printed, ends with a newline.
[[nodiscard]] std::string jsonReport(const std::vector<ScenarioResult>& results,
                                     RunNaming naming = {});

/// Writes jsonReport(results) to `path` atomically. Throws std::runtime_error when it cannot.
void writeJsonReport(const std::filesystem::path& path, const std::vector<ScenarioResult>& results,
                     RunNaming naming = {});

}  // namespace hil::report
