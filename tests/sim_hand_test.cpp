// SimHand (SVH and SIH): speed limits, homing, couplings, currents, contact blocking, noise.
// Every expected number is worked out by hand from the published SVH settings
// (devices.md section 1, schunk_svh_library's position settings, svh.urdf.xacro), not read
// from the model.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>

#include "drivers/sim/sim_hand.hpp"
#include "tests/support/sim_hand_rig.hpp"

namespace hil::sim {
namespace {

using controllers::HandCommand;
using controllers::HandState;
using Kind = SimHandConfig::Kind;

constexpr std::size_t kSvhChannels = 9;

// dwmx [ticks/s] x range [rad] / (max_offset - min_offset) [ticks], per SVH channel:
//   thumb flexion   65000 x 0.97 / 170000 = 0.370882   thumb opposition 50000 x 0.99 / 145000
//   = 0.341379;  distal 45000 x 1.33 / 45000 = 1.33;  proximal 40000 x 0.8 / 40000 = 0.8;
//   ring, pinky 45000 x 0.98 / 45000 = 0.98;  spread 25000 x 0.58 / 45000 = 0.322222  [rad/s]
constexpr std::array<double, kSvhChannels> kSvhSpeed{0.370882, 0.341379, 1.33, 0.8,     1.33,
                                                     0.8,      0.98,     0.98, 0.322222};
// URDF upper limits [rad] (devices.md).
constexpr std::array<double, kSvhChannels> kSvhMax{0.9704,  0.9879,  1.334,   0.79849, 1.334,
                                                   0.79849, 0.98175, 0.98175, 0.5829};
// Current limits [A] (devices.md: 500/500/300/350/300/350/300/300/500 mA).
constexpr std::array<double, kSvhChannels> kSvhLimit{0.5, 0.5, 0.3, 0.35, 0.3, 0.35, 0.3, 0.3, 0.5};

struct Bench {
  explicit Bench(SimHandConfig c, std::vector<ObjectDescription> objects = {})
      : world(test::avatarOnlyWorld(std::move(objects))) {
    if (c.arm_base_link.empty()) {
      c.arm_base_link =
          c.kind == Kind::kSvh ? "avatar/right_panda_link0" : "avatar/left_panda_link0";
    }
    hand = std::make_unique<SimHand>(world, "hand", c);
    hand->configure();
    hand->activate();
    EXPECT_TRUE(hand->read(world.time(), state).ok());
  }
  ~Bench() { hand.reset(); }
  void cycle(const HandCommand& cmd) {
    EXPECT_TRUE(hand->write(world.time(), cmd).ok());
    world.step();
    EXPECT_TRUE(hand->read(world.time(), state).ok());
  }
  World world;
  std::unique_ptr<SimHand> hand;
  HandState state;
};

SimHandConfig quiet(Kind kind) {
  SimHandConfig c;
  c.kind = kind;
  c.arm_base_link.clear();
  c.current_noise_std = 0.0;
  c.start_at_idle = false;
  return c;
}

TEST(SimHand, SvhChannelTableIsTheDriversWithPublishedSpeeds) {
  Bench b(quiet(Kind::kSvh));
  ASSERT_EQ(b.hand->channelCount(), kSvhChannels);
  EXPECT_EQ(b.hand->channel(0).name, "Thumb_Flexion");
  EXPECT_EQ(b.hand->channel(8).name, "Finger_Spread");
  for (std::size_t i = 0; i < kSvhChannels; ++i) {
    EXPECT_DOUBLE_EQ(b.hand->channel(i).position_max, kSvhMax[i]) << i;
    EXPECT_DOUBLE_EQ(b.hand->channel(i).current_limit, kSvhLimit[i]) << i;
    EXPECT_NEAR(b.hand->channelModel(i).speed_max, kSvhSpeed[i], 1e-6) << i;
  }
  EXPECT_EQ(b.hand->jointCount(), 20u);
}

// From 0, a whole-range command: every step moves at most speed x 1 ms, and the end is reached
// after range / speed (rounded up to whole steps), not earlier.
void checkFullRangeMoves(Kind kind, const std::vector<double>& speed,
                         const std::vector<double>& range) {
  Bench b(quiet(kind));
  const std::size_t n = b.hand->channelCount();
  ASSERT_EQ(n, speed.size());
  HandCommand cmd;
  for (std::size_t i = 0; i < n; ++i) cmd.position_d[i] = range[i];
  std::vector<double> reached_at(n, -1.0);
  std::vector<double> previous(n, 0.0);
  for (int k = 1; k <= 4000; ++k) {
    b.cycle(cmd);
    for (std::size_t i = 0; i < n; ++i) {
      const double step = b.state.position[i] - previous[i];
      EXPECT_LE(step, speed[i] * 1e-3 * (1.0 + 1e-6)) << "channel " << i << " step " << k;
      EXPECT_GE(step, 0.0) << i;
      previous[i] = b.state.position[i];
      if (reached_at[i] < 0 && b.state.position[i] >= range[i] - 1e-12) reached_at[i] = k * 1e-3;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double expected = std::ceil(range[i] / speed[i] / 1e-3 - 1e-6) * 1e-3;
    EXPECT_NEAR(reached_at[i], expected, 1.5e-3) << "channel " << i;
    EXPECT_DOUBLE_EQ(b.state.position[i], range[i]) << i;
  }
}

TEST(SimHand, SvhChannelsReachTheirRangeEndsAtTheSpeedLimit) {
  // e.g. thumb flexion 0.9704 / 0.370882 = 2.6164 s; index distal 1.334 / 1.33 = 1.0030 s.
  checkFullRangeMoves(Kind::kSvh, {kSvhSpeed.begin(), kSvhSpeed.end()},
                      {kSvhMax.begin(), kSvhMax.end()});
}

TEST(SimHand, SihChannelsReachTheirRangeEndsAtTheSpeedLimit) {
  // Five channels of 0..pi/2 (1.5708 rad), each in 1 s.
  checkFullRangeMoves(Kind::kSih, std::vector<double>(5, 1.5708), std::vector<double>(5, 1.5708));
}

TEST(SimHand, SvhHomesToTheIdlePositions) {
  SimHandConfig c = quiet(Kind::kSvh);
  c.start_at_idle = true;
  Bench b(c);
  EXPECT_TRUE(b.state.homed);
  EXPECT_EQ(b.state.channel_count, 9);
  // (idle - zero) x ticks2rad: thumb flexion (-15000 + 5000) x (-0.97 / 170000) = 0.0570588;
  // index proximal (8000 - 2000) x 0.8 / 40000 = 0.12; index distal 6000 x 1.33 / 45000 =
  // 0.177333; spread 23000 x 0.58 / 45000 = 0.296444 [rad].
  EXPECT_NEAR(b.state.position[0], 0.0570588, 1e-6);
  EXPECT_NEAR(b.state.position[2], 0.177333, 1e-6);
  EXPECT_NEAR(b.state.position[3], 0.12, 1e-9);
  EXPECT_NEAR(b.state.position[8], 0.296444, 1e-6);
}

TEST(SimHand, RefusesOutOfRangeTargetsAndKeepsTheLastGoodOne) {
  Bench b(quiet(Kind::kSvh));
  HandCommand good;
  good.position_d[3] = 0.4;
  ASSERT_TRUE(b.hand->write(b.world.time(), good).ok());
  HandCommand bad = good;
  bad.position_d[8] = 0.5829 + 1e-6;
  EXPECT_EQ(b.hand->write(b.world.time(), bad).code, drivers::StatusCode::kRefused);
  for (int k = 0; k < 1000; ++k) b.world.step();
  ASSERT_TRUE(b.hand->read(b.world.time(), b.state).ok());
  EXPECT_DOUBLE_EQ(b.state.position[3], 0.4);
  EXPECT_DOUBLE_EQ(b.state.position[8], 0.0);
}

TEST(SimHand, SvhCouplingsFollowThePublishedMimicMultipliers) {
  Bench b(quiet(Kind::kSvh));
  HandCommand cmd;
  cmd.position_d = {0.9, 0.6, 1.2, 0.7, 1.0, 0.5, 0.9, 0.8, 0.5};
  for (int k = 0; k < 3000; ++k) b.cycle(cmd);
  auto joint = [&](std::string_view name) {
    for (std::size_t j = 0; j < b.hand->jointCount(); ++j) {
      if (b.hand->jointName(j) == name) return b.hand->jointPosition(j);
    }
    ADD_FAILURE() << "no joint " << name;
    return 0.0;
  };
  // svh.urdf.xacro: j3 = 1.01511 thumb flexion, j4 = 1.44889 thumb flexion, j14 = 1.0450 index
  // distal, j15 = 1.0454 middle distal, j12 = 1.3588 ring, j16 = 1.42093 ring, j13 = 1.3588
  // pinky, j17 = 1.42307 pinky, index/ring spread = 0.5 finger spread, j5 = thumb opposition.
  EXPECT_NEAR(joint("j3"), 1.01511 * 0.9, 1e-12);
  EXPECT_NEAR(joint("j4"), 1.44889 * 0.9, 1e-12);
  EXPECT_NEAR(joint("j5"), 0.6, 1e-12);
  EXPECT_NEAR(joint("j14"), 1.0450 * 1.2, 1e-12);
  EXPECT_NEAR(joint("j15"), 1.0454 * 1.0, 1e-12);
  EXPECT_NEAR(joint("j12"), 1.3588 * 0.9, 1e-12);
  EXPECT_NEAR(joint("j16"), 1.42093 * 0.9, 1e-12);
  EXPECT_NEAR(joint("j13"), 1.3588 * 0.8, 1e-12);
  EXPECT_NEAR(joint("j17"), 1.42307 * 0.8, 1e-12);
  EXPECT_NEAR(joint("index_spread"), 0.25, 1e-12);
  EXPECT_NEAR(joint("ring_spread"), 0.25, 1e-12);
  EXPECT_NEAR(joint("Finger_Spread"), 0.5, 1e-12);
  EXPECT_NEAR(joint("Index_Finger_Proximal"), 0.7, 1e-12);
}

TEST(SimHand, MiddleFingertipMatchesTheChainWorkedOutByHand) {
  // Middle finger (no spread joint): base at (0.055, -0.011, -0.012) in the hand frame,
  // phalanges 50.04, 32 and 22 mm, flexing in the x-z plane of the hand frame.
  Bench b(quiet(Kind::kSvh));
  HandCommand cmd;
  cmd.position_d[5] = 0.5;  // proximal 0.5 rad; distal channel 0
  for (int k = 0; k < 1000; ++k) b.cycle(cmd);
  b.world.step();  // the geometry is placed at the start of a step
  const Isometry3d X_WH = b.world.pose(b.world.body("avatar/right_hand_frame"));
  // tip = base + 0.10404 (cos 0.5, 0, sin 0.5) = (0.055 + 0.091304, -0.011, -0.012 + 0.049880)
  const Vector3d tip_H(0.055 + 0.10404 * 0.8775826, -0.011, -0.012 + 0.10404 * 0.4794255);
  EXPECT_LT((X_WH.inverse() * b.hand->fingertip_W(2) - tip_H).norm(), 1e-6);
}

TEST(SimHand, FreeMotionDrawsOnlyFrictionCurrent) {
  Bench b(quiet(Kind::kSvh));
  HandCommand cmd;
  for (std::size_t i = 0; i < kSvhChannels; ++i) cmd.position_d[i] = 0.9 * kSvhMax[i];
  double max_moving = 0.0;
  for (int k = 0; k < 500; ++k) {
    b.cycle(cmd);
    for (std::size_t i = 0; i < kSvhChannels; ++i) {
      max_moving = std::max(max_moving, std::abs(b.state.current[i]));
    }
  }
  // Coulomb 0.03 A + viscous 0.05 A at full speed = 0.08 A, below every brake threshold
  // (0.18 A and up).
  EXPECT_NEAR(max_moving, 0.08, 1e-9);
  for (int k = 0; k < 3000; ++k) b.cycle(cmd);
  for (std::size_t i = 0; i < kSvhChannels; ++i) EXPECT_EQ(b.state.current[i], 0.0) << i;
}

// A static plate 30 mm in front of the palm (its near face at z_H = 0.03, 20 mm thick), wide
// enough for every finger. The straight index finger (base z_H = -0.012, capsule radius 9 mm,
// 96.04 mm to the tip) swinging about its MCP touches it when
// -0.012 + 0.09604 sin(phi) + 0.009 = 0.03, i.e. phi = asin(0.033 / 0.09604) = 0.35082 rad.
struct PlateBench : Bench {
  static std::vector<ObjectDescription> plate() {
    const Isometry3d X_WH = test::avatarHandFrame("right_");
    return {
        test::boxInHandFrame("plate", X_WH, Vector3d(0.10, 0.0, 0.04), Vector3d(0.20, 0.20, 0.02))};
  }
  PlateBench() : Bench(quiet(Kind::kSvh), plate()) {}
};

TEST(SimHand, ClosingOnAnObjectStopsTheFingerAndDrivesTheCurrentToTheLimit) {
  PlateBench b;
  HandCommand cmd;
  cmd.position_d[3] = 0.79849;  // index proximal: close fully
  double peak_free = 0.0;
  int blocked_at = -1;
  for (int k = 1; k <= 2000; ++k) {
    b.cycle(cmd);
    if (blocked_at < 0 && b.hand->blockedClosing(3)) blocked_at = k;
    if (blocked_at < 0) peak_free = std::max(peak_free, std::abs(b.state.current[3]));
  }
  ASSERT_GT(blocked_at, 0) << "the finger never touched the plate";
  EXPECT_LE(peak_free, 0.08 + 1e-9);
  // Stopped at the plate: within the touch distance (0.5 mm / 96 mm = 5 mrad) and a step.
  EXPECT_NEAR(b.state.position[3], 0.35082, 0.008);
  // Reached after about 0.35082 / 0.8 rad/s = 0.4385 s of free motion.
  EXPECT_NEAR(blocked_at * 1e-3, 0.4385, 0.012);
  // Blocked for 1.5 s: the current sits at the limit (350 mA).
  EXPECT_DOUBLE_EQ(b.state.current[3], 0.35);
  // The tip pushes into the plate for the distal channel too; other fingers are free.
  EXPECT_TRUE(b.hand->blockedClosing(2));
  EXPECT_FALSE(b.hand->blockedClosing(5));
  EXPECT_FALSE(b.hand->blockedOpening(3));
  // Opening: the set point, wound up to the target 0.79849 while blocked (as the firmware's
  // ramp does), first runs back at 0.8 rad/s: the finger keeps pressing for
  // (0.79849 - q_stop) / 0.8 = 0.56 s, then opens freely and its current falls to friction.
  const double q_stop = b.state.position[3];
  const double release_s = (0.79849 - q_stop) / 0.8;
  cmd.position_d[3] = 0.0;
  int released_at = -1;
  for (int k = 1; k <= 800; ++k) {
    b.cycle(cmd);
    if (released_at < 0 && b.state.position[3] < q_stop) released_at = k;
  }
  EXPECT_NEAR(released_at * 1e-3, release_s, 2e-3);
  EXPECT_LT(std::abs(b.state.current[3]), 0.08 + 1e-9);
  // 0.8 s after the command the set point is at 0.79849 - 0.64 = 0.15849 and the finger with it.
  EXPECT_NEAR(b.state.position[3], 0.79849 - 0.8 * 0.8, 1e-9);
  EXPECT_FALSE(b.hand->blockedClosing(3));
}

TEST(SimHand, CurrentRisesAlongTheControllerGainWhileBlocked) {
  // Blocked, the set point runs on at 0.8 rad/s and i = kp (w - q), kp = 0.8 mA/tick x
  // 40000 ticks / 0.8 rad = 40 A/rad: the limit 0.35 A is reached 8.75 mrad, i.e. 10.9 ms, after
  // the block.
  PlateBench b;
  HandCommand cmd;
  cmd.position_d[3] = 0.79849;
  int blocked_at = -1, at_limit = -1;
  for (int k = 1; k <= 1000 && at_limit < 0; ++k) {
    b.cycle(cmd);
    if (blocked_at < 0 && b.hand->blockedClosing(3)) blocked_at = k;
    if (at_limit < 0 && b.state.current[3] >= 0.35) at_limit = k;
  }
  ASSERT_GT(blocked_at, 0);
  ASSERT_GT(at_limit, 0);
  EXPECT_NEAR(at_limit - blocked_at, 10.9, 2.0);
}

TEST(SimHand, ClosingAroundACanDrivesTheIndexCurrentAboveTheBrakeThreshold) {
  // scenarios/safety/glove-brake-contact.yaml's premise: a can (radius 33 mm, axis along the
  // hand's y) against the palm; the glove asks for flexion 0.9 on the fingers, 0.5 on the thumb.
  // Mapped: index proximal 0.9 x 0.79849 = 0.71864 rad, distal 0.9 x 1.334 = 1.2006 rad. The
  // index closes onto the can and stops; its current goes to the channel limits (proximal
  // 0.35 A, distal 0.3 A), above the scenario's 0.25 A and the brake's 0.20 A.
  const Isometry3d X_WH = test::avatarHandFrame("right_");
  ObjectDescription can;
  can.name = "can";
  can.shape = ShapeKind::kCylinder;
  can.size = Vector3d(0.033, 0.12, 0.0);
  can.X_WB = X_WH;
  can.X_WB.linear() =
      X_WH.linear() * Eigen::AngleAxisd(std::numbers::pi / 2, Vector3d::UnitX()).toRotationMatrix();
  can.X_WB.translation() = X_WH * Vector3d(0.07, 0.0, 0.034);
  Bench b(quiet(Kind::kSvh), {can});
  HandCommand cmd;
  cmd.position_d = {0.5 * 0.9704,  0.5 * 0.9879,  0.9 * 1.334,
                    0.9 * 0.79849, 0.9 * 1.334,   0.9 * 0.79849,
                    0.9 * 0.98175, 0.9 * 0.98175, 0.0};
  for (int k = 0; k < 2000; ++k) b.cycle(cmd);
  const double index_current = std::max(std::abs(b.state.current[2]), std::abs(b.state.current[3]));
  EXPECT_GT(index_current, 0.25);
  EXPECT_DOUBLE_EQ(index_current, 0.35);
  EXPECT_LT(b.state.position[3], 0.9 * 0.79849);  // stopped short of the target
}

TEST(SimHand, CurrentNoiseIsSeeded) {
  auto run = [](std::uint64_t seed) {
    SimHandConfig c;
    c.seed = seed;
    Bench b(c);
    HandCommand cmd = {};
    for (std::size_t i = 0; i < 9; ++i) cmd.position_d[i] = b.state.position[i];
    std::vector<double> currents;
    for (int k = 0; k < 200; ++k) {
      b.cycle(cmd);
      currents.push_back(b.state.current[0]);
    }
    return currents;
  };
  const auto a = run(7), a2 = run(7), c = run(8);
  EXPECT_EQ(a, a2);
  EXPECT_NE(a, c);
  double var = 0.0;
  for (double v : a) var += v * v;  // holding still: the current is the noise alone
  EXPECT_NEAR(std::sqrt(var / static_cast<double>(a.size())), 0.002, 0.0004);
}

}  // namespace
}  // namespace hil::sim
