#include "hil/report/json_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "hil/util/text.hpp"

namespace hil::report {

using util::appendByteEscapes;
using util::appendEscaped;
using util::appendUnicodeEscape;
using util::shortestNumber;
using util::writeFileAtomically;

std::string jsonString(std::string_view text) {
  std::string out;
  out.reserve(text.size() + 2);
  out += '"';
  appendEscaped(out, text, [](std::string& o, std::int32_t cp, std::string_view bytes) {
    switch (cp) {
      case '"': o += "\\\""; return true;
      case '\\': o += "\\\\"; return true;
      case '\n': o += "\\n"; return true;
      case '\t': o += "\\t"; return true;
      case '\r': o += "\\r"; return true;
      case '\b': o += "\\b"; return true;
      case '\f': o += "\\f"; return true;
      // Valid JSON, but not in JavaScript string literals before ES2019.
      case 0x2028:
      case 0x2029: appendUnicodeEscape(o, cp); return true;
      default: break;
    }
    if (cp < 0) {
      o += '\\';  // the backslash of `\xNN`, itself escaped for JSON
      appendByteEscapes(o, bytes);
      return true;
    }
    if (cp < 0x20) {
      appendUnicodeEscape(o, cp);
      return true;
    }
    return false;
  });
  out += '"';
  return out;
}

std::string jsonNumber(double v) { return std::isfinite(v) ? shortestNumber(v) : "null"; }

namespace {

const char* boolean(bool b) { return b ? "true" : "false"; }

void figures(std::string& out, const std::vector<Figure>& list, const std::string& indent) {
  if (list.empty()) {
    out += "[]";
    return;
  }
  out += "[\n";
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Figure& f = list[i];
    out += indent + "  {\"name\": " + jsonString(f.name) + ", \"value\": " + jsonNumber(f.value) +
           ", \"unit\": " + jsonString(f.unit) + "}" + (i + 1 < list.size() ? ",\n" : "\n");
  }
  out += indent + "]";
}

void criterion(std::string& out, const CriterionResult& c, bool last) {
  const std::string in = "        ";
  out += "      {\n";
  out += in + "\"id\": " + jsonString(c.id) + ",\n";
  out += in + "\"type\": " + jsonString(c.type) + ",\n";
  out += in + "\"description\": " + jsonString(c.description) + ",\n";
  out += in + "\"passed\": " + boolean(c.passed) + ",\n";
  out += in + "\"expect_fail\": " + boolean(c.expect_fail) + ",\n";
  out += in + "\"expected\": " + jsonString(c.expected) + ",\n";
  out += in + "\"actual\": " + jsonString(c.actual) + ",\n";
  out += in + "\"t\": " + (c.t ? jsonNumber(*c.t) : std::string("null")) + ",\n";
  out += in + "\"message\": " + jsonString(c.message()) + ",\n";
  out += in + "\"line\": " + std::to_string(c.line) + ",\n";
  out += in + "\"column\": " + std::to_string(c.column) + ",\n";
  out += in + "\"figures\": ";
  figures(out, c.figures, in);
  out += "\n      }";
  out += last ? "\n" : ",\n";
}

void scenario(std::string& out, const ScenarioResult& r, bool last) {
  const std::string in = "      ";
  out += "    {\n";
  out += in + "\"name\": " + jsonString(r.name) + ",\n";
  out += in + "\"file\": " + jsonString(r.file) + ",\n";
  out += in + "\"seed\": " + std::to_string(r.seed) + ",\n";
  out += in + "\"passed\": " + boolean(r.passed()) + ",\n";
  out += in + "\"completed\": " + boolean(r.completed) + ",\n";
  out += in + "\"negative_control\": " + boolean(r.negative_control) + ",\n";
  out += in + "\"error\": " + jsonString(r.error) + ",\n";
  out += in + "\"duration_s\": " + jsonNumber(r.duration_s) + ",\n";
  out += in + "\"simulated_s\": " + jsonNumber(r.simulated_s) + ",\n";
  out += in + "\"wall_s\": " + jsonNumber(r.wall_s) + ",\n";
  out += in + "\"recording\": " + jsonString(r.recording) + ",\n";
  out += in + "\"recording_error\": " + jsonString(r.recording_error) + ",\n";
  out += in + "\"figures\": ";
  figures(out, r.figures, in);
  out += ",\n" + in + "\"criteria\": ";
  if (r.criteria.empty()) {
    out += "[]\n";
  } else {
    out += "[\n";
    for (std::size_t i = 0; i < r.criteria.size(); ++i) {
      criterion(out, r.criteria[i], i + 1 == r.criteria.size());
    }
    out += in + "]\n";
  }
  out += "    }";
  out += last ? "\n" : ",\n";
}

// The "sweep" section: one entry per scenario (json_report.hpp).
void sweep(std::string& out, const std::vector<ScenarioResult>& results) {
  std::vector<std::uint64_t> seeds;
  for (const ScenarioResult& r : results) seeds.push_back(r.seed);
  std::sort(seeds.begin(), seeds.end());
  seeds.erase(std::unique(seeds.begin(), seeds.end()), seeds.end());
  const auto list = [](const std::vector<std::uint64_t>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
    return s + "]";
  };
  out += "  \"sweep\": {\n    \"seeds\": " + list(seeds) + ",\n    \"scenarios\": ";
  const std::vector<SweepGroup> groups = groupBySweep(results);
  if (groups.empty()) {
    out += "[]\n  },\n";
    return;
  }
  out += "[\n";
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const SweepGroup& group = groups[g];
    std::vector<std::uint64_t> group_seeds;
    std::vector<std::uint64_t> failed_seeds;
    for (std::size_t i : group.runs) {
      group_seeds.push_back(results[i].seed);
      if (!results[i].passed()) failed_seeds.push_back(results[i].seed);
    }
    const std::string in = "        ";
    out += "      {\n";
    out += in + "\"name\": " + jsonString(group.name) + ",\n";
    out += in + "\"file\": " + jsonString(group.file) + ",\n";
    out += in + "\"runs\": " + std::to_string(group.runs.size()) + ",\n";
    out += in + "\"passed\": " + std::to_string(group.passed) + ",\n";
    out += in + "\"failed\": " + std::to_string(group.runs.size() - group.passed) + ",\n";
    out += in + "\"seeds\": " + list(group_seeds) + ",\n";
    out += in + "\"failed_seeds\": " + list(failed_seeds) + ",\n";
    if (group.worst) {
      const ScenarioResult& w = results[*group.worst];
      out += in + "\"worst_seed\": " + std::to_string(w.seed) + ",\n";
      out += in + "\"worst_completed\": " + boolean(w.completed) + ",\n";
      out += in + "\"worst_failed_criteria\": " + std::to_string(failedCriteria(w)) + "\n";
    } else {
      out += in + "\"worst_seed\": null,\n" + in + "\"worst_completed\": null,\n" + in +
             "\"worst_failed_criteria\": null\n";
    }
    out += std::string("      }") + (g + 1 < groups.size() ? ",\n" : "\n");
  }
  out += "    ]\n  },\n";
}

}  // namespace

std::string jsonReport(const std::vector<ScenarioResult>& results, RunNaming naming) {
  std::size_t passed = 0;
  std::size_t incomplete = 0;
  std::size_t criteria = 0;
  std::size_t criteria_passed = 0;
  double simulated = 0.0;
  double wall = 0.0;
  for (const auto& r : results) {
    passed += r.passed() ? 1 : 0;
    incomplete += r.completed ? 0 : 1;
    criteria += r.criteria.size();
    for (const auto& c : r.criteria) criteria_passed += c.passed ? 1 : 0;
    simulated += r.simulated_s;
    wall += r.wall_s;
  }
  std::string out = "{\n";
  out += "  \"format\": \"hil-run\",\n  \"version\": 1,\n";
  out += std::string("  \"passed\": ") + boolean(passed == results.size()) + ",\n";
  out += "  \"totals\": {\"scenarios\": " + std::to_string(results.size()) +
         ", \"passed\": " + std::to_string(passed) +
         ", \"failed\": " + std::to_string(results.size() - passed) +
         ", \"incomplete\": " + std::to_string(incomplete) +
         ", \"criteria\": " + std::to_string(criteria) +
         ", \"criteria_passed\": " + std::to_string(criteria_passed) +
         ", \"criteria_failed\": " + std::to_string(criteria - criteria_passed) +
         ", \"simulated_s\": " + jsonNumber(simulated) + ", \"wall_s\": " + jsonNumber(wall) +
         "},\n";
  if (naming.seed_in_names) sweep(out, results);
  out += "  \"scenarios\": ";
  if (results.empty()) {
    out += "[]\n";
  } else {
    out += "[\n";
    for (std::size_t i = 0; i < results.size(); ++i) {
      scenario(out, results[i], i + 1 == results.size());
    }
    out += "  ]\n";
  }
  out += "}\n";
  return out;
}

void writeJsonReport(const std::filesystem::path& path, const std::vector<ScenarioResult>& results,
                     RunNaming naming) {
  writeFileAtomically(path, jsonReport(results, naming));
}

}  // namespace hil::report
