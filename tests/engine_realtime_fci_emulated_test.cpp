// `hil run --emulate` with an `fci://` arm (issue 16, item 4): the arm's twin behind the FCI
// protocol-5 server in this process, pumped by the world loop (hil/devices/fci_emulated.hpp),
// and the FCI driver (drivers/fci) over the wire-backed libfranka stand-in connecting to it over
// loopback TCP 1337 and UDP, as a `hil` built with libfranka drives it through libfranka.
//
// What is checked: tests/data/realtime/push-fci.yaml (the avatar's right arm pushed into a
// reflex at 3 s, recovered, tracking again) runs in real time (the 10 s in 10 s of the world's
// loop, the arm's loop on the served states) with the verdicts of its all-simulated twin
// (push-sim.yaml) and every device answering, so the reflex, Move status 6, the driver's
// ControlException, AutomaticErrorRecovery and the next motion all crossed the wire; a URI
// whose host is not loopback (the robot's own 172.16.0.2) is served on a loopback address
// instead, and the set-up's pumping streams states. ~12 s; not built where the real libfranka
// is.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "drivers/sim/world.hpp"
#include "hil/devices/fci_emulated.hpp"
#include "hil/engine/engine.hpp"
#include "hil/scenario/parser.hpp"
#include "tests/support/fci_test_client.hpp"
#include "tests/support/scenario_results.hpp"
#include "tests/support/served_panda.hpp"
#include "tests/support/stand_in_fci.hpp"

namespace hil::engine {
namespace {

using test::expectTheTwinsVerdicts;
using test::figure;
using test::loadScenario;

const std::string kRoot = HIL_SOURCE_DIR;

TEST(FciEmulatedInProcess, ThePushScenarioOverTheServerGivesItsTwinsVerdicts) {
  test::WireFciEmulated fci;
  const scenario::Scenario sim = loadScenario("tests/data/realtime/push-sim.yaml");
  const scenario::Scenario real = loadScenario("tests/data/realtime/push-fci.yaml");
  RunOptions options;
  options.emulate = true;
  const ScenarioResult twin = runScenario(sim, options);
  ASSERT_TRUE(twin.completed) << twin.error;
  for (const CriterionResult& c : twin.criteria) EXPECT_TRUE(c.passed) << c.id << ": " << c.actual;
  ASSERT_NO_THROW(checkRunnable(real, options));
  // --rt where this process may have it (as root in CI): the run is the same either way.
  options.rt.enabled = true;
  const ScenarioResult r = runScenario(real, options);
  ASSERT_TRUE(r.completed) << r.error;
  EXPECT_GE(figure(r, "loop_world_cycles"), 10'000.0);
  // One callback per served state, but for libfranka's blocking recovery after the reflex.
  EXPECT_GT(figure(r, "loop_avatar_right_arm_cycles"), 5'000.0);
  EXPECT_LT(figure(r, "loop_avatar_right_arm_cycles"), 10'050.0);
  expectTheTwinsVerdicts(r, twin);
}

// The robot's own address (172.16.0.2, not loopback) is served on the first free 127.1.N.2
// instead, the driver's URI rewritten with its query kept; the server is built when the twin is
// activated, and while the set-up pumps it a client connects with version 5 and receives states
// whose message_id counts up by one (the world stands still meanwhile).
TEST(FciEmulatedInProcess, ANonLoopbackHostIsServedOnALoopbackAddressDuringSetUpToo) {
  sim::World world(test::servedPandaWorld());
  devices::EmulatorSet emulators;
  devices::DeviceContext c;
  c.name = "avatar/right/arm";
  c.uri = "fci://172.16.0.2?realtime=ignore";
  c.what = "test";
  c.world = &world;
  c.emulators = &emulators;
  std::string uri;
  devices::DeviceInstance d = devices::serveFciInProcess(c, uri);
  ASSERT_EQ(uri.rfind("fci://127.1.", 0), 0U) << uri;
  ASSERT_NE(uri.find(".2?realtime=ignore"), std::string::npos) << uri;
  const std::string host = uri.substr(6, uri.find('?') - 6);
  d.twin->configure();
  d.twin->activate();
  std::uint64_t first = 0, last = 0;
  int states = 0;
  emulators.runWhilePumping([&] {
    test::FciTestClient client(host, 1337);
    ASSERT_TRUE(client.tcpConnected()) << host;
    const std::optional<test::Response> r = client.connect(5);
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->status(), 0);
    test::State s;
    for (; states < 20 && client.receiveState(s, 1000); ++states) {
      if (states == 0) first = s.message_id();
      EXPECT_EQ(s.message_id(), first + static_cast<std::uint64_t>(states));
      last = s.message_id();
    }
  });
  EXPECT_EQ(states, 20);
  EXPECT_EQ(last, first + 19);
  EXPECT_EQ(world.time(), 0) << "the world stood still";
}

}  // namespace
}  // namespace hil::engine
