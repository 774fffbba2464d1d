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

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

#include "drivers/sim/world.hpp"
#include "hil/engine/engine.hpp"
#include "hil/render/scene.hpp"
#include "hil/report/report_observer.hpp"
#include "hil/runtime/realtime_config.hpp"
#include "hil/scenario/parser.hpp"
#include "tests/support/scenario_results.hpp"
#include "tests/support/stand_in_fci.hpp"
#include "tests/support/stand_in_glove.hpp"

namespace hil::engine {
namespace {

using test::expectTheTwinsVerdicts;
using test::figure;
using test::loadScenario;

const std::string kRoot = HIL_SOURCE_DIR;

class RealtimeFci : public ::testing::Test {
 protected:
  test::StandInFci fci_;
};

TEST_F(RealtimeFci, SelfClockedArmRunsInRealTimeWithItsTwinsVerdicts) {
  const scenario::Scenario sim = loadScenario("tests/data/realtime/push-sim.yaml");
  const scenario::Scenario fci = loadScenario("tests/data/realtime/push-fci.yaml");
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

  expectTheTwinsVerdicts(r, twin);
  for (const CriterionResult& c : twin.criteria) EXPECT_TRUE(c.passed) << c.id << ": " << c.actual;
}

// --rt=enforce refuses a run it cannot give real-time scheduling, before anything runs; here
// by a priority SCHED_FIFO does not have (what a missing permission gives is the same path).
TEST_F(RealtimeFci, RtEnforceRefusesWhatItCannotHave) {
  const scenario::Scenario fci = loadScenario("tests/data/realtime/push-fci.yaml");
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
  const scenario::Scenario fci = loadScenario("tests/data/realtime/push-fci.yaml");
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
  const scenario::Scenario fci = loadScenario("tests/data/realtime/push-fci.yaml");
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

// The whole avatar station behind real drivers against emulators of one world, in real time:
// both arms self-clocked over the stand-in, each on its own thread; both wrist sensors over
// RDT on loopback UDP; the left hand (SIH) over SMP on a socket pair, the right hand (SVH) over
// its serial protocol on a pseudo-terminal (tests/data/realtime/avatar-{sim,real}.yaml). The
// run takes the wall time it simulates (within 5 %) and gives its all-simulated twin's verdicts,
// with every real device answering and no arm loop ended by an error. Like every real-time test
// it needs a machine that is not saturated: on this project's 2-core VM a CPU load beside it,
// even under SCHED_IDLE, stalls single threads for 10-50 ms (README "Real time"), so CTest runs
// it alone, with nothing building beside it (label `realtime`, scripts/test.sh).
TEST_F(RealtimeFci, TheWholeAvatarStationGivesItsTwinsVerdictsInRealTime) {
  const scenario::Scenario sim = loadScenario("tests/data/realtime/avatar-sim.yaml");
  const scenario::Scenario real = loadScenario("tests/data/realtime/avatar-real.yaml");
  RunOptions options;
  options.emulate = true;
  const ScenarioResult twin = runScenario(sim, options);
  ASSERT_TRUE(twin.completed) << twin.error;
  for (const CriterionResult& c : twin.criteria) EXPECT_TRUE(c.passed) << c.id << ": " << c.actual;
  ASSERT_NO_THROW(checkRunnable(real, options));
  const ScenarioResult r = runScenario(real, options);
  ASSERT_TRUE(r.completed) << r.error;
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_GT(r.wall_s, 8.0 * 0.95);
  EXPECT_LT(r.wall_s, 8.0 * 1.05 + 2.0);
  EXPECT_GT(figure(r, "loop_avatar_left_arm_cycles"), 7'500.0);
  EXPECT_GT(figure(r, "loop_avatar_right_arm_cycles"), 7'500.0);
  expectTheTwinsVerdicts(r, twin);
}

// scenarios/hil/operator-station-feels-avatar.yaml as shipped but for its length (cut to the
// script's 9 s): both operator arms `fci://` over the stand-in, each on its own thread, their
// wrist sensors `hexe://` against RDT emulators, both gloves `senseglove://` through the
// SenseGlove driver over the SGCore stand-in (tests/support/stand_in_glove.hpp), the avatar
// simulated. The modelled person holds the emulated arms' handles and brings the avatar's palm
// onto the block: the contact is felt within 100 ms, nothing stops. Without --emulate the
// shipped calibration files (measured_on: simulation) are refused for the real sensors, naming
// the file and hil calibrate-ft; and a simulated glove on a self-clocked arm's side is refused
// (its station would read it from the arm's thread while the world loop steps it: the race
// ThreadSanitizer found when this test used simulated gloves).
TEST_F(RealtimeFci, TheShippedOperatorStationScenarioPassesAgainstTheStandIn) {
  test::StandInGlove gloves;
  const std::string file = kRoot + "/scenarios/hil/operator-station-feels-avatar.yaml";
  std::ifstream in(file);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto replace = [](std::string& t, const std::string& from, const std::string& to) {
    ASSERT_NE(t.find(from), std::string::npos) << from;
    t.replace(t.find(from), from.size(), to);
  };
  replace(text, "duration: 60.0", "duration: 9.0");
  const scenario::ParseResult p = scenario::parseScenarioText(text, file);
  ASSERT_TRUE(p.ok()) << (p.errors.empty() ? "" : p.errors.front().str());

  const std::string m = simulatedCalibrationProblem(*p.scenario, RunOptions{});
  EXPECT_NE(m.find("operator-left.yaml was measured on a simulated sensor"), std::string::npos)
      << m;
  EXPECT_NE(m.find("hil calibrate-ft --arm <its arm's URI> --ft hexe://192.168.2.3"),
            std::string::npos)
      << m;
  EXPECT_EQ(m.find(file + ":24:"), 0U) << m;  // where the scenario names the file

  std::string simulated_gloves = text;
  replace(simulated_gloves, R"(gloves: {left: "senseglove://left", right: "senseglove://right"})",
          "gloves: {left: sim, right: sim}");
  const scenario::ParseResult sim = scenario::parseScenarioText(simulated_gloves, file);
  ASSERT_TRUE(sim.ok());
  RunOptions emulated;
  emulated.emulate = true;
  try {
    checkRunnable(*sim.scenario, emulated);
    FAIL() << "a simulated glove on a self-clocked arm's side was accepted";
  } catch (const SetupError& e) {
    EXPECT_NE(std::string(e.what()).find("gloves: left: a simulated glove on a self-clocked arm"),
              std::string::npos)
        << e.what();
  }

  RunOptions options;
  options.emulate = true;
  ASSERT_NO_THROW(checkRunnable(*p.scenario, options));
  const ScenarioResult r = runScenario(*p.scenario, options);
  ASSERT_TRUE(r.completed) << r.error;
  for (const CriterionResult& c : r.criteria) EXPECT_TRUE(c.passed) << c.id << ": " << c.actual;
  EXPECT_EQ(r.criteria.back().id, "devices-answer");
  EXPECT_GT(figure(r, "loop_operator_left_arm_cycles"), 8'000.0);
  EXPECT_GT(figure(r, "loop_operator_right_arm_cycles"), 8'000.0);
}

// What the report of a real-time run sees: the supervisor calls the observer with its sampled
// bus and the world's sampled poses (the world itself steps on its own thread). The probe
// forwards everything to the real ReportObserver and checks, beside it, that the calls come in
// time order, that the events arrive with the world's firing times, and that the sampled poses
// are live: the avatar's right hand moves by the 5 cm the operator script commands (0.05 m
// along x from 0 to 2 s; the tracking criterion bounds the error by 2 cm), the left one not.
class ProbeObserver final : public RunObserver {
 public:
  explicit ProbeObserver(RunObserver& inner) : inner_(inner) {}
  void usePoseSamples(const sim::PoseSample* poses) override {
    poses_ = poses;
    inner_.usePoseSamples(poses);
  }
  void onStart(const scenario::Scenario& sc, const sim::WorldView& worlds,
               const SignalBus& bus) override {
    shapes_ = render::captureSceneTemplate(worlds);
    inner_.onStart(sc, worlds, bus);
  }
  void onCycle(double t, const SignalBus& bus) override {
    ordered_ = ordered_ && t > last_t_;
    last_t_ = t;
    ++cycles_;
    valid_ = valid_ && poses_ && poses_->valid;
    if (poses_ && t >= 0.1 && at_0_1_.primitives.empty())
      at_0_1_ = render::poseScene(shapes_, *poses_);
    if (poses_ && t >= 2.5 && at_2_5_.primitives.empty())
      at_2_5_ = render::poseScene(shapes_, *poses_);
    inner_.onCycle(t, bus);
  }
  void onEvent(const std::string& id, double t) override {
    events_.emplace_back(id, t);
    inner_.onEvent(id, t);
  }
  void onFinish(const ScenarioResult& result) override { inner_.onFinish(result); }

  /// The largest displacement of a hand primitive (palette::kHand) on the side y < 0 or y > 0.
  [[nodiscard]] double handMoved(bool right) const {
    double moved = 0.0;
    for (std::size_t i = 0; i < at_0_1_.primitives.size() && i < at_2_5_.primitives.size(); ++i) {
      const render::Primitive& a = at_0_1_.primitives[i];
      if (!(a.colour == render::palette::kHand) || (a.X_WP.translation().y() < 0) != right)
        continue;
      moved =
          std::max(moved, (at_2_5_.primitives[i].X_WP.translation() - a.X_WP.translation()).norm());
    }
    return moved;
  }

  RunObserver& inner_;
  const sim::PoseSample* poses_{nullptr};
  render::SceneTemplate shapes_;
  render::Scene at_0_1_, at_2_5_;
  std::vector<std::pair<std::string, double>> events_;
  double last_t_{-1.0};
  std::size_t cycles_{0};
  bool ordered_{true}, valid_{true};
};

TEST_F(RealtimeFci, TheReportOfARealTimeRunDrawsFromSampledPoses) {
  scenario::Scenario fci = loadScenario("tests/data/realtime/push-fci.yaml");
  fci.duration = 3.5;  // the push at 3 s and the reflex it causes, seen by condition
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("hil_rt_report_" + std::to_string(::getpid()));
  report::ReportOptions ro;
  ro.dir = dir;
  ro.video = false;
  report::ReportObserver page(ro);
  ProbeObserver probe(page);
  RunOptions options;
  options.emulate = true;
  options.observer = &probe;
  // Recorded with the scene too: the world loop fills the scene's sample ring while the
  // supervisor writes it (the threads ThreadSanitizer watches here).
  options.record_dir = (dir / "rec").string();
  const ScenarioResult r = runScenario(fci, options);
  ASSERT_TRUE(r.completed) << r.error;
  for (const Figure& f : r.figures)
    EXPECT_EQ(f.name.find("observer failed"), std::string::npos) << f.name;
  EXPECT_TRUE(r.recording_error.empty()) << r.recording_error;
  // 8 slots of 20 ms: only a supervisor 160 ms behind loses a scene instant.
  EXPECT_EQ(figure(r, "scene_samples_lost"), 0.0);
  EXPECT_GT(std::filesystem::file_size(r.recording), 1'000'000U);
  // Every sampled frame the supervisor took (it may skip some; it counts them), but the last:
  // the world may publish it after the supervisor's final read (seen once under TSan: 3499).
  EXPECT_GE(static_cast<double>(probe.cycles_) + figure(r, "supervisor_frames_dropped"), 3499.0);
  EXPECT_TRUE(probe.ordered_);
  EXPECT_TRUE(probe.valid_);
  // The push is scheduled at 3 s (the world fires it at its 3000th cycle); the reflex event
  // comes by condition after it, within the 20 ms the stops criterion allows plus a frame.
  ASSERT_EQ(probe.events_.size(), 2U);
  EXPECT_EQ(probe.events_[0].first, "push");
  EXPECT_NEAR(probe.events_[0].second, 3.0, 1e-9);
  EXPECT_EQ(probe.events_[1].first, "reflex-seen");
  EXPECT_GT(probe.events_[1].second, 3.0);
  EXPECT_LT(probe.events_[1].second, 3.0 + 0.02 + 0.002);
  EXPECT_NEAR(probe.handMoved(true), 0.05, 0.015);
  EXPECT_LT(probe.handMoved(false), 0.005);

  // The page: the criteria, the event frames at the world's times, the end, and images.
  const std::filesystem::path html = dir / "push-fci.html";
  ASSERT_EQ(page.pagePath(), html);
  std::ifstream in(html);
  const std::string h((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const CriterionResult& c : r.criteria) EXPECT_NE(h.find(c.id), std::string::npos) << c.id;
  EXPECT_NE(h.find(": start"), std::string::npos);
  EXPECT_NE(h.find("t = 3.000 s: event push"), std::string::npos);
  EXPECT_NE(h.find(": event reflex-seen"), std::string::npos);
  EXPECT_NE(h.find("t = 3.500 s: end"), std::string::npos);
  EXPECT_NE(h.find("src=\"data:image/png;base64,iVBORw0KGgo"), std::string::npos);
  EXPECT_NE(h.find("\"id\":\"tracking\""), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace hil::engine
