// The plain-text table `hil run` prints when it is done:
//
//   scenario              criteria  simulated s    wall s     RTF  result
//   push-reflex-recovery       3/3       20.000     1.250    16.0  PASS
//   link-outage-hold           1/2        5.000     0.400    12.5  FAIL
//       FAIL back (recovered): expected back in teleop within 8.000 s, actual never, at t = 5.200 s
//   2 scenarios: 1 passed, 1 failed; 4/5 criteria passed; 25.000 s simulated in 1.650 s
//
// A seed sweep (`--seeds`, two seeds or more) prints one row per scenario instead, and under a
// failing one its failed seeds and the worst seed's failures (sweep.hpp says which is worst):
//
//   scenario         runs  passed  failed  criteria failed  worst seed  result
//   grasp-carry-bar    10       7       3                3           1  FAIL
//       failed on seeds 1, 3, 5; the worst, seed 1:
//         FAIL brakes-on (brake): expected ..., actual 'touch' never fired
//   20 runs (2 scenarios, 10 seeds): 17 passed, 3 failed; 77/80 criteria passed; ...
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
#include "hil/report/sweep.hpp"

namespace hil::report {

using engine::CriterionResult;
using engine::Figure;
using engine::ScenarioResult;

/// `text` with every control character (C0, DEL, C1) and every byte of invalid UTF-8
/// replaced by `\xNN`.
[[nodiscard]] std::string terminalSafe(std::string_view text);

/// The table above, for `results` in their order, ending with a newline.
[[nodiscard]] std::string summaryTable(const std::vector<ScenarioResult>& results);

/// The sweep table above (one row per scenario).
[[nodiscard]] std::string sweepSummaryTable(const std::vector<ScenarioResult>& results);
/// summaryTable, or sweepSummaryTable for a sweep.
[[nodiscard]] std::string summaryTable(const std::vector<ScenarioResult>& results,
                                       RunNaming naming);

/// Writes summaryTable(results, naming) to `out`.
void printSummary(std::ostream& out, const std::vector<ScenarioResult>& results,
                  RunNaming naming = {});

}  // namespace hil::report
