// A SenseGlove in the loop: scenarios/hil/gloves-grasp-carry.yaml, whose right glove is
// `senseglove://right`, run with --emulate --realtime: the SenseGlove driver (drivers/senseglove)
// with its worker thread, over the SGCore stand-in in its paced mode (tests/support/sgcore_shim),
// whose glove is a simulated DK1 in the scenario's own world, pumped by the world loop; its
// samples are judged on the wall clock. The person wearing the glove is the modelled one, with
// the flexion script of scenarios/ci/grasp-carry-bar.yaml (the all-simulated twin of this
// scenario), inserted here as the tests' stand-in for the person.
//
// What is checked: the scenario's criteria pass as they do in the twin (the brake engages on
// the simulated tube through the real driver's SendHaptics path, the tube is held and carried);
// and a glove that falls silent (SenseCom stops delivering) is named by devices-answer within
// 100 ms, the run completing without a hang. Not built where the real SGCore is.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <optional>
#include <string>

#include "hil/engine/engine.hpp"
#include "hil/scenario/parser.hpp"
#include "tests/support/stand_in_glove.hpp"

namespace hil::engine {
namespace {

const std::string kRoot = HIL_SOURCE_DIR;

scenario::Scenario withThePersonsFingers() {
  const std::string file = kRoot + "/scenarios/hil/gloves-grasp-carry.yaml";
  std::ifstream in(file);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string last_key = "      - {t: 11.0, offset: [0.0, 0.09, 0.01]}\n";
  EXPECT_NE(text.find(last_key), std::string::npos);
  text.insert(text.find(last_key) + last_key.size(),
              "    fingers:\n"
              "      - {t: 0.0, flexion: 0.0}\n"
              "      - {t: 5.5, flexion: 0.0}\n"
              "      - {t: 7.0, flexion: [0.2, 1.0, 1.0, 1.0, 1.0]}\n");
  const scenario::ParseResult p = scenario::parseScenarioText(text, file);
  EXPECT_TRUE(p.ok()) << (p.errors.empty() ? "" : p.errors.front().str());
  return *p.scenario;
}

/// --emulate --realtime, with `fault` (if any) at an emulator.
RunOptions inRealTime(std::optional<RunOptions::EmulatorFault> fault = std::nullopt) {
  RunOptions options;
  options.emulate = true;
  options.realtime = 1.0;
  if (fault) options.emulator_faults.push_back(*fault);
  return options;
}

class RealtimeGlove : public ::testing::Test {
 protected:
  test::StandInGlove glove_;
};

TEST_F(RealtimeGlove, TheShippedGloveScenarioPassesThroughTheSenseGloveDriver) {
  const scenario::Scenario sc = withThePersonsFingers();
  const RunOptions options = inRealTime();
  ASSERT_NO_THROW(checkRunnable(sc, options));
  const ScenarioResult r = runScenario(sc, options);
  ASSERT_TRUE(r.completed) << r.error;
  for (const CriterionResult& c : r.criteria) EXPECT_TRUE(c.passed) << c.id << ": " << c.actual;
  ASSERT_EQ(r.criteria.back().id, "devices-answer");
  // Real time: 13 s of scenario in 13 s of wall time, give or take the set-up.
  EXPECT_GT(r.wall_s, 13.0 * 0.95);
  EXPECT_LT(r.wall_s, 13.0 * 1.05 + 2.0);
}

TEST_F(RealtimeGlove, ASilentGloveIsNamedWithin100Ms) {
  scenario::Scenario sc = withThePersonsFingers();
  sc.duration = 4.0;  // before the grasp: only the watch is at stake
  const ScenarioResult r = runScenario(
      sc, inRealTime({{"operator/right/glove", RunOptions::EmulatorFault::Kind::kSilent, 2.0}}));
  ASSERT_TRUE(r.completed) << r.error;
  const CriterionResult& d = r.criteria.back();
  ASSERT_EQ(d.id, "devices-answer");
  EXPECT_FALSE(d.passed);
  EXPECT_NE(d.actual.find("operator/right/glove stopped answering"), std::string::npos) << d.actual;
  ASSERT_TRUE(d.t.has_value());
  // The driver's 80 ms freshness timeout on the wall clock, plus its 2 ms poll and a cycle.
  EXPECT_GE(*d.t, 2.0 + 0.08 - 0.005);
  EXPECT_LE(*d.t, 2.0 + 0.1) << d.actual;
}

// A fault for a device that is not emulated (the left glove is simulated): the run does not
// start, says why, and still reports its criteria (a set-up failure of the real-time runtime
// once left the supervisor's copies unset, and finishing the criteria crashed).
TEST_F(RealtimeGlove, AFaultForADeviceNotEmulatedStopsTheRunBeforeItStarts) {
  const scenario::Scenario sc = withThePersonsFingers();
  const ScenarioResult r = runScenario(
      sc, inRealTime({{"operator/left/glove", RunOptions::EmulatorFault::Kind::kSilent, 1.0}}));
  EXPECT_FALSE(r.completed);
  EXPECT_NE(r.error.find("'operator/left/glove' is not emulated in this run"), std::string::npos)
      << r.error;
  EXPECT_EQ(r.criteria.size(), sc.criteria.size());  // the watch never started: not among them
}

}  // namespace
}  // namespace hil::engine
