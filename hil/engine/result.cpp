#include "hil/engine/result.hpp"

#include <cstdio>

namespace hil::engine {

std::string CriterionResult::message() const {
  std::string m = "expected " + expected + ", actual " + actual;
  if (t) {
    char buf[48];
    std::snprintf(buf, sizeof buf, ", at t = %.3f s", *t);
    m += buf;
  }
  return m;
}

std::string ScenarioResult::expectationMismatch() const {
  std::string listed, unexpected_pass, unexpected_fail;
  const auto add = [](std::string& list, const std::string& id) {
    list += (list.empty() ? "" : ", ") + id;
  };
  for (const CriterionResult& c : criteria) {
    if (c.expect_fail) add(listed, c.id);
    if (c.expect_fail && c.passed) add(unexpected_pass, c.id);
    if (!c.expect_fail && !c.passed) add(unexpected_fail, c.id);
  }
  if (unexpected_pass.empty() && unexpected_fail.empty()) return "";
  std::string m = "expected to fail: " + (listed.empty() ? std::string("none") : listed);
  if (!unexpected_pass.empty()) m += "; passed, expected to fail: " + unexpected_pass;
  if (!unexpected_fail.empty()) m += "; failed, not expected to: " + unexpected_fail;
  return m;
}

}  // namespace hil::engine
