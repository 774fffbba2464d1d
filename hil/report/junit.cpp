#include "hil/report/junit.hpp"

#include <cmath>
#include <cstddef>

#include "hil/util/text.hpp"

namespace hil::report {

using util::appendByteEscapes;
using util::appendEscaped;
using util::fixedNumber;
using util::shortestNumber;
using util::writeFileAtomically;

std::string xmlEscape(std::string_view text, XmlContext context) {
  const bool attribute = context == XmlContext::attribute;
  std::string out;
  out.reserve(text.size() + text.size() / 8);
  appendEscaped(out, text, [attribute](std::string& o, std::int32_t cp, std::string_view bytes) {
    switch (cp) {
      case '&': o += "&amp;"; return true;
      case '<': o += "&lt;"; return true;
      // '>' only matters in "]]>", but escaping it always costs nothing.
      case '>': o += "&gt;"; return true;
      case '"': o += "&quot;"; return true;
      case '\'': o += "&apos;"; return true;
      case '\t': o += attribute ? "&#9;" : "\t"; return true;
      case '\n': o += attribute ? "&#10;" : "\n"; return true;
      case '\r': o += "&#13;"; return true;
      default: break;
    }
    // Not a Char of XML 1.0, so no way to write them, not even as &#N;: the other C0 controls,
    // U+FFFE, U+FFFF, and bytes that are not UTF-8.
    if (cp < 0x20 || cp == 0xFFFE || cp == 0xFFFF) {
      appendByteEscapes(o, bytes);
      return true;
    }
    return false;
  });
  return out;
}

namespace {

// JUnit's time is a decimal number of seconds; a NaN or negative wall time (a clock that
// failed) is written as 0 so schema-checking readers do not reject the whole file.
std::string seconds(double s) { return fixedNumber(std::isfinite(s) && s > 0 ? s : 0.0, 3); }

std::string figureValue(const Figure& f) {
  std::string v = shortestNumber(f.value);
  if (!f.unit.empty()) v += " " + f.unit;
  return v;
}

std::string figureLines(const std::vector<Figure>& figures) {
  std::string s;
  for (const Figure& f : figures) s += f.name + " = " + figureValue(f) + "\n";
  return s;
}

std::string suiteName(const ScenarioResult& r, RunNaming naming) {
  // A child process that died before reporting leaves no name (batch.cpp fills in the file's
  // stem, but keep the document valid whatever the caller passes).
  if (!r.name.empty()) return runName(r, naming);
  ScenarioResult named;
  named.name = std::filesystem::path(r.file).stem().string();
  named.seed = r.seed;
  return runName(named, naming);
}

void attr(std::string& out, const char* name, std::string_view value) {
  out += ' ';
  out += name;
  out += "=\"";
  out += xmlEscape(value);
  out += '"';
}

void property(std::string& out, std::string_view name, std::string_view value) {
  out += "      <property";
  attr(out, "name", name);
  attr(out, "value", value);
  out += "/>\n";
}

// A negative control has one test case more, `expect`, whose failure counts as one.
std::size_t testCount(const ScenarioResult& r) {
  return r.criteria.size() + 1 + (r.negative_control ? 1 : 0) + (r.recording_error.empty() ? 0 : 1);
}

std::size_t failureCount(const ScenarioResult& r) {
  const bool expect_failed = r.negative_control && !r.expectationMismatch().empty();
  return failedCriteria(r) + (expect_failed ? 1 : 0) + (r.recording_error.empty() ? 0 : 1);
}

std::string expectedFailures(const ScenarioResult& r) {
  std::string ids;
  for (const CriterionResult& c : r.criteria) {
    if (c.expect_fail) ids += (ids.empty() ? "" : ", ") + c.id;
  }
  return ids;
}

void writeSuite(std::string& out, const ScenarioResult& r, RunNaming naming) {
  const std::string name = suiteName(r, naming);
  out += "  <testsuite";
  attr(out, "name", name);
  attr(out, "tests", std::to_string(testCount(r)));
  attr(out, "failures", std::to_string(failureCount(r)));
  attr(out, "errors", r.completed ? "0" : "1");
  attr(out, "skipped", "0");
  attr(out, "time", seconds(r.wall_s));
  out += ">\n    <properties>\n";
  property(out, "file", r.file);
  property(out, "seed", std::to_string(r.seed));
  property(out, "duration_s", shortestNumber(r.duration_s));
  property(out, "simulated_s", shortestNumber(r.simulated_s));
  property(out, "completed", r.completed ? "true" : "false");
  if (r.negative_control) property(out, "expect.fail", expectedFailures(r));
  if (!r.recording.empty()) property(out, "recording", r.recording);
  for (const Figure& f : r.figures) property(out, "figure." + f.name, figureValue(f));
  out += "    </properties>\n";

  for (const CriterionResult& c : r.criteria) {
    out += "    <testcase";
    attr(out, "classname", name);
    attr(out, "name", c.id);
    attr(out, "time", "0");  // criteria are judged over the whole run, not timed one by one
    out += ">\n";
    const std::string message = c.message();
    if (!c.passed) {
      std::string body = r.file + ":" + std::to_string(c.line) + ":" + std::to_string(c.column) +
                         ": " + c.type + " criterion '" + c.id + "' failed\n";
      if (!c.description.empty()) body += c.description + "\n";
      body += message + "\n" + figureLines(c.figures);
      if (c.expect_fail) {
        body += "(expected: this scenario is a negative control that needs '" + c.id +
                "' to fail; its verdict is the 'expect' test case)\n";
      }
      out += "      <failure";
      attr(out, "message", message);
      attr(out, "type", c.type);
      out += ">" + xmlEscape(body, XmlContext::text) + "</failure>\n";
    }
    // Passing criteria show their actual values too, so a CI page tells how close they came.
    out += "      <system-out>" +
           xmlEscape(message + "\n" + figureLines(c.figures), XmlContext::text) + "</system-out>\n";
    out += "    </testcase>\n";
  }

  if (r.negative_control) {
    // The scenario's own verdict: exactly the listed criteria failed.
    out += "    <testcase";
    attr(out, "classname", name);
    attr(out, "name", "expect");
    attr(out, "time", "0");
    const std::string mismatch = r.expectationMismatch();
    if (mismatch.empty()) {
      out += ">\n      <system-out>" +
             xmlEscape("expected to fail: " + expectedFailures(r) + "; exactly these failed\n",
                       XmlContext::text) +
             "</system-out>\n    </testcase>\n";
    } else {
      out += ">\n      <failure";
      attr(out, "message", mismatch);
      attr(out, "type", "expect");
      out += ">" + xmlEscape(r.file + ": negative control: " + mismatch + "\n", XmlContext::text) +
             "</failure>\n    </testcase>\n";
    }
  }

  if (!r.recording_error.empty()) {
    // Only when it failed: a run's cases are its criteria and `completed` otherwise.
    out += "    <testcase";
    attr(out, "classname", name);
    attr(out, "name", "recording");
    attr(out, "time", "0");
    out += ">\n      <failure";
    attr(out, "message", r.recording_error);
    attr(out, "type", "recording");
    out += ">" + xmlEscape(r.recording + ": " + r.recording_error + "\n", XmlContext::text) +
           "</failure>\n    </testcase>\n";
  }

  out += "    <testcase";
  attr(out, "classname", name);
  attr(out, "name", "completed");
  attr(out, "time", seconds(r.wall_s));
  if (r.completed) {
    out += "/>\n";
  } else {
    const std::string error = r.error.empty() ? std::string("the run broke off") : r.error;
    out += ">\n      <error";
    attr(out, "message", error);
    attr(out, "type", "incomplete");
    out += ">" +
           xmlEscape("the run broke off at t = " + fixedNumber(r.simulated_s, 3) + " s of " +
                         fixedNumber(r.duration_s, 3) + " s: " + error + "\n",
                     XmlContext::text) +
           "</error>\n    </testcase>\n";
  }
  out += "  </testsuite>\n";
}

}  // namespace

std::string junitXml(const std::vector<ScenarioResult>& results, RunNaming naming) {
  std::size_t tests = 0;
  std::size_t failures = 0;
  std::size_t errors = 0;
  double wall = 0.0;
  for (const auto& r : results) {
    tests += testCount(r);
    failures += failureCount(r);
    errors += r.completed ? 0 : 1;
    if (std::isfinite(r.wall_s) && r.wall_s > 0) wall += r.wall_s;
  }
  std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites";
  attr(out, "name", "hil");
  attr(out, "tests", std::to_string(tests));
  attr(out, "failures", std::to_string(failures));
  attr(out, "errors", std::to_string(errors));
  attr(out, "time", seconds(wall));
  out += ">\n";
  for (const auto& r : results) writeSuite(out, r, naming);
  out += "</testsuites>\n";
  return out;
}

void writeJunit(const std::filesystem::path& path, const std::vector<ScenarioResult>& results,
                RunNaming naming) {
  writeFileAtomically(path, junitXml(results, naming));
}

}  // namespace hil::report
