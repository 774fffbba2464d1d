// `hil run --json F`: the same verdicts as the JUnit file, machine-readable, with the figures.
//
//   {
//     "format": "hil-run", "version": 1,
//     "passed": BOOL,                       // every scenario passed
//     "totals": {"scenarios", "passed", "failed", "incomplete", "criteria",
//                "criteria_passed", "criteria_failed", "simulated_s", "wall_s"},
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
// "seed" is written exactly (a reader in JavaScript loses digits above 2^53).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "hil/engine/result.hpp"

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
[[nodiscard]] std::string jsonReport(const std::vector<ScenarioResult>& results);

/// Writes jsonReport(results) to `path` atomically. Throws std::runtime_error when it cannot.
void writeJsonReport(const std::filesystem::path& path, const std::vector<ScenarioResult>& results);

}  // namespace hil::report
