// The plain-text table `hil run` prints when it is done:
//
//   scenario              criteria  simulated s    wall s     RTF  result
//   push-reflex-recovery       3/3       20.000     1.250    16.0  PASS
//   link-outage-hold           1/2        5.000     0.400    12.5  FAIL
//       FAIL back (recovered): expected back in teleop within 8.000 s, actual never, at t = 5.200 s
//   2 scenarios: 1 passed, 1 failed; 4/5 criteria passed; 25.000 s simulated in 1.650 s
//
// RTF is the real-time factor, simulated / wall ("-" when the wall time is 0). Under a row
// come its failed criteria and, for a run that broke off, where and why. Text from scenario
// files and results is made safe for a terminal: control characters and invalid UTF-8 are
// written as `\xNN`, so a name cannot move the cursor or change colours.
#pragma once

#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include "hil/engine/result.hpp"

namespace hil::report {

using engine::CriterionResult;
using engine::Figure;
using engine::ScenarioResult;

/// `text` with every control character (C0, DEL, C1) and every byte of invalid UTF-8
/// replaced by `\xNN`.
[[nodiscard]] std::string terminalSafe(std::string_view text);

/// The table above, for `results` in their order, ending with a newline.
[[nodiscard]] std::string summaryTable(const std::vector<ScenarioResult>& results);

/// Writes summaryTable(results) to `out`.
void printSummary(std::ostream& out, const std::vector<ScenarioResult>& results);

}  // namespace hil::report
