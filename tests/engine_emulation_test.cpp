// The scenario engine with real-device URIs: what `hil run` opens, when, and what --emulate does.
//   - a wrist sensor or a hand is real exactly when its arm is: a real one on a simulated arm
//     fails validation without --emulate (file:line:column of its URI, the message points at
//     --emulate), and validation opens nothing: an RDT "sensor" (a plain UDP socket) hears
//     nothing from it, neither from checkRunnable nor from `hil run`, which exits 2; with
//     --emulate the same scenario validates (no emulator started); svh:// with --emulate is
//     refused;
//   - --emulate with a sensor's real (non-loopback) address runs against an emulator on a free
//     loopback port, through the real driver (its records are counted);
//   - a wire that breaks mid-run (the emulator stopped or silent) ends in the expected failed
//     criteria and a completed run, promptly: never a hang.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <string>

#include "hil/cli/run_command.hpp"
#include "hil/engine/engine.hpp"
#include "hil/scenario/parser.hpp"
#include "tests/support/scenario_results.hpp"

namespace hil::engine {
namespace {

using test::figure;
using test::loadScenario;

const std::string kRoot = HIL_SOURCE_DIR;

scenario::Scenario parse(const std::string& text, const std::string& name = "test.yaml") {
  const scenario::ParseResult r =
      scenario::parseScenarioText(text, std::filesystem::path(kRoot) / "scenarios" / name);
  EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors.front().str());
  return *r.scenario;
}

/// A real avatar right sensor needs its calibration file: the URDF's own load, zero bias.
const std::string kRightCalibration =
    "calibration: {avatar: {right: fixtures/calibration/avatar-right.yaml}}\n";

std::string shortScenario(const std::string& stations, double duration = 1.0,
                          const std::string& more = "") {
  return "scenario: short\nduration: " + std::to_string(duration) +
         "\nworld: fixtures/worlds/bimanual.yaml\nstations:\n  " + stations + "\n" + more +
         "criteria:\n  - {id: calm, type: no_reflex, arm: all}\n";
}

const CriterionResult* criterion(const ScenarioResult& r, const std::string& id) {
  for (const CriterionResult& c : r.criteria) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

/// A UDP socket on 127.0.0.1 that plays a sensor which never answers: it only listens.
struct SilentSensor {
  SilentSensor() {
    fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    socklen_t len = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    port = ntohs(a.sin_port);
  }
  ~SilentSensor() { ::close(fd); }
  /// Every datagram until `quiet_ms` pass without one: the source ports it came from.
  std::multiset<std::uint16_t> drain(int quiet_ms) const {
    std::multiset<std::uint16_t> from;
    while (true) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, quiet_ms) <= 0) return from;
      std::uint8_t buf[64];
      sockaddr_in src{};
      socklen_t len = sizeof src;
      if (::recvfrom(fd, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&src), &len) >= 0) {
        from.insert(ntohs(src.sin_port));
      }
    }
  }
  int fd{-1};
  std::uint16_t port{0};
};

TEST(EngineRealDevices, ARealSensorOnASimulatedArmNeedsEmulateAndValidationOpensNothing) {
  SilentSensor sensor;
  const std::string uri = "hexe://127.0.0.1:" + std::to_string(sensor.port);
  // Line 5 is the stations' line; "  avatar: {ft: {right: " is 23 characters.
  const scenario::Scenario s =
      parse(shortScenario("avatar: {ft: {right: \"" + uri + "\"}}", 1.0, kRightCalibration));
  try {
    checkRunnable(s);
    FAIL() << "a real sensor on a simulated arm validated without --emulate";
  } catch (const SetupError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("scenarios/test.yaml:5:24: avatar/right ft '" + uri +
                     "' is real, but it is mounted on a simulated arm"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("--emulate"), std::string::npos) << m;
  }
  EXPECT_TRUE(sensor.drain(200).empty()) << "validation sent something to the sensor";

  // `hil run`: the same refusal before anything runs (exit 2), the sensor still unopened.
  const std::string file = ::testing::TempDir() + "engine_emulation_silent.yaml";
  {
    std::ofstream out(file);
    out << "scenario: short\nduration: 1.0\nworld: " << kRoot
        << "/fixtures/worlds/bimanual.yaml\nstations:\n  avatar: {ft: {right: \"" << uri
        << "\"}}\ncalibration: {avatar: {right: " << kRoot
        << "/fixtures/calibration/avatar-right.yaml}}\ncriteria:\n  - {id: calm, type: "
           "no_reflex, arm: all}\n";
  }
  cli::RunCommandOptions options;
  options.paths = {file};
  std::ostringstream out;
  std::ostringstream err;
  EXPECT_EQ(cli::runCommand(options, out, err), 2) << err.str();
  EXPECT_NE(err.str().find("mounted on a simulated arm"), std::string::npos) << err.str();
  EXPECT_TRUE(sensor.drain(200).empty()) << "hil run opened the sensor it refused";

  // With --emulate it validates, still without a datagram (no emulator is started for it).
  RunOptions emulate;
  emulate.emulate = true;
  EXPECT_NO_THROW(checkRunnable(s, emulate));
  EXPECT_TRUE(sensor.drain(200).empty());
}

TEST(EngineRealDevices, ARealHandOnASimulatedArmNeedsEmulate) {
  // smp+can:// on the simulated left arm: refused without --emulate before any CAN socket is
  // probed (the kernel's missing CAN, which `hil bench` reports, never comes up); with
  // --emulate it validates. "  avatar: {hands: {left: " is 25 characters.
  const scenario::Scenario s =
      parse(shortScenario("avatar: {hands: {left: \"smp+can://can0?module=12\"}}"), "smp.yaml");
  try {
    checkRunnable(s);
    FAIL() << "a real hand on a simulated arm validated without --emulate";
  } catch (const SetupError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("scenarios/smp.yaml:5:26: avatar/left hand 'smp+can://can0?module=12' is "
                     "real, but it is mounted on a simulated arm"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("--emulate"), std::string::npos) << m;
  }
  RunOptions emulate;
  emulate.emulate = true;
  EXPECT_NO_THROW(checkRunnable(s, emulate));
}

TEST(EngineRealDevices, ARealGloveMayBeWornOnASimulatedArm) {
  // A glove is on a person's hand, not on the arm: real on a simulated operator arm is fine as
  // far as the assembly goes (what is missing here is SGCore, which the message names).
  const scenario::Scenario s =
      parse(shortScenario("operator: {gloves: {right: \"senseglove://right\"}}"));
  try {
    checkRunnable(s);
  } catch (const SetupError& e) {
    EXPECT_EQ(std::string(e.what()).find("mounted on a simulated arm"), std::string::npos)
        << e.what();
  }
}

// The SVH has an emulator (a pseudo-terminal; the scenario's device path is replaced by it), so
// --emulate validates it; without --emulate it is a real hand on a simulated arm.
TEST(EngineRealDevices, EmulateTakesTheSvhAndRefusesBadUris) {
  RunOptions emulate;
  emulate.emulate = true;
  const scenario::Scenario svh =
      parse(shortScenario("avatar: {hands: {right: \"svh:///dev/ttyUSB0\"}}"));
  EXPECT_NO_THROW(checkRunnable(svh, emulate));
  EXPECT_THROW(checkRunnable(svh), SetupError);
  const scenario::Scenario bad_rate = parse(shortScenario(
      "avatar: {ft: {right: \"hexe://127.0.0.1:30199?rate=300\"}}", 1.0, kRightCalibration));
  EXPECT_THROW(checkRunnable(bad_rate, emulate), SetupError);
  EXPECT_THROW(checkRunnable(bad_rate), SetupError);
}

TEST(EngineRealDevices, EmulateRedirectsARealSensorAddressToALoopbackEmulator) {
  // 192.0.2.10 is TEST-NET-1: nothing answers there; --emulate puts the emulator on a free
  // loopback port and the driver's URI follows it (rate and filter kept: 1 kHz, 15 Hz).
  const scenario::Scenario s = parse(shortScenario(
      "avatar: {ft: {right: \"hexe://192.0.2.10?rate=1000&filter=15\"}, hands: {left: "
      "\"smp+can://can0?module=20\"}}",
      1.5, kRightCalibration));
  RunOptions options;
  options.emulate = true;
  const ScenarioResult r = runScenario(s, options);
  ASSERT_TRUE(r.completed) << r.error;
  EXPECT_TRUE(r.passed());
  // 1 kHz for 1.5 s (+ the records before the first cycle), none lost, no restart.
  EXPECT_GE(figure(r, "wire_avatar_right_ft_records"), 1500.0);
  EXPECT_EQ(figure(r, "wire_avatar_right_ft_lost"), 0.0);
  EXPECT_EQ(figure(r, "wire_avatar_right_ft_restarts"), 0.0);
  // 5 modules at 100 Hz for 1.5 s.
  EXPECT_GE(figure(r, "wire_avatar_left_hand_states"), 5.0 * 150.0);
  EXPECT_EQ(figure(r, "wire_avatar_left_hand_restarts"), 0.0);
}

TEST(EngineRealDevices, AStoppedFtEmulatorMidRunFailsTheFeedbackNotTheRun) {
  scenario::Scenario s = loadScenario("scenarios/emulated/table-contact-feedback.yaml");
  RunOptions options;
  options.emulate = true;
  options.emulator_faults.push_back(
      {"avatar/right/ft", RunOptions::EmulatorFault::Kind::kStop, 3.0});
  const auto t0 = std::chrono::steady_clock::now();
  const ScenarioResult r = runScenario(s, options);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(r.completed) << r.error;  // the stations carry on without the sensor
  EXPECT_LT(wall, 120.0);
  // Gone before the touch at 7.4 s: the avatar's sensor reports nothing, so the contact is
  // neither marked nor felt; the arm still does not reflex.
  const CriterionResult* felt = criterion(r, "felt");
  ASSERT_NE(felt, nullptr);
  EXPECT_FALSE(felt->passed) << felt->actual;
  std::cout << "felt: expected " << felt->expected << ", actual " << felt->actual << '\n';
  const CriterionResult* gentle = criterion(r, "gentle");
  ASSERT_NE(gentle, nullptr);
  EXPECT_TRUE(gentle->passed) << gentle->actual;
  // 3 s at 500 Hz reached the driver, nothing after.
  EXPECT_NEAR(figure(r, "wire_avatar_right_ft_records"), 1500.0, 3.0);
}

TEST(EngineRealDevices, ASilentHandEmulatorMidRunLeavesTheHandClosed) {
  scenario::Scenario s = loadScenario("scenarios/emulated/hands-follow-gloves.yaml");
  RunOptions options;
  options.emulate = true;
  // Pulled at 5 s, while the hand is closed: no command reaches the modules any more and no
  // state comes back, so the hand never reports open.
  options.emulator_faults.push_back(
      {"avatar/left/hand", RunOptions::EmulatorFault::Kind::kSilent, 5.0});
  const ScenarioResult r = runScenario(s, options);
  EXPECT_TRUE(r.completed) << r.error;
  const CriterionResult* closed = criterion(r, "left-closed");
  const CriterionResult* open = criterion(r, "left-open");
  ASSERT_NE(closed, nullptr);
  ASSERT_NE(open, nullptr);
  EXPECT_FALSE(open->passed) << open->actual;
  std::cout << "left-open: expected " << open->expected << ", actual " << open->actual << '\n';
  // The other hand is simulated and unaffected.
  const CriterionResult* right_open = criterion(r, "right-open");
  ASSERT_NE(right_open, nullptr);
  EXPECT_TRUE(right_open->passed) << right_open->actual;
}

TEST(EngineRealDevices, AFaultOnADeviceThatIsNotEmulatedIsAnError) {
  scenario::Scenario s = parse(shortScenario("avatar: {ft: sim}", 0.1));
  RunOptions options;
  options.emulate = true;
  options.emulator_faults.push_back(
      {"avatar/right/ft", RunOptions::EmulatorFault::Kind::kStop, 0.0});
  const ScenarioResult r = runScenario(s, options);
  EXPECT_FALSE(r.completed);
  EXPECT_NE(r.error.find("'avatar/right/ft' is not emulated"), std::string::npos) << r.error;
}

}  // namespace
}  // namespace hil::engine
