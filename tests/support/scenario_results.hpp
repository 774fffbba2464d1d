// What the engine's scenario tests share: loading a scenario of the repository, reading a
// figure of a result, and comparing a run's verdicts with its all-simulated twin's.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "hil/engine/engine.hpp"
#include "hil/scenario/parser.hpp"

namespace hil::test {

/// A scenario file of the repository (path relative to its root), parsed; a parse error fails
/// the test that asked.
inline scenario::Scenario loadScenario(const std::string& relative) {
  const scenario::ParseResult r =
      scenario::parseScenarioFile(std::string(HIL_SOURCE_DIR) + "/" + relative);
  EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors.front().str());
  return *r.scenario;
}

/// The result's figure of that name; NaN if it has none (every comparison with it fails).
inline double figure(const engine::ScenarioResult& r, const std::string& name) {
  for (const engine::Figure& f : r.figures) {
    if (f.name == name) return f.value;
  }
  return std::nan("");
}

/// The twin's criteria, verdict by verdict, then the real-time run's own: every device answered.
inline void expectTheTwinsVerdicts(const engine::ScenarioResult& r,
                                   const engine::ScenarioResult& twin) {
  ASSERT_EQ(r.criteria.size(), twin.criteria.size() + 1);
  EXPECT_EQ(r.criteria.back().id, "devices-answer");
  EXPECT_TRUE(r.criteria.back().passed) << r.criteria.back().actual;
  for (std::size_t i = 0; i < twin.criteria.size(); ++i) {
    EXPECT_EQ(r.criteria[i].passed, twin.criteria[i].passed)
        << r.criteria[i].id << ": " << r.criteria[i].actual << " (twin: " << twin.criteria[i].actual
        << ")";
  }
}

}  // namespace hil::test
