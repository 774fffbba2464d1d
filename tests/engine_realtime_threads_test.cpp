// The real-time runtime (hil/engine/realtime.cpp) with a self-clocked arm: the avatar's right
// arm is `fci://` behind the FCI driver (drivers/fci) over the libfranka stand-in in its paced
// mode (tests/support/franka_shim), whose robot is a simulated Panda of the scenario's own world
// served by a SimArmPort; its wrist sensor is `hexe://` behind the RDT driver against the RDT
// emulator of the same world, over loopback UDP. The driver's loop runs on its own thread and
// the station steps inside its callback; the world loop and the supervisor run on theirs.
//
// What is checked: the run takes the wall time it simulates (within 5 %), its criteria verdicts
// are those of the all-simulated twin run in lockstep (tests/data/realtime/push-{sim,fci}.yaml),
// the arm's loop really ran at 1 kHz on the device's clock, and a wire that goes silent mid-run
// puts the station in its safe state within 100 ms, named in the result, without a hang.
//
// Not built where the real libfranka is (HIL_HAVE_FRANKA): this binary links the stand-in, and
// the real driver would clash with it (tests/CMakeLists.txt).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <string>

#include "hil/engine/engine.hpp"
#include "hil/runtime/realtime_config.hpp"
#include "hil/scenario/parser.hpp"
#include "tests/support/stand_in_fci.hpp"

namespace hil::engine {
namespace {

const std::string kRoot = HIL_SOURCE_DIR;

scenario::Scenario load(const std::string& relative) {
  const scenario::ParseResult r = scenario::parseScenarioFile(kRoot + "/" + relative);
  EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors.front().str());
  return *r.scenario;
}

double figure(const ScenarioResult& r, const std::string& name) {
  for (const Figure& f : r.figures) {
    if (f.name == name) return f.value;
  }
  return std::nan("");
}

class RealtimeFci : public ::testing::Test {
 protected:
  test::StandInFci fci_;
};

TEST_F(RealtimeFci, SelfClockedArmRunsInRealTimeWithItsTwinsVerdicts) {
  const scenario::Scenario sim = load("tests/data/realtime/push-sim.yaml");
  const scenario::Scenario fci = load("tests/data/realtime/push-fci.yaml");
  RunOptions options;
  options.emulate = true;
  ASSERT_NO_THROW(checkRunnable(fci, options));
  const ScenarioResult twin = runScenario(sim, options);
  ASSERT_TRUE(twin.completed) << twin.error;
  // With --rt where this process may have it (as root in CI), without where not: the run is
  // the same either way, only its figures say which.
  options.rt.enabled = true;
  const bool rt_permitted = runtime::probeRealtime(options.rt).empty();
  const ScenarioResult r = runScenario(fci, options);
  ASSERT_TRUE(r.completed) << r.error;
  EXPECT_EQ(figure(r, "rt_loops"), rt_permitted ? 2.0 : 0.0);  // the world's and the arm's
  EXPECT_EQ(figure(r, "rt_memory_locked"), rt_permitted ? 1.0 : 0.0);
  for (const Figure& f : r.figures)
    std::cout << "  " << f.name << " = " << f.value << ' ' << f.unit << '\n';  // NOLINT

  // Real time: the 10 s scenario takes 10 s of wall time, set-up excluded (within 5 %).
  EXPECT_NEAR(r.simulated_s, 10.0, 1e-9);
  const double cycles = figure(r, "loop_world_cycles");
  EXPECT_GE(cycles, 10'000.0);
  // The arm's own loop: one callback per 1 ms state of the device, except while the driver
  // runs libfranka's blocking automaticErrorRecovery() after the reflex (the arm comes to rest
  // first: a few seconds; the twin is back in teleoperation 3.8 s after the push).
  const double arm_cycles = figure(r, "loop_avatar_right_arm_cycles");
  EXPECT_GT(arm_cycles, 5'000.0);
  EXPECT_LT(arm_cycles, 10'000.0 + 50.0);
  // Wall time within 5 % of the duration, plus the set-up before the first cycle (the drivers'
  // configure against their emulators), which is bounded by the test's own timing below.
  EXPECT_LT(r.wall_s, 10.0 * 1.05 + 2.0);
  EXPECT_GT(r.wall_s, 10.0 * 0.95);

  // The twin's criteria, then the real-time run's own: every real device answered.
  ASSERT_EQ(r.criteria.size(), twin.criteria.size() + 1);
  EXPECT_EQ(r.criteria.back().id, "devices-answer");
  EXPECT_TRUE(r.criteria.back().passed) << r.criteria.back().actual;
  for (std::size_t i = 0; i < twin.criteria.size(); ++i) {
    EXPECT_EQ(r.criteria[i].passed, twin.criteria[i].passed)
        << r.criteria[i].id << ": " << r.criteria[i].actual << " (twin: " << twin.criteria[i].actual
        << ")";
  }
  for (const CriterionResult& c : twin.criteria) EXPECT_TRUE(c.passed) << c.id << ": " << c.actual;
}

// --rt=enforce refuses a run it cannot give real-time scheduling, before anything runs; here
// by a priority SCHED_FIFO does not have (what a missing permission gives is the same path).
TEST_F(RealtimeFci, RtEnforceRefusesWhatItCannotHave) {
  const scenario::Scenario fci = load("tests/data/realtime/push-fci.yaml");
  RunOptions options;
  options.emulate = true;
  options.rt = {true, true, 0, {}};
  try {
    checkRunnable(fci, options);
    FAIL() << "no SetupError";
  } catch (const SetupError& e) {
    EXPECT_NE(std::string(e.what()).find("--rt=enforce"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("priority 0 is not in 1..99"), std::string::npos)
        << e.what();
  }
  options.rt = {true, true, 80, {12345}};
  EXPECT_THROW(checkRunnable(fci, options), SetupError);  // no such CPU
  // A real-time factor other than 1 with a self-clocked arm is refused too.
  options.rt = {};
  options.realtime = 2.0;
  EXPECT_THROW(checkRunnable(fci, options), SetupError);
}

// A wire that goes silent mid-run: the RDT emulator behind the avatar's right wrist sensor stops
// sending at 6 s (the cable pulled). The station judges the sensor stale after its 10 ms
// freshness timeout and stops sending the wrench (the operator's feedback goes off): within
// 100 ms of the silence, the run's devices-answer criterion names the device and the moment,
// the run completes (no hang) and fails through that criterion.
TEST_F(RealtimeFci, ASilentSensorIsNamedAndItsStationIsSafeWithin100Ms) {
  const scenario::Scenario fci = load("tests/data/realtime/push-fci.yaml");
  RunOptions options;
  options.emulate = true;
  options.emulator_faults.push_back(
      {"avatar/right/ft", RunOptions::EmulatorFault::Kind::kSilent, 6.0});
  const auto t0 = std::chrono::steady_clock::now();
  const ScenarioResult r = runScenario(fci, options);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r.completed) << r.error;
  EXPECT_LT(wall, 10.0 * 1.05 + 2.0);
  ASSERT_FALSE(r.criteria.empty());
  const CriterionResult& d = r.criteria.back();
  ASSERT_EQ(d.id, "devices-answer");
  EXPECT_FALSE(d.passed);
  EXPECT_NE(d.actual.find("avatar/right/ft stopped answering"), std::string::npos) << d.actual;
  ASSERT_TRUE(d.t.has_value());
  EXPECT_GE(*d.t, 6.0);
  EXPECT_LE(*d.t, 6.0 + 0.1) << d.actual;
  // Nothing else stopped: the arm's own wire kept answering.
  EXPECT_EQ(d.actual.find("avatar/right/arm"), std::string::npos) << d.actual;
}

// The arm's own wire goes silent at 6 s (the robot stops sending states): the driver's loop
// stops calling back, and after 20 cycles without it (FCI's own tolerance for lost packets)
// the arm, and what its station reads, count as not answering; libfranka's 100 ms receive
// timeout then ends the driver's loop. The run completes and devices-answer names the arm.
TEST_F(RealtimeFci, ASilentArmIsNamedWithin100Ms) {
  const scenario::Scenario fci = load("tests/data/realtime/push-fci.yaml");
  RunOptions options;
  options.emulate = true;
  options.emulator_faults.push_back(
      {"avatar/right/arm", RunOptions::EmulatorFault::Kind::kSilent, 6.0});
  const ScenarioResult r = runScenario(fci, options);
  ASSERT_TRUE(r.completed) << r.error;
  const CriterionResult& d = r.criteria.back();
  ASSERT_EQ(d.id, "devices-answer");
  EXPECT_FALSE(d.passed);
  EXPECT_NE(d.actual.find("avatar/right/arm stopped answering"), std::string::npos) << d.actual;
  ASSERT_TRUE(d.t.has_value());
  EXPECT_GE(*d.t, 6.0);
  EXPECT_LE(*d.t, 6.0 + 0.1) << d.actual;
}

// scenarios/hil/avatar-arm-push-recovery.yaml as shipped, against the stand-in (its fci:// at
// 172.16.0.2 is the stand-in's name, nothing leaves the process) and an RDT emulator (its
// hexe://192.168.1.1 becomes a free loopback port under --emulate), cut to 10 s, with a scripted
// push at 3 s standing in for the person: its criteria pass, and its condition event fires on
// the arm's own reflex.
TEST_F(RealtimeFci, TheShippedAvatarPushScenarioPassesAgainstTheStandIn) {
  const std::string file = kRoot + "/scenarios/hil/avatar-arm-push-recovery.yaml";
  std::ifstream in(file);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string duration = "duration: 60.0";
  ASSERT_NE(text.find(duration), std::string::npos);
  text.replace(text.find(duration), duration.size(), "duration: 10.0");
  const std::string events = "events:\n";
  ASSERT_NE(text.find(events), std::string::npos);
  text.insert(text.find(events) + events.size(),
              "  - {id: person, at: 3.0, action: push, body: avatar/right/palm, "
              "force: [0, 0, -60], duration: 0.2}\n");
  const scenario::ParseResult p = scenario::parseScenarioText(text, file);
  ASSERT_TRUE(p.ok()) << (p.errors.empty() ? "" : p.errors.front().str());
  RunOptions options;
  options.emulate = true;
  const ScenarioResult r = runScenario(*p.scenario, options);
  ASSERT_TRUE(r.completed) << r.error;
  for (const CriterionResult& c : r.criteria) EXPECT_TRUE(c.passed) << c.id << ": " << c.actual;
  EXPECT_EQ(r.criteria.back().id, "devices-answer");
}

}  // namespace
}  // namespace hil::engine
