// JUnit XML for `hil run --junit F` (SCENARIOS.md "The command"): one <testsuite> per
// scenario, one <testcase> per criterion and a `completed` case that fails when the run broke
// off. The layout is the one Jenkins, GitLab and GitHub test reporters read:
//
//   <testsuites name="hil" tests= failures= errors= time=>
//     <testsuite name=SCENARIO tests= failures= errors= skipped="0" time=WALL_S>
//       (a seed sweep: name=SCENARIO[seed=N], and every classname likewise; sweep.hpp)
//       <properties> file, seed, duration_s, simulated_s, completed, [recording],
//                    figure.NAME = "VALUE[ UNIT]" for every scenario figure </properties>
//       <testcase classname=SCENARIO name=CRITERION_ID time="0">
//         [<failure message="expected …, actual …, at t = …" type=CRITERION_TYPE>
//            FILE:LINE:COLUMN, description, figures</failure>]
//         <system-out>expected …, actual …; the criterion's figures</system-out>
//       </testcase>
//       <testcase classname=SCENARIO name="completed" time=WALL_S>
//         [<error message=ERROR type="incomplete">where it broke off</error>]
//       </testcase>
//     </testsuite>
//   </testsuites>
//
// A criterion that does not hold is a <failure>; a run that broke off is an <error> (JUnit's
// "the test could not run as intended"), so `failures` counts unmet criteria and `errors`
// counts broken-off runs. Both make CI reporters show the case as failed.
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

/// Where escaped text goes: attribute values, or character data between tags.
enum class XmlContext { attribute, text };

/// Escapes `text` for XML 1.0: & < > " ' as entities; carriage return as &#13; (a literal one
/// would read back as a line feed); in attribute values also tab and line feed as &#9; and
/// &#10; (attribute value normalisation would turn them into spaces), while character data
/// keeps them as they are, so failure messages stay readable in the file; every byte XML 1.0
/// cannot carry at all (other control characters, invalid UTF-8, U+FFFE, U+FFFF) as the text
/// `\xNN`. Well-formed non-ASCII UTF-8 is kept as it is.
[[nodiscard]] std::string xmlEscape(std::string_view text,
                                    XmlContext context = XmlContext::attribute);

/// The JUnit document for `results`, in their order. UTF-8, ends with a newline.
[[nodiscard]] std::string junitXml(const std::vector<ScenarioResult>& results,
                                   RunNaming naming = {});

/// Writes junitXml(results) to `path` atomically (writeFileAtomically). Throws
/// std::runtime_error naming the path when it cannot.
void writeJunit(const std::filesystem::path& path, const std::vector<ScenarioResult>& results,
                RunNaming naming = {});

}  // namespace hil::report
