// The simulated Panda behind FCI protocol 5 (hil/devices/fci_server.hpp), over real loopback
// sockets: a world stepped at 1 kHz on the wall clock in a thread of the test, the server pumped
// by that loop, and the tests' own protocol client (tests/support/fci_test_client.hpp, written
// from the protocol page's byte tables; it cannot replace libfranka, which is not in this
// environment: the server is also meant for libfranka 0.9.2 itself, checked by hand). Each test
// serves on its own loopback address (TCP port 1337, as libfranka needs), so tests can run in
// parallel with each other, but they answer states on the wall clock: RUN_SERIAL.
//
// Figures worked out by hand:
//  - the load beyond the flange in fixtures/urdf/panda_ft_hand.urdf: sensor 0.347 kg at z 0.025
//    m, hand 1 kg at z 0.05 + 0.06 m: m_load = 1.347 kg, centre z = 0.118675 / 1.347 m;
//  - the hand frame in F: (-0.02, 0, 0.11) m, rotated rpy (0, -pi/2, 0);
//  - O_T_F from the Panda's DH table (libfranka.md 5, Craig's convention), computed here;
//  - joint 1's axis is vertical: gravity puts no torque on it, so tau_J[0] = 0 at rest;
//  - the error flags' wire indices (libfranka-common's error.h): joint_reflex 6,
//    cartesian_reflex 7, start pose invalid 11, velocity limits 13, velocity discontinuity 14,
//    communication_constraints_violation 25, controller_torque_discontinuity 32.
#include <gtest/gtest.h>

#include <arpa/inet.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>
#include <thread>

#include "drivers/monotonic_clock.hpp"
#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/world.hpp"
#include "hil/devices/fci_server.hpp"
#include "tests/support/fci_test_client.hpp"
#include "tests/support/panda_dh.hpp"
#include "tests/support/served_panda.hpp"

namespace hil::devices {
namespace {

using test::CommandOut;
using test::FciTestClient;
using test::Response;
using test::State;

constexpr std::size_t kJointReflex = 6, kCartesianReflex = 7, kStartPoseInvalid = 11,
                      kVelocityLimits = 13, kVelocityDiscontinuity = 14, kCommunication = 25,
                      kTorqueDiscontinuity = 32;
constexpr std::uint8_t kIdle = 1, kMove = 2, kReflex = 4;

/// One Panda in its world, served on `address`, stepped at 1 kHz until destroyed.
class ServedPanda {
 public:
  explicit ServedPanda(const char* address, TimeNs partial_timeout_ns = 200'000'000) {
    world_ = std::make_unique<sim::World>(test::servedPandaWorld());
    arm_ = std::make_unique<sim::SimArm>(*world_, "panda", sim::SimArmConfig{});
    arm_->configure();
    arm_->activate();
    hand_ = world_->body(world_->armInfo(sim::ArmId{0}).ee_link);
    FciServerConfig c;
    in_addr ip{};
    ::inet_pton(AF_INET, address, &ip);
    c.address = ntohl(ip.s_addr);
    c.partial_timeout_ns = partial_timeout_ns;
    server_ = std::make_unique<FciServer>(*world_, *arm_, c);
    thread_ = std::thread([this] {
      TimeNs deadline = drivers::monotonicNs();
      while (!stop_.load()) {
        server_->beforeStep(world_->time());
        if (const double f = push_x_N_.load(); f != 0.0) {
          world_->applyExternalForce(hand_, Eigen::Vector3d(f, 0, 0),
                                     world_->pose(hand_).translation());
        }
        world_->step();
        server_->afterStep(world_->time());
        // Late (a loaded machine): go on from now rather than catch up back to back. The robot
        // never runs steps in a burst, and a client would get no time to answer them.
        deadline = std::max(deadline + 1'000'000, drivers::monotonicNs());
        drivers::sleepUntilNs(deadline);
      }
    });
  }
  ~ServedPanda() {
    stop_.store(true);
    thread_.join();
  }
  ServedPanda(const ServedPanda&) = delete;
  ServedPanda& operator=(const ServedPanda&) = delete;

  [[nodiscard]] FciServerStats stats() const { return server_->stats(); }
  /// A push on the hand along the world's x [N] (0 = none).
  void push(double f_N) { push_x_N_.store(f_N); }

 private:
  std::unique_ptr<sim::World> world_;
  std::unique_ptr<sim::SimArm> arm_;
  std::unique_ptr<FciServer> server_;
  sim::BodyId hand_;
  std::atomic<bool> stop_{false};
  std::atomic<double> push_x_N_{0.0};
  std::thread thread_;
};

std::vector<std::uint8_t> doubles(std::initializer_list<double> v) {
  std::vector<std::uint8_t> out(8 * v.size());
  std::size_t i = 0;
  for (const double d : v) test::putAt(out.data(), 8 * i++, d);
  return out;
}

/// Move's request: controller, generator, libfranka's default deviations {10, 3.12, 2 pi} twice.
std::vector<std::uint8_t> movePayload(std::uint32_t controller, std::uint32_t generator) {
  std::vector<std::uint8_t> p(8);
  test::putAt(p.data(), 0, controller);
  test::putAt(p.data(), 4, generator);
  const double two_pi = 2 * std::numbers::pi;
  for (const std::uint8_t b : doubles({10.0, 3.12, two_pi, 10.0, 3.12, two_pi})) p.push_back(b);
  return p;
}

/// The response to `id` (other responses before it are skipped), or nullopt.
std::optional<Response> responseTo(FciTestClient& c, std::uint32_t id, int timeout_ms = 3000) {
  const TimeNs until = drivers::monotonicNs() + TimeNs{timeout_ms} * 1'000'000;
  while (drivers::monotonicNs() < until) {
    std::optional<Response> r = c.receive(timeout_ms);
    if (!r) return std::nullopt;
    if (r->command_id == id) return r;
  }
  return std::nullopt;
}

std::array<double, 7> q(const State& s) {
  std::array<double, 7> out{};
  for (std::size_t i = 0; i < 7; ++i) out[i] = s.q(i);
  return out;
}

/// q_d: where a motion starts from (libfranka's examples take it as the initial position).
std::array<double, 7> q_d(const State& s) {
  std::array<double, 7> out{};
  for (std::size_t i = 0; i < 7; ++i) out[i] = s.q_d(i);
  return out;
}

/// Connects with version 5 and reads the first state.
void connectAndRead(FciTestClient& c, State& s) {
  ASSERT_TRUE(c.tcpConnected());
  const std::optional<Response> r = c.connect(5);
  ASSERT_TRUE(r.has_value());
  ASSERT_EQ(r->status(), 0);
  ASSERT_TRUE(c.receiveState(s));
}

/// Starts a Move and reads states (answering none, as libfranka does) until they show it.
std::uint32_t startMove(FciTestClient& c, std::uint32_t controller, std::uint32_t generator,
                        State& s) {
  const std::uint32_t id = c.request(1, movePayload(controller, generator));
  const std::optional<Response> r = c.receive();
  EXPECT_TRUE(r.has_value());
  if (!r) return id;
  EXPECT_EQ(r->command, 1u);
  EXPECT_EQ(r->command_id, id);
  EXPECT_EQ(r->status(), 1);  // motion started
  for (int i = 0; i < 50; ++i) {
    EXPECT_TRUE(c.newestState(s));
    if (s.robot_mode() == kMove && s.motion_generator_mode() == generator + 1 &&
        s.controller_mode() == controller) {
      return id;
    }
  }
  ADD_FAILURE() << "the states never showed the motion";
  return id;
}

/// Answers the newest state with `make(state, command)` for `cycles` states, or until `until`
/// returns true for a state. Returns the last state read.
template <typename Make, typename Until>
State answer(FciTestClient& c, int cycles, Make make, Until until) {
  State s;
  for (int i = 0; i < cycles; ++i) {
    if (!c.newestState(s)) break;
    if (until(s)) break;
    CommandOut out;
    out.message_id(s.message_id());
    make(s, out);
    c.send(out);
  }
  return s;
}

/// Waits (at most 2 s) until `pred()`.
template <typename Pred>
bool eventually(Pred pred) {
  const TimeNs until = drivers::monotonicNs() + 2'000'000'000;
  while (!pred()) {
    if (drivers::monotonicNs() > until) return false;
    drivers::sleepNs(1'000'000);
  }
  return true;
}

Eigen::Matrix4d flangeByDh(const std::array<double, 7>& q) { return test::pandaFrameByDh(q, 8); }

Eigen::Matrix4d poseAt(const State& s, std::size_t offset) {
  Eigen::Matrix4d T;
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) T(r, c) = s.at(offset, static_cast<std::size_t>(4 * c + r));
  }
  return T;
}

TEST(ServedFci, ConnectChecksTheVersionAndStreamsConsistentStates) {
  ServedPanda panda("127.0.16.1");
  {
    FciTestClient old("127.0.16.1", 1337);
    ASSERT_TRUE(old.tcpConnected());
    const std::optional<Response> r = old.connect(4);
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->command, 0u);
    EXPECT_EQ(r->size, 15u);
    ASSERT_EQ(r->payload.size(), 3u);
    EXPECT_EQ(r->status(), 1);  // incompatible library version
    EXPECT_EQ(test::getAt<std::uint16_t>(r->payload.data(), 1), 5);
    EXPECT_TRUE(old.closedByServer());
  }
  FciTestClient c("127.0.16.1", 1337);
  ASSERT_TRUE(c.tcpConnected());
  const std::optional<Response> r = c.connect(5);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status(), 0);
  EXPECT_EQ(test::getAt<std::uint16_t>(r->payload.data(), 1), 5);

  State s;
  ssize_t size = 0;
  ASSERT_TRUE(c.receiveState(s, 1000, &size));
  std::uint64_t last = s.message_id();
  for (int i = 0; i < 100; ++i) {
    ASSERT_TRUE(c.receiveState(s, 1000, &size)) << "datagram of " << size << " bytes";
    EXPECT_EQ(s.message_id(), last + 1);  // one state per millisecond, none lost on loopback
    last = s.message_id();
  }
  EXPECT_EQ(s.robot_mode(), kIdle);
  EXPECT_EQ(s.motion_generator_mode(), 0);  // idle
  EXPECT_EQ(s.controller_mode(), 3);        // other
  EXPECT_FALSE(s.anyError());

  // Frames: O_T_EE = O_T_F (DH) * F_T_EE, F_T_EE = F_T_NE * NE_T_EE, NE = the hand frame.
  const Eigen::Matrix4d F_T_EE = poseAt(s, 264);
  EXPECT_NEAR(F_T_EE(0, 3), -0.02, 1e-9);
  EXPECT_NEAR(F_T_EE(1, 3), 0.0, 1e-9);
  EXPECT_NEAR(F_T_EE(2, 3), 0.11, 1e-9);
  Eigen::Matrix3d R_y;  // rpy (0, -pi/2, 0)
  R_y << 0, 0, -1, 0, 1, 0, 1, 0, 0;
  EXPECT_LT((F_T_EE.topLeftCorner<3, 3>() - R_y).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((poseAt(s, 520) * poseAt(s, 648) - F_T_EE).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((poseAt(s, 648) - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((poseAt(s, 392) - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((poseAt(s, 8) - flangeByDh(q(s)) * F_T_EE).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((poseAt(s, 136) - poseAt(s, 8)).cwiseAbs().maxCoeff(), 1e-12);  // O_T_EE_d idle

  // Loads: Desk's end effector "none", the URDF's sensor and hand as the load.
  EXPECT_EQ(s.m_ee(), 0.0);
  EXPECT_NEAR(s.m_load(), 1.347, 1e-12);
  EXPECT_NEAR(s.F_x_Cload(0), 0.0, 1e-12);
  EXPECT_NEAR(s.F_x_Cload(2), 0.118675 / 1.347, 1e-12);

  for (std::size_t i = 0; i < 7; ++i) {
    EXPECT_EQ(s.q_d(i), s.q(i));  // no motion: desired is measured
    EXPECT_EQ(s.theta(i), s.q(i));
    EXPECT_NEAR(s.dq(i), 0.0, 1e-6);
  }
  EXPECT_EQ(s.elbow(0), s.q(2));
  EXPECT_EQ(s.elbow(1), -1.0);  // joint 4 is always negative on a Panda
  EXPECT_NEAR(s.tau_J(0), 0.0, 1e-3);
  EXPECT_NEAR(s.O_ddP_O(0), 0.0, 1e-12);
  EXPECT_NEAR(s.O_ddP_O(2), -9.81, 1e-9);
  EXPECT_EQ(panda.stats().protocol_errors, 0u);
}

TEST(ServedFci, JointPositionMotionReachesItsTargetAndFinishes) {
  ServedPanda panda("127.0.16.2");
  FciTestClient c("127.0.16.2", 1337);
  State s;
  connectAndRead(c, s);
  const std::array<double, 7> q0 = q(s);
  std::array<double, 7> delta{0.2, 0, 0, 0.3, 0, -0.2, 0};
  std::array<double, 7> target{};
  for (std::size_t i = 0; i < 7; ++i) target[i] = q0[i] + delta[i];
  const std::uint32_t id = startMove(c, 0, 0, s);  // joint impedance, joint position
  std::uint64_t t0 = 0;      // the first state answered, as libfranka's time starts at 0 there
  constexpr double T = 1.5;  // [s]
  int echoed = 0, checked = 0;
  std::array<double, 7> last_sent{};
  std::uint64_t last_sent_for = 0;
  s = answer(
      c, 2600,
      [&](const State& st, CommandOut& out) {
        if (last_sent_for != 0 && st.message_id() == last_sent_for + 1) {
          ++checked;
          bool same = true;
          for (std::size_t i = 0; i < 7; ++i) same = same && st.q_d(i) == last_sent[i];
          echoed += same ? 1 : 0;
        }
        if (t0 == 0) t0 = st.message_id();
        const double t = static_cast<double>(st.message_id() - t0) * 1e-3;
        const double f = t >= T ? 1.0 : 0.5 * (1.0 - std::cos(std::numbers::pi * t / T));
        std::array<double, 7> q_c{};
        for (std::size_t i = 0; i < 7; ++i) q_c[i] = q0[i] + delta[i] * f;
        out.q_c(q_c);
        out.finished(t >= T + 0.8);
        last_sent = q_c;
        last_sent_for = st.message_id();
      },
      [](const State& st) { return st.motion_generator_mode() == 0; });
  const std::optional<Response> done = responseTo(c, id);
  ASSERT_TRUE(done.has_value());
  EXPECT_EQ(done->status(), 0) << "errors " << s.errorList() << " at " << s.message_id() - t0
                               << " ms; missed " << panda.stats().missed_commands << ", stale "
                               << panda.stats().stale_commands;  // success
  EXPECT_EQ(s.robot_mode(), kIdle);
  EXPECT_FALSE(s.anyError());
  for (std::size_t i = 0; i < 7; ++i) {
    EXPECT_NEAR(s.q(i), target[i], 1e-5) << "joint " << i + 1;  // seen: 3e-13
  }
  // The state's q_d is the command it applied, bit for bit.
  // (a state after a late command shows the extrapolated point instead)
  EXPECT_GT(checked, 2000);
  EXPECT_GE(echoed, checked - static_cast<int>(panda.stats().missed_commands) - 5);
  EXPECT_GT(s.control_command_success_rate(), 0.9);
}

TEST(ServedFci, MotionGeneratorChecksEndTheMotionThenRecoveryAllowsTheNext) {
  ServedPanda panda("127.0.16.3");
  FciTestClient c("127.0.16.3", 1337);
  State s;
  connectAndRead(c, s);
  const std::array<double, 7> q0 = q(s);

  struct Case {
    const char* what;
    std::size_t flag;
    std::function<std::array<double, 7>(int k)> q_c;  // the k-th command
  };
  const std::vector<Case> cases{
      {"a first point 0.01 rad away", kStartPoseInvalid,
       [&](int) {
         auto q = q0;
         q[0] += 0.01;
         return q;
       }},
      {"a step of 0.01 rad in 1 ms (10 rad/s > 2.175)", kVelocityLimits,
       [&](int k) {
         auto q = q0;
         if (k >= 10) q[0] += 0.01;
         return q;
       }},
      {"1 rad/s from rest in 1 ms (1000 rad/s^2 > 15)", kVelocityDiscontinuity,
       [&](int k) {
         auto q = q0;
         if (k >= 10) q[0] += 0.001 * (k - 9);
         return q;
       }},
  };
  for (const Case& cs : cases) {
    SCOPED_TRACE(cs.what);
    const std::uint32_t id = startMove(c, 0, 0, s);
    int k = 0;
    s = answer(
        c, 200, [&](const State&, CommandOut& out) { out.q_c(cs.q_c(k++)); },
        [](const State& st) { return st.robot_mode() != kMove; });
    EXPECT_EQ(s.robot_mode(), kReflex);
    EXPECT_TRUE(s.error(cs.flag));
    EXPECT_TRUE(s.reflex_reason(cs.flag));
    EXPECT_EQ(s.motion_generator_mode(), 0);
    const std::optional<Response> r = responseTo(c, id);
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->status(), 6);  // reflex aborted
    // A new motion is not possible in Reflex; recovery brings the arm back.
    const std::uint32_t refused = c.request(1, movePayload(0, 0));
    const std::optional<Response> no = responseTo(c, refused);
    ASSERT_TRUE(no.has_value());
    EXPECT_EQ(no->status(), 3);
    const std::uint32_t aer = c.request(12, {});
    const std::optional<Response> ok = responseTo(c, aer, 5000);
    ASSERT_TRUE(ok.has_value());
    EXPECT_EQ(ok->status(), 0);
    ASSERT_TRUE(c.freshState(s));
    EXPECT_EQ(s.robot_mode(), kIdle);
    EXPECT_FALSE(s.anyError());
  }
}

// A Cartesian pose motion (Cartesian position generator, on `controller`): the EE
// 5 cm along O's x and up 3 cm along z (cosine, 1.5 s), its orientation held; the EE ends
// within 1e-5 of the target pose (the arm converges while it holds; the brakes then keep it). Then a 1 cm jump in 1 ms (10 m/s > 1.7 m/s) is a
// Cartesian velocity-limit violation (wire index 18).
void cartesianPoseMotion(const char* address, std::uint32_t controller) {
  ServedPanda panda(address);
  FciTestClient c(address, 1337);
  State s;
  connectAndRead(c, s);
  std::uint32_t id = startMove(c, controller, 2, s);
  std::array<double, 16> start{};
  for (std::size_t i = 0; i < 16; ++i) start[i] = s.at(1944, i);  // O_T_EE_c, as libfranka's
  const std::array<double, 3> delta{0.05, 0.0, 0.03};             // examples start from it
  std::uint64_t t0 = 0;
  constexpr double T = 1.5;
  auto pose = [&](double f) {
    std::array<double, 16> p = start;
    for (std::size_t i = 0; i < 3; ++i) p[12 + i] += delta[i] * f;
    return p;
  };
  auto put = [](CommandOut& out, const std::array<double, 16>& p) {
    for (std::size_t i = 0; i < 16; ++i) test::putAt(out.raw.data(), 120 + 8 * i, p[i]);
  };
  s = answer(
      c, 2600,
      [&](const State& st, CommandOut& out) {
        if (t0 == 0) t0 = st.message_id();
        const double t = static_cast<double>(st.message_id() - t0) * 1e-3;
        const double f = t >= T ? 1.0 : 0.5 * (1.0 - std::cos(std::numbers::pi * t / T));
        put(out, pose(f));
        out.finished(t >= T + 0.8);
      },
      [](const State& st) { return st.motion_generator_mode() == 0; });
  std::optional<Response> r = responseTo(c, id);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status(), 0) << "errors " << s.errorList();
  EXPECT_EQ(s.robot_mode(), kIdle);
  const std::array<double, 16> target = pose(1.0);
  // Seen: 2e-13 m on the joint impedance controller, 1.1e-7 m on the Cartesian one.
  for (std::size_t i = 12; i < 15; ++i) EXPECT_NEAR(s.O_T_EE(i), target[i], 1e-5) << i;
  for (std::size_t i = 0; i < 11; ++i) EXPECT_NEAR(s.O_T_EE(i), target[i], 1e-5) << i;

  id = startMove(c, controller, 2, s);
  for (std::size_t i = 0; i < 16; ++i) start[i] = s.at(1944, i);
  int k = 0;
  s = answer(
      c, 200,
      [&](const State&, CommandOut& out) {
        std::array<double, 16> p = start;
        if (++k > 10) p[12] += 0.01;
        put(out, p);
      },
      [](const State& st) { return st.robot_mode() != kMove; });
  EXPECT_EQ(s.robot_mode(), kReflex);
  EXPECT_TRUE(s.reflex_reason(18)) << s.errorList();
  r = responseTo(c, id);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status(), 6);
}

TEST(ServedFci, CartesianPoseMotionReachesItsTargetAndItsLimitsAreChecked) {
  cartesianPoseMotion("127.0.16.12", 0);  // on the joint impedance controller
}

// The same on the internal Cartesian impedance controller (K_x Desk's 3000 N/m, 300 Nm/rad).
TEST(ServedFci, CartesianImpedanceControllerTracksTheCartesianPoseMotion) {
  cartesianPoseMotion("127.0.16.13", 1);
}

TEST(ServedFci, ZeroTorqueHoldsTheArmAndATorqueJumpIsADiscontinuity) {
  ServedPanda panda("127.0.16.4");
  FciTestClient c("127.0.16.4", 1337);
  State s;
  connectAndRead(c, s);
  const std::array<double, 7> q0 = q(s);
  // Torque control as libfranka 0.9 starts it: external controller + joint velocity generator.
  std::uint32_t id = startMove(c, 2, 1, s);
  double worst = 0.0;
  s = answer(
      c, 3000,
      [&](const State& st, CommandOut& out) {
        for (std::size_t i = 0; i < 7; ++i) worst = std::max(worst, std::abs(st.q(i) - q0[i]));
        out.tau_J_d({});
        out.dq_c({});
      },
      [](const State& st) { return st.robot_mode() != kMove; });
  EXPECT_EQ(s.robot_mode(), kMove)
      << "errors " << s.errorList() << ", success rate " << s.control_command_success_rate();
  // The robot compensates gravity: no torque, no motion (the model is the world's to 1e-9).
  EXPECT_LT(worst, 1e-3);
  for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(s.tau_J_d(i), 0.0);
  EXPECT_GT(s.control_command_success_rate(), 0.9);

  // 2 Nm in one millisecond is 2000 Nm/s: FCI's limit is 1000.
  s = answer(
      c, 100,
      [&](const State&, CommandOut& out) {
        out.tau_J_d({0, 0, 0, 0, 0, 0, 2.0});
      },
      [](const State& st) { return st.robot_mode() != kMove; });
  EXPECT_EQ(s.robot_mode(), kReflex);
  EXPECT_TRUE(s.error(kTorqueDiscontinuity));
  const std::optional<Response> r = responseTo(c, id);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status(), 6);
}

TEST(ServedFci, APushIsACartesianReflexRecoveredBeforeTheNextMotion) {
  ServedPanda panda("127.0.16.5");
  FciTestClient c("127.0.16.5", 1337);
  State s;
  connectAndRead(c, s);
  // Joint torque thresholds out of reach (100 Nm), forces at 20 N: only the Cartesian reflex.
  std::vector<std::uint8_t> p;
  for (int k = 0; k < 4; ++k) {
    for (const std::uint8_t b : doubles({100, 100, 100, 100, 100, 100, 100})) p.push_back(b);
  }
  for (int k = 0; k < 4; ++k) {
    for (const std::uint8_t b : doubles({20, 20, 20, 25, 25, 25})) p.push_back(b);
  }
  ASSERT_EQ(p.size(), 416u);
  std::uint32_t id = c.request(4, p);
  std::optional<Response> r = responseTo(c, id);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status(), 0);
  // lower above upper: an invalid argument.
  std::vector<std::uint8_t> bad = p;
  test::putAt(bad.data(), 0, 50.0);   // lower torque acceleration[0]
  test::putAt(bad.data(), 56, 10.0);  // upper torque acceleration[0], below the lower
  id = c.request(4, bad);
  r = responseTo(c, id);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status(), 2);

  const std::uint32_t move = startMove(c, 2, 1, s);
  int k = 0;
  s = answer(
      c, 2000,
      [&](const State&, CommandOut& out) {
        if (++k == 200) panda.push(60.0);  // 60 N along x, well above 20 N
        out.tau_J_d({});
      },
      [](const State& st) { return st.robot_mode() != kMove; });
  panda.push(0.0);
  EXPECT_EQ(s.robot_mode(), kReflex);
  EXPECT_TRUE(s.reflex_reason(kCartesianReflex));
  EXPECT_FALSE(s.reflex_reason(kJointReflex));
  EXPECT_EQ(s.cartesian_collision(0), 1.0);
  r = responseTo(c, move);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status(), 6);

  id = c.request(12, {});
  r = responseTo(c, id, 5000);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status(), 0);
  ASSERT_TRUE(c.freshState(s));
  EXPECT_EQ(s.robot_mode(), kIdle);
  EXPECT_FALSE(s.anyError());
  EXPECT_EQ(s.cartesian_collision(0), 0.0);  // the latch is reset

  // The next motion: hold the position 0.2 s, finish.
  const std::uint32_t next = startMove(c, 0, 0, s);
  const std::array<double, 7> hold = q_d(s);
  k = 0;
  s = answer(
      c, 1000,
      [&](const State&, CommandOut& out) {
        out.q_c(hold);
        out.finished(++k > 200);
      },
      [](const State& st) { return st.motion_generator_mode() == 0; });
  r = responseTo(c, next);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status(), 0);
}

TEST(ServedFci, MissedCommandsAreCountedAndTwentyInARowAreAViolation) {
  ServedPanda panda("127.0.16.6");
  FciTestClient c("127.0.16.6", 1337);
  State s;
  connectAndRead(c, s);
  const std::uint32_t move = startMove(c, 2, 1, s);
  // 50 answered, 10 unanswered, 20 answered: 70 of 80 cycles (counted from the first answer).
  std::uint64_t first = 0;
  s = answer(
      c, 100,
      [&](const State& st, CommandOut& out) {
        if (first == 0) first = st.message_id();
        const std::uint64_t k = st.message_id() - first;
        out.tau_J_d({});
        if (k >= 50 && k < 60) out.message_id(0);  // answers no state: not a command
      },
      [&](const State& st) { return first != 0 && st.message_id() - first >= 80; });
  EXPECT_EQ(s.robot_mode(), kMove);
  // The state that shows cycle 80 counts cycles 0..79: 70 of 80 when this client kept time
  // (LockstepSuccessRateIsExact has the exact figure); a loaded machine can only add misses.
  EXPECT_LE(s.control_command_success_rate(), 71.0 / 80.0);
  EXPECT_GE(s.control_command_success_rate(), 0.5);
  EXPECT_GE(panda.stats().missed_commands, 9u);
  // Silence: the 20th missing command ends the motion.
  const TimeNs silent_from = drivers::monotonicNs();
  for (int i = 0; i < 200 && s.robot_mode() == kMove; ++i) ASSERT_TRUE(c.receiveState(s));
  const double silent_ms = static_cast<double>(drivers::monotonicNs() - silent_from) * 1e-6;
  EXPECT_EQ(s.robot_mode(), kReflex);
  EXPECT_TRUE(s.error(kCommunication));
  EXPECT_TRUE(s.reflex_reason(kCommunication));
  EXPECT_GT(silent_ms, 15.0);  // about 20 ms of states came first
  const std::optional<Response> r = responseTo(c, move);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status(), 6);
}

// The same count without the wall clock: the world stepped in this thread, each state answered
// (or not) before the next step, the robot's millisecond slept where a command is to be missed.
TEST(ServedFci, LockstepSuccessRateIsExact) {
  test::ServedPandaRig rig(0x7F00100A);  // 127.0.16.10
  sim::World& world = rig.world;
  FciServer& server = rig.server;
  auto step = [&] {
    server.beforeStep(world.time());
    world.step();
    server.afterStep(world.time());
  };
  FciTestClient c("127.0.16.10", 1337);
  std::vector<std::uint8_t> p(4);
  test::putAt(p.data(), 0, std::uint16_t{5});
  test::putAt(p.data(), 2, c.udpPort());
  c.request(0, p);
  step();
  ASSERT_TRUE(c.receive().has_value());
  State s;
  ASSERT_TRUE(c.receiveState(s));
  const std::uint32_t move = c.request(1, movePayload(2, 1));
  step();
  ASSERT_TRUE(c.receive().has_value());
  // Cycle k answers the state of cycle k - 1; cycles 50..59 go unanswered.
  std::vector<double> rate;
  for (int k = 0; k < 200; ++k) {
    ASSERT_TRUE(c.newestState(s, 100));
    rate.push_back(s.control_command_success_rate());
    if ((k >= 50 && k < 60) || k >= 100) {
      drivers::sleepNs(600'000);  // the state is due: its answer is missed
    } else {
      CommandOut out;
      out.message_id(s.message_id());
      out.tau_J_d({});
      c.send(out);
    }
    if (s.robot_mode() != kMove) break;
    step();
  }
  // rate[k] is read at iteration k: the window holds the k cycles that took the answers of
  // iterations 0..k-1 (the first answer starts it), the last 100 of them once full.
  EXPECT_EQ(rate[50], 1.0);
  EXPECT_DOUBLE_EQ(rate[60], 50.0 / 60.0);
  EXPECT_DOUBLE_EQ(rate[80], 70.0 / 80.0);
  EXPECT_DOUBLE_EQ(rate[100], 90.0 / 100.0);
  EXPECT_DOUBLE_EQ(rate[110], 80.0 / 100.0);  // iterations 10..109: misses 50..59, 100..109
  // Silent from iteration 100 on: the 20th missed cycle ends the motion, which the state read
  // at iteration 120 shows.
  EXPECT_EQ(s.robot_mode(), kReflex);
  EXPECT_TRUE(s.error(kCommunication));
  EXPECT_EQ(rate.size(), 121u);
  EXPECT_EQ(server.stats().missed_commands, 30u);
  step();
  const std::optional<Response> r = responseTo(c, move);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status(), 6);
}

TEST(ServedFci, AClientGoneInAMotionLeavesTheArmBrakedForTheNext) {
  ServedPanda panda("127.0.16.11");
  {
    FciTestClient c("127.0.16.11", 1337);
    State s;
    connectAndRead(c, s);
    startMove(c, 2, 1, s);
    s = answer(
        c, 100, [](const State&, CommandOut& out) { out.tau_J_d({}); },
        [](const State&) { return false; });
    EXPECT_EQ(s.robot_mode(), kMove);
  }  // the program ends without finishing its motion
  ASSERT_TRUE(eventually([&] { return !panda.stats().connected; }));
  EXPECT_FALSE(panda.stats().in_motion);
  FciTestClient c("127.0.16.11", 1337);
  State s;
  connectAndRead(c, s);
  ASSERT_TRUE(c.freshState(s));
  EXPECT_EQ(s.robot_mode(), kIdle);
  EXPECT_EQ(s.motion_generator_mode(), 0);
  EXPECT_FALSE(s.anyError());
  const std::uint32_t move = startMove(c, 0, 0, s);
  const std::array<double, 7> hold = q_d(s);
  int k = 0;
  s = answer(
      c, 1000,
      [&](const State&, CommandOut& out) {
        out.q_c(hold);
        out.finished(++k > 100);
      },
      [](const State& st) { return st.motion_generator_mode() == 0; });
  const std::optional<Response> r = responseTo(c, move);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status(), 0);
}

TEST(ServedFci, StopMovePreemptsTheMotion) {
  ServedPanda panda("127.0.16.7");
  FciTestClient c("127.0.16.7", 1337);
  State s;
  connectAndRead(c, s);
  const std::uint32_t move = startMove(c, 0, 0, s);
  const std::array<double, 7> hold = q_d(s);
  s = answer(
      c, 100, [&](const State&, CommandOut& out) { out.q_c(hold); },
      [](const State&) { return false; });
  const std::uint32_t stop = c.request(2, {});
  std::optional<Response> a = c.receive();
  std::optional<Response> b = c.receive();
  ASSERT_TRUE(a.has_value() && b.has_value());
  if (a->command_id != move) std::swap(a, b);
  EXPECT_EQ(a->command_id, move);
  EXPECT_EQ(a->status(), 2);  // preempted
  EXPECT_EQ(b->command_id, stop);
  EXPECT_EQ(b->status(), 0);
  ASSERT_TRUE(c.newestState(s));
  ASSERT_TRUE(c.newestState(s));
  EXPECT_EQ(s.robot_mode(), kIdle);
  EXPECT_EQ(s.motion_generator_mode(), 0);
}

TEST(ServedFci, SettersAnswerAsTheRobotAndShowInTheState) {
  ServedPanda panda("127.0.16.8");
  FciTestClient c("127.0.16.8", 1337);
  State s;
  connectAndRead(c, s);
  auto status = [&](std::uint32_t command, const std::vector<std::uint8_t>& p) {
    const std::uint32_t id = c.request(command, p);
    const std::optional<Response> r = responseTo(c, id);
    return r ? static_cast<int>(r->status()) : -1;
  };
  EXPECT_EQ(status(5, doubles({3000, 3000, 3000, 2500, 2500, 2000, 2000})), 0);
  EXPECT_EQ(status(5, doubles({20000, 3000, 3000, 2500, 2500, 2000, 2000})), 2);
  EXPECT_EQ(status(6, doubles({3000, 3000, 3000, 300, 300, 300})), 0);
  EXPECT_EQ(status(6, doubles({3000, 3000, 3000, 300, 300, 301})), 2);
  EXPECT_EQ(status(7, std::vector<std::uint8_t>(7, 0)), 0);
  EXPECT_EQ(status(11, doubles({100, 100, 100, 100, 100})), 0);
  // SetLoad: 0.5 kg at 0.1 m along z.
  EXPECT_EQ(status(10, doubles({0.5, 0, 0, 0.1, 1e-3, 0, 0, 0, 1e-3, 0, 0, 0, 1e-3})), 0);
  EXPECT_EQ(status(10, doubles({-0.5, 0, 0, 0.1, 1e-3, 0, 0, 0, 1e-3, 0, 0, 0, 1e-3})), 2);
  // SetNEToEE: 0.1 m along NE's z. SetEEToK: not a rotation.
  EXPECT_EQ(status(9, doubles({1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0.1, 1})), 0);
  EXPECT_EQ(status(8, doubles({2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1})), 2);
  // GetCartesianLimit: status, size[3], frame[16], active: 154 bytes.
  {
    std::vector<std::uint8_t> p(4);
    test::putAt(p.data(), 0, std::int32_t{1});
    const std::uint32_t id = c.request(3, p);
    const std::optional<Response> r = responseTo(c, id);
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->payload.size(), 154u);
  }
  // LoadModelLibrary: status 0 and the library for x64 Linux, status 1 for ARM64
  // (tests/served_fci_model_test.cpp checks the library itself).
  EXPECT_EQ(status(13, {0, 0}), 0);
  EXPECT_EQ(status(13, {3, 0}), 1);
  ASSERT_TRUE(c.newestState(s));
  ASSERT_TRUE(c.newestState(s));
  EXPECT_EQ(s.m_load(), 0.5);
  EXPECT_EQ(s.F_x_Cload(2), 0.1);
  EXPECT_NEAR(s.NE_T_EE(14), 0.1, 1e-15);
  const Eigen::Matrix4d F_T_EE = poseAt(s, 264);
  EXPECT_LT((poseAt(s, 520) * poseAt(s, 648) - F_T_EE).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((poseAt(s, 8) - flangeByDh(q(s)) * F_T_EE).cwiseAbs().maxCoeff(), 1e-6);
  // Setters are refused during a motion.
  startMove(c, 0, 0, s);
  const std::array<double, 7> hold = q_d(s);
  std::uint32_t id = 0;
  s = answer(
      c, 50,
      [&](const State&, CommandOut& out) {
        out.q_c(hold);
        if (id == 0) id = c.request(5, doubles({3000, 3000, 3000, 2500, 2500, 2000, 2000}));
      },
      [](const State&) { return false; });
  const std::optional<Response> r = responseTo(c, id);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status(), 1);
}

TEST(ServedFci, MalformedInputClosesThatConnectionAndTheServerKeepsServing) {
  ServedPanda panda("127.0.16.9");
  // Each case waits until the server has counted it, so the next client is not turned away
  // as a second one.
  std::uint64_t expected = 0;
  auto counted = [&] {
    ++expected;
    return eventually([&] { return panda.stats().protocol_errors == expected; });
  };
  auto header = [](std::uint32_t command, std::uint32_t size) {
    std::vector<std::uint8_t> h(12);
    test::putAt(h.data(), 0, command);
    test::putAt(h.data(), 4, std::uint32_t{7});
    test::putAt(h.data(), 8, size);
    return h;
  };
  {  // a short header, then the client hangs up
    FciTestClient c("127.0.16.9", 1337);
    ASSERT_TRUE(c.tcpConnected());
    c.sendRaw({0, 0, 0, 0, 7, 0});
  }
  EXPECT_TRUE(counted());
  {  // a size that lies
    FciTestClient c("127.0.16.9", 1337);
    std::vector<std::uint8_t> m = header(0, 100);
    m.resize(100, 0);
    c.sendRaw(m);
    EXPECT_TRUE(c.closedByServer());
  }
  EXPECT_TRUE(counted());
  {  // an unknown command
    FciTestClient c("127.0.16.9", 1337);
    c.sendRaw(header(99, 12));
    EXPECT_TRUE(c.closedByServer());
  }
  EXPECT_TRUE(counted());
  {  // a truncated payload that never completes (the test server's timeout: 200 ms)
    FciTestClient c("127.0.16.9", 1337);
    std::vector<std::uint8_t> m = header(0, 16);
    m.push_back(5);
    m.push_back(0);
    c.sendRaw(m);
    EXPECT_TRUE(c.closedByServer());
  }
  EXPECT_TRUE(counted());
  {  // a command before Connect
    FciTestClient c("127.0.16.9", 1337);
    c.sendRaw(header(2, 12));
    EXPECT_TRUE(c.closedByServer());
  }
  EXPECT_TRUE(counted());
  {  // a client that says nothing (the test server's timeout: 200 ms)
    FciTestClient c("127.0.16.9", 1337);
    EXPECT_TRUE(c.closedByServer());
  }
  EXPECT_TRUE(counted());
  // Still serving: a proper client, and a second one is turned away meanwhile.
  FciTestClient c("127.0.16.9", 1337);
  State s;
  connectAndRead(c, s);
  {
    FciTestClient second("127.0.16.9", 1337);
    EXPECT_TRUE(second.closedByServer());
  }
  // Datagrams of the wrong size are dropped and counted; the stream goes on.
  std::array<std::uint8_t, 371> junk{};
  c.sendDatagram(junk.data(), 100);
  c.sendDatagram(junk.data(), 371);
  c.sendDatagram(junk.data(), 0);
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(c.receiveState(s));
  const FciServerStats st = panda.stats();
  EXPECT_EQ(st.bad_datagrams, 3u);
  EXPECT_EQ(st.protocol_errors, 6u);
  EXPECT_EQ(st.refused_connections, 1u);
  EXPECT_TRUE(st.connected);
  EXPECT_EQ(s.robot_mode(), kIdle);
}

}  // namespace
}  // namespace hil::devices
