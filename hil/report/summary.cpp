#include "hil/report/summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <ostream>

#include "hil/util/text.hpp"

namespace hil::report {

using util::appendByteEscapes;
using util::appendEscaped;
using util::fixedNumber;

std::string terminalSafe(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  appendEscaped(out, text, [](std::string& o, std::int32_t cp, std::string_view bytes) {
    // C1 controls (U+0080..U+009F) matter too: some terminals take U+009B as CSI.
    if (cp < 0x20 || cp == 0x7F || (cp >= 0x80 && cp <= 0x9F)) {
      appendByteEscapes(o, bytes);
      return true;
    }
    return false;
  });
  return out;
}

namespace {

// Columns on a terminal: one per code point. (East Asian wide characters take two, which
// only misaligns a table whose names use them; it cannot lose text.)
std::size_t columns(std::string_view s) {
  return static_cast<std::size_t>(std::count_if(
      s.begin(), s.end(), [](char c) { return (static_cast<unsigned char>(c) & 0xC0) != 0x80; }));
}

std::string padRight(const std::string& s, std::size_t width) {
  const std::size_t w = columns(s);
  return w >= width ? s : s + std::string(width - w, ' ');
}

std::string padLeft(const std::string& s, std::size_t width) {
  const std::size_t w = columns(s);
  return w >= width ? s : std::string(width - w, ' ') + s;
}

std::string displayName(const ScenarioResult& r) {
  return terminalSafe(r.name.empty() ? r.file : r.name);
}

std::string rtf(const ScenarioResult& r) {
  if (!(std::isfinite(r.wall_s) && r.wall_s > 0 && std::isfinite(r.simulated_s))) return "-";
  return fixedNumber(r.simulated_s / r.wall_s, 1);
}

void appendFailures(std::string& out, const ScenarioResult& r, const std::string& indent) {
  for (const auto& c : r.criteria) {
    if (c.passed && c.expect_fail) {
      out += indent + "PASS " + terminalSafe(c.id) + " (" + terminalSafe(c.type) +
             "), expected to fail (negative control): " + terminalSafe(c.message()) + "\n";
    }
    if (c.passed) continue;
    out += indent + "FAIL " + terminalSafe(c.id) + " (" + terminalSafe(c.type) +
           "): " + terminalSafe(c.message()) +
           (c.expect_fail ? " [expected: negative control]" : "") + "\n";
  }
  if (!r.recording_error.empty()) {
    out += indent + "RECORDING FAILED: " + terminalSafe(r.recording_error) + "\n";
  }
  if (!r.completed) {
    out += indent + "broke off at t = " + fixedNumber(r.simulated_s, 3) + " s of " +
           fixedNumber(r.duration_s, 3) +
           " s: " + terminalSafe(r.error.empty() ? std::string("no reason given") : r.error) + "\n";
  }
}

std::string plural(std::size_t n, const char* word) {
  return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
}

}  // namespace

std::string summaryTable(const std::vector<ScenarioResult>& results) {
  std::size_t name_width = columns("scenario");
  for (const auto& r : results) name_width = std::max(name_width, columns(displayName(r)));

  std::string out =
      padRight("scenario", name_width) + "  criteria  simulated s    wall s     RTF  result\n";
  std::size_t passed = 0;
  std::size_t criteria = 0;
  std::size_t criteria_passed = 0;
  double simulated = 0.0;
  double wall = 0.0;
  for (const auto& r : results) {
    std::size_t ok = 0;
    for (const auto& c : r.criteria) ok += c.passed ? 1 : 0;
    passed += r.passed() ? 1 : 0;
    criteria += r.criteria.size();
    criteria_passed += ok;
    simulated += r.simulated_s;
    wall += r.wall_s;
    out += padRight(displayName(r), name_width) + "  " +
           padLeft(std::to_string(ok) + "/" + std::to_string(r.criteria.size()), 8) + "  " +
           padLeft(fixedNumber(r.simulated_s, 3), 11) + "  " +
           padLeft(fixedNumber(r.wall_s, 3), 8) + "  " + padLeft(rtf(r), 6) + "  " +
           (r.passed() ? "PASS" : "FAIL") + "\n";
    appendFailures(out, r, "    ");
  }
  out += plural(results.size(), "scenario") + ": " + std::to_string(passed) + " passed, " +
         std::to_string(results.size() - passed) + " failed; " + std::to_string(criteria_passed) +
         "/" + std::to_string(criteria) + " criteria passed; " + fixedNumber(simulated, 3) +
         " s simulated in " + fixedNumber(wall, 3) + " s\n";
  return out;
}

std::string sweepSummaryTable(const std::vector<ScenarioResult>& results) {
  const std::vector<SweepGroup> groups = groupBySweep(results);
  std::size_t name_width = columns("scenario");
  for (const SweepGroup& g : groups) {
    name_width = std::max(name_width, columns(terminalSafe(g.name.empty() ? g.file : g.name)));
  }
  std::string out = padRight("scenario", name_width) +
                    "  runs  passed  failed  criteria failed  worst seed  result\n";
  std::size_t passed = 0;
  std::size_t criteria = 0;
  std::size_t criteria_passed = 0;
  double simulated = 0.0;
  double wall = 0.0;
  std::vector<std::uint64_t> seeds;
  for (const auto& r : results) {
    passed += r.passed() ? 1 : 0;
    criteria += r.criteria.size();
    criteria_passed += r.criteria.size() - failedCriteria(r);
    simulated += r.simulated_s;
    wall += r.wall_s;
    if (std::find(seeds.begin(), seeds.end(), r.seed) == seeds.end()) seeds.push_back(r.seed);
  }
  for (const SweepGroup& g : groups) {
    std::size_t failed_criteria = 0;
    std::string failed_seeds;
    for (std::size_t i : g.runs) {
      failed_criteria += failedCriteria(results[i]);
      if (!results[i].passed())
        failed_seeds += (failed_seeds.empty() ? "" : ", ") + std::to_string(results[i].seed);
    }
    const std::string worst = g.worst ? std::to_string(results[*g.worst].seed) : "-";
    out += padRight(terminalSafe(g.name.empty() ? g.file : g.name), name_width) + "  " +
           padLeft(std::to_string(g.runs.size()), 4) + "  " + padLeft(std::to_string(g.passed), 6) +
           "  " + padLeft(std::to_string(g.runs.size() - g.passed), 6) + "  " +
           padLeft(std::to_string(failed_criteria), 15) + "  " + padLeft(worst, 10) + "  " +
           (g.worst ? "FAIL" : "PASS") + "\n";
    if (g.worst) {
      const ScenarioResult& w = results[*g.worst];
      out += "    failed on seed" + std::string(g.runs.size() - g.passed == 1 ? " " : "s ") +
             failed_seeds + "; the worst, seed " + std::to_string(w.seed) + ":\n";
      appendFailures(out, w, "      ");
    }
  }
  out += plural(results.size(), "run") + " (" + plural(groups.size(), "scenario") + ", " +
         plural(seeds.size(), "seed") + "): " + std::to_string(passed) + " passed, " +
         std::to_string(results.size() - passed) + " failed; " + std::to_string(criteria_passed) +
         "/" + std::to_string(criteria) + " criteria passed; " + fixedNumber(simulated, 3) +
         " s simulated in " + fixedNumber(wall, 3) + " s\n";
  return out;
}

std::string summaryTable(const std::vector<ScenarioResult>& results, RunNaming naming) {
  return naming.seed_in_names ? sweepSummaryTable(results) : summaryTable(results);
}

void printSummary(std::ostream& out, const std::vector<ScenarioResult>& results, RunNaming naming) {
  out << summaryTable(results, naming);
}

}  // namespace hil::report
