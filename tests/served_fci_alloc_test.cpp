// The FCI server's cycle allocates nothing: beforeStep/afterStep in lockstep with the world in
// the test's own thread (no wall clock: each command is sent before the next step), while a
// client connected over loopback runs a joint position motion, then falls silent until the
// communication check ends the motion, then asks for recovery, then runs a Cartesian pose motion
// on the Cartesian impedance controller; the TCP requests and responses of all of it go through
// the same cycles.
#include <gtest/gtest.h>

#include <arpa/inet.h>

#include <array>
#include <memory>
#include <numbers>

#include "drivers/monotonic_clock.hpp"
#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/world.hpp"
#include "hil/devices/fci_server.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/fci_test_client.hpp"
#include "tests/support/served_panda.hpp"

namespace hil::devices {
namespace {

TEST(ServedFciAlloc, TheServerCycleAllocatesNothing) {
  ASSERT_TRUE(test::allocationCountingActive());
  test::ServedPandaRig rig(0x7F001014);  // 127.0.16.20
  sim::World& world = rig.world;
  FciServer& server = rig.server;
  std::size_t allocations = 0;
  auto step = [&] {
    const test::AllocationCounter counter;
    server.beforeStep(world.time());
    world.step();
    server.afterStep(world.time());
    allocations += counter.allocations();
  };
  step();  // the first cycle before any client

  test::FciTestClient client("127.0.16.20", 1337);
  ASSERT_TRUE(client.tcpConnected());
  std::vector<std::uint8_t> p(4);
  test::putAt(p.data(), 0, std::uint16_t{5});
  test::putAt(p.data(), 2, client.udpPort());
  client.request(0, p);
  step();
  std::optional<test::Response> r = client.receive();
  ASSERT_TRUE(r && r->status() == 0);
  test::State s;
  ASSERT_TRUE(client.receiveState(s));

  // Setters on the loop: SetLoad (the URDF's own: 1.347 kg at z 0.118675 / 1.347 m) and
  // SetCollisionBehavior (Desk's defaults in all eight arrays), which change nothing physical.
  std::vector<std::uint8_t> load(104, 0);
  test::putAt(load.data(), 0, 1.347);
  test::putAt(load.data(), 24, 0.118675 / 1.347);
  client.request(10, load);
  std::vector<std::uint8_t> thresholds;
  const std::array<double, 7> torque{20, 20, 18, 18, 16, 14, 12};
  const std::array<double, 6> force{20, 20, 20, 25, 25, 25};
  for (int k = 0; k < 4; ++k) {
    for (const double v : torque) {
      thresholds.resize(thresholds.size() + 8);
      test::putAt(thresholds.data(), thresholds.size() - 8, v);
    }
  }
  for (int k = 0; k < 4; ++k) {
    for (const double v : force) {
      thresholds.resize(thresholds.size() + 8);
      test::putAt(thresholds.data(), thresholds.size() - 8, v);
    }
  }
  client.request(4, thresholds);
  step();
  for (int i = 0; i < 2; ++i) {
    r = client.receive();
    ASSERT_TRUE(r && r->status() == 0);
  }
  std::vector<std::uint8_t> move(56, 0);  // joint impedance, joint position
  for (std::size_t i = 0; i < 6; ++i) test::putAt(move.data(), 8 + 8 * i, 1.0);
  const std::uint32_t id = client.request(1, move);
  step();
  r = client.receive();
  ASSERT_TRUE(r && r->status() == 1);
  std::array<double, 7> hold{};
  int answered = 0;
  for (int k = 0; k < 600 && s.robot_mode() != 4; ++k) {
    // Silent: the robot's millisecond passes (a state younger than 0.5 ms is not yet due).
    if (k >= 400) drivers::sleepNs(1'000'000);
    step();
    ASSERT_TRUE(client.newestState(s, 100));
    if (k == 1) {
      for (std::size_t i = 0; i < 7; ++i) hold[i] = s.q_d(i);  // where the motion starts
    }
    if (k >= 1 && k < 400) {  // answer, then fall silent
      test::CommandOut out;
      out.message_id(s.message_id());
      out.q_c(hold);
      client.send(out);
      ++answered;
    }
  }
  EXPECT_EQ(s.robot_mode(), 4);  // reflex: communication_constraints_violation
  EXPECT_TRUE(s.error(25));
  EXPECT_EQ(answered, 399);
  step();
  r = client.receive();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->command_id, id);
  EXPECT_EQ(r->status(), 6);
  client.request(12, {});  // automatic error recovery: answered once the arm is idle
  for (int k = 0; k < 1000; ++k) step();
  r = client.receive();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status(), 0);

  // A Cartesian pose motion on the Cartesian impedance controller (the IK and the operational-
  // space inertia each cycle), held for 200 cycles, then finished.
  client.drainStates();  // the socket buffer filled up meanwhile: only old states are queued
  test::putAt(move.data(), 0, std::uint32_t{1});
  test::putAt(move.data(), 4, std::uint32_t{2});
  const std::uint32_t cartesian = client.request(1, move);
  step();
  r = client.receive();
  ASSERT_TRUE(r && r->status() == 1);
  ASSERT_TRUE(client.newestState(s, 100));  // the state after the Move step
  std::array<double, 16> pose{};
  for (std::size_t i = 0; i < 16; ++i) pose[i] = s.at(1944, i);  // O_T_EE_c
  for (int k = 0; k < 400 && s.motion_generator_mode() != 0; ++k) {
    step();
    ASSERT_TRUE(client.newestState(s, 100));
    test::CommandOut out;
    out.message_id(s.message_id());
    for (std::size_t i = 0; i < 16; ++i) test::putAt(out.raw.data(), 120 + 8 * i, pose[i]);
    out.finished(k > 200);
    client.send(out);
  }
  EXPECT_EQ(s.motion_generator_mode(), 0);
  EXPECT_EQ(s.robot_mode(), 1) << s.errorList();
  step();
  r = client.receive();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->command_id, cartesian);
  EXPECT_EQ(r->status(), 0);
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(server.stats().protocol_errors, 0u);
}

}  // namespace
}  // namespace hil::devices
