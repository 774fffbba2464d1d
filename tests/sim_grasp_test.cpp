// Grasping with the simulated hands: the finger pads' contact forces hold a dynamic object,
// show in the channel currents and travel through the hand into the arm and its F/T sensor.
// The numbers come from the issue (#6: 0.2 kg bar, 0.5 m/s, < 5 mm over 10 s), the fixtures'
// mass table (SVH stand-in 1.3 kg beyond the sensor) and the hand's published current limits.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <optional>
#include <string>

#include "controllers/arm_model.hpp"
#include "controllers/pose_math.hpp"
#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/sim_ft_sensor.hpp"
#include "drivers/sim/sim_hand.hpp"
#include "tests/support/sim_hand_rig.hpp"

namespace hil::sim {
namespace {

using controllers::HandCommand;
using controllers::HandState;
using Kind = SimHandConfig::Kind;

constexpr double kG = 9.81;

/// One of the avatar's arms with its hand (right: SVH, left: SIH) and HEX-E, a joint PD about
/// a desired trajectory that differential IK makes from a Cartesian palm path (SimArm adds
/// gravity compensation, as FCI).
struct GraspRig {
  /// `q_start`: the arm's joint positions at t = 0 (none: the URDF's ready pose).
  explicit GraspRig(std::vector<ObjectDescription> objects,
                    const std::string& side_prefix = "right_",
                    const std::optional<Vector7d>& q_start = std::nullopt)
      : prefix(side_prefix),
        world(describe(std::move(objects), side_prefix, q_start)),
        model(controllers::ArmModel::fromFile(
            std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/avatar.urdf", side_prefix + "panda_link0",
            side_prefix + "hand_frame")),
        data(model.makeData()) {
    const std::string base = "avatar/" + side_prefix + "panda_link0";
    SimArmConfig ac;
    ac.base_link = base;
    // The fast back-and-forth is on purpose: reflex thresholds out of the way.
    ac.thresholds.upper_torque = ac.thresholds.lower_torque = {87, 87, 87, 87, 12, 12, 12};
    ac.thresholds.upper_force = ac.thresholds.lower_force = {100, 100, 100, 30, 30, 30};
    arm = std::make_unique<SimArm>(world, "arm", ac);
    SimFtSensorConfig fc;
    fc.arm_base_link = base;
    fc.force_noise_std = 0.0;
    fc.torque_noise_std = 0.0;
    ft = std::make_unique<SimFtSensor>(world, "ft", fc);
    SimHandConfig hc;
    hc.kind = side_prefix == "left_" ? Kind::kSih : Kind::kSvh;
    hc.arm_base_link = base;
    hc.current_noise_std = 0.0;
    hand = std::make_unique<SimHand>(world, "hand", hc);
    arm->configure();
    arm->activate();
    ft->configure();
    ft->activate();
    hand->configure();
    hand->activate();
    (void)arm->read(world.time(), state);
    q_d = controllers::toVector(state.q);
    X_OP_d = model.pose(data, q_d, model.tipFrame());
    X_WO = world.armInfo(world.arm(base)).X_WO;
    (void)hand->read(world.time(), hand_state);
  }
  static WorldDescription describe(std::vector<ObjectDescription> objects,
                                   const std::string& side_prefix,
                                   const std::optional<Vector7d>& q_start) {
    WorldDescription d = test::avatarOnlyWorld(std::move(objects));
    if (q_start) d.assemblies[0].initial_q.emplace_back(side_prefix, *q_start);
    return d;
  }
  ~GraspRig() {
    hand.reset();
    ft.reset();
    arm.reset();
  }

  /// One 1 ms cycle; `v_W` [m/s] moves the palm's desired pose.
  void cycle(const HandCommand& hand_cmd, const Vector3d& v_W = Vector3d::Zero(),
             bool keep_target = false) {
    if (!keep_target) X_OP_d.translation() += X_WO.linear().transpose() * v_W * kStepS;
    const Vector7d q_prev = q_d;
    for (int k = 0; k < 3; ++k) q_d += model.ikStep(data, q_d, X_OP_d, model.tipFrame(), 0.01);
    const Vector7d dq_d = (q_d - q_prev) / kStepS;
    (void)arm->read(world.time(), state);
    const Vector7d q = controllers::toVector(state.q);
    const Vector7d dq = controllers::toVector(state.dq);
    Vector7d K, D;
    K << 600, 600, 600, 600, 250, 150, 50;
    D << 30, 30, 30, 30, 10, 8, 4;
    const Vector7d tau = K.cwiseProduct(q_d - q) + D.cwiseProduct(dq_d - dq);
    // FCI refuses torque steps above 1000 Nm/s: limit the rate as libfranka's client does.
    tau_c += (tau - tau_c).cwiseMax(-0.99).cwiseMin(0.99);
    controllers::ArmCommand cmd;
    for (int j = 0; j < 7; ++j) cmd.tau_J[static_cast<std::size_t>(j)] = tau_c[j];
    const drivers::Status st = arm->write(world.time(), cmd);
    if (!st.ok()) refusal = st.reason;
    (void)ft->read(world.time(), wrench);
    (void)hand->write(world.time(), hand_cmd);
    world.step();
    (void)hand->read(world.time(), hand_state);
  }

  /// Moves the palm's desired pose to `X_W_target` along a straight line (and a slerp) in
  /// `seconds`.
  void moveTo(const Isometry3d& X_W_target, double seconds, const HandCommand& hand_cmd) {
    const Isometry3d X_OP_0 = X_OP_d;
    const Isometry3d X_OP_1 = X_WO.inverse() * X_W_target;
    const Eigen::Quaterniond q0(X_OP_0.linear()), q1(X_OP_1.linear());
    const int steps = static_cast<int>(seconds / kStepS);
    for (int k = 1; k <= steps; ++k) {
      const double u = static_cast<double>(k) / steps;
      const double s = u * u * (3.0 - 2.0 * u);  // smooth start and stop
      X_OP_d.linear() = q0.slerp(s, q1).toRotationMatrix();
      X_OP_d.translation() = (1.0 - s) * X_OP_0.translation() + s * X_OP_1.translation();
      cycle(hand_cmd, Vector3d::Zero(), /*keep_target=*/true);
    }
  }

  [[nodiscard]] Isometry3d palm_W() const {
    return world.pose(world.body("avatar/" + prefix + "hand_frame"));
  }

  std::string prefix;
  World world;
  controllers::ArmModel model;
  controllers::ArmData data;
  std::unique_ptr<SimArm> arm;
  std::unique_ptr<SimFtSensor> ft;
  std::unique_ptr<SimHand> hand;
  controllers::ArmState state;
  controllers::WrenchSample wrench;
  HandState hand_state;
  Vector7d q_d;
  Vector7d tau_c{Vector7d::Zero()};
  std::string refusal;
  Isometry3d X_OP_d;
  Isometry3d X_WO;
};

/// A 0.2 kg aluminium bar (density 2700 kg/m^3: radius 12 mm, length 164 mm) across the palm.
ObjectDescription bar(const Isometry3d& X_WH) {
  ObjectDescription b;
  b.name = "bar";
  b.shape = ShapeKind::kCylinder;
  b.size = Vector3d(0.012, 0.164, 0.0);
  b.mass = 0.2;
  b.surface.friction = 0.5;
  b.X_WB = X_WH;
  b.X_WB.linear() =
      X_WH.linear() * Eigen::AngleAxisd(std::numbers::pi / 2, Vector3d::UnitX()).toRotationMatrix();
  b.X_WB.translation() = X_WH * Vector3d(0.072, 0.0, 0.018);
  return b;
}

/// Up and down strokes of 0.15 m: 0.1 s at 5 m/s^2 to 0.5 m/s, 0.2 s at 0.5 m/s, 0.1 s braking,
/// then the same back: one cycle every 0.8 s [m/s].
double strokeSpeed(double t) {
  const double u = std::fmod(t, 0.8);
  const double sign = u < 0.4 ? 1.0 : -1.0;
  const double w = std::fmod(u, 0.4);
  const double v = w < 0.1 ? 5.0 * w : w < 0.3 ? 0.5 : 5.0 * (0.4 - w);
  return sign * v;
}

/// The hand closes around the bar while a support force equal to its weight holds it (a
/// hand-over), then the support goes: what holds the bar from then on is the hand.
struct HeldBar {
  static constexpr double kBarMass = 0.2;  // [kg]
  static constexpr int kHandoverSteps = 1500;

  HeldBar() : rig({bar(test::avatarHandFrame("right_"))}), bar_id(rig.world.body("bar")) {
    // Opposition and the four fingers fully, thumb flexion 0.3: the thumb under the bar, the
    // fingers' cage around it.
    close.position_d = {0.3 * 0.9704, 0.9879,  1.334,   0.79849, 1.334,
                        0.79849,      0.98175, 0.98175, 0.0};
    for (int k = 0; k < kHandoverSteps; ++k) {
      rig.world.applyExternalForce(bar_id, Vector3d(0, 0, kBarMass * kG),
                                   rig.world.pose(bar_id).translation());
      rig.cycle(close);
    }
    for (int k = 0; k < 500; ++k) rig.cycle(close);  // settle on the hand alone
  }
  [[nodiscard]] double sensorForce() const {
    return Eigen::Map<const Vector3d>(rig.wrench.S_F.data()).norm();
  }
  GraspRig rig;
  BodyId bar_id;
  HandCommand close;
};

constexpr double kHandMass = 1.3;  // [kg] SVH stand-in beyond the sensor (fixtures/README.md)

TEST(SimGrasp, TheSensorReadsTheHandAloneThenTheHandPlusTheBar) {
  GraspRig empty({});
  for (int k = 0; k < 500; ++k) empty.cycle(HandCommand{});
  EXPECT_NEAR(Eigen::Map<const Vector3d>(empty.wrench.S_F.data()).norm(), kHandMass * kG,
              0.02 * kHandMass * kG);
  HeldBar h;
  const double expected = (kHandMass + HeldBar::kBarMass) * kG;  // 14.715 N
  EXPECT_NEAR(h.sensorForce(), expected, 0.02 * expected);
}

/// Runs 10 s of strokeSpeed() with `close` held; the largest drift of the object's centre in the
/// palm frame [m] and the palm's peak speed [m/s].
struct Strokes {
  double slip{0.0}, peak_speed{0.0};
};
Strokes runStrokes(GraspRig& rig, const HandCommand& close, BodyId object) {
  const BodyId palm = rig.world.body("avatar/" + rig.prefix + "hand_frame");
  auto object_H = [&] { return rig.palm_W().inverse() * rig.world.pose(object).translation(); };
  const Vector3d start_H = object_H();
  Strokes out;
  for (int k = 0; k < 10'000; ++k) {
    rig.cycle(close, Vector3d(0, 0, strokeSpeed(k * kStepS)));
    out.peak_speed = std::max(out.peak_speed, rig.world.velocity(palm).norm());
    out.slip = std::max(out.slip, (object_H() - start_H).norm());
  }
  return out;
}

TEST(SimGrasp, ABarMovedAtHalfAMetrePerSecondSlipsLessThanFiveMillimetresInTenSeconds) {
  HeldBar h;
  const Strokes r = runStrokes(h.rig, h.close, h.bar_id);
  ASSERT_EQ(h.rig.state.robot_mode, controllers::RobotMode::kMove) << h.rig.refusal;
  EXPECT_GE(r.peak_speed, 0.5);  // the strokes really ran at 0.5 m/s
  EXPECT_LT(r.slip, 0.005);
  RecordProperty("slip_mm", std::to_string(1e3 * r.slip));
  RecordProperty("peak_speed_m_per_s", std::to_string(r.peak_speed));
}

TEST(SimGrasp, TheChannelsPressingOnTheBarDrawCurrentWithinTheirLimits) {
  HeldBar h;
  // Free motion draws at most 0.08 A (friction, sim_hand_test); pressing channels more. Limits
  // from devices.md (thumb opposition 0.5 A, the fingers 0.3-0.35 A).
  constexpr std::array<double, 9> kLimit{0.5, 0.5, 0.3, 0.35, 0.3, 0.35, 0.3, 0.3, 0.5};
  int pressing = 0;
  for (std::size_t i = 0; i < 9; ++i) {
    EXPECT_LE(std::abs(h.rig.hand_state.current[i]), kLimit[i] + 1e-9) << "channel " << i;
    if (std::abs(h.rig.hand_state.current[i]) > 0.1) ++pressing;
  }
  EXPECT_GE(pressing, 2);
  EXPECT_GT(h.rig.hand_state.current[1], 0.1);  // thumb opposition holds the bar up
}

TEST(SimGrasp, OpeningTheHandDropsTheBar) {
  HeldBar h;
  const double z0 = h.rig.world.pose(h.bar_id).translation().z();
  HandCommand open;
  open.position_d = {};
  for (int k = 0; k < 1500; ++k) h.rig.cycle(open);
  // Free fall for most of 1.5 s would be metres; the torso or the arm may catch it, but it is
  // well below the hand.
  EXPECT_LT(h.rig.world.pose(h.bar_id).translation().z(), z0 - 0.05);
}

/// The printed part of the peg-in-hole task: a PLA square tube (26 mm outside, a 20 mm hole,
/// 180 mm long: 1240 kg/m^3 x (0.026^2 - 0.020^2) x 0.18 = 0.062 kg) along the palm's y, where
/// the SIH's hooked fingers close (67 mm ahead of the palm centre, 20 mm out of the palm).
ObjectDescription tube(const Isometry3d& X_WH) {  // X_WH: the palm over it
  ObjectDescription b;
  b.name = "tube";
  b.shape = ShapeKind::kBox;
  b.size = Vector3d(0.026, 0.026, 0.18);
  b.hole = Eigen::Vector2d(0.020, 0.020);
  b.mass = 0.062;
  b.surface.friction = 0.5;
  b.X_WB = X_WH;
  b.X_WB.linear() =
      X_WH.linear() * Eigen::AngleAxisd(std::numbers::pi / 2, Vector3d::UnitX()).toRotationMatrix();
  b.X_WB.translation() = X_WH * Vector3d(0.067, 0.0, 0.020);
  return b;
}

/// The left palm of the scenario, palm down over the tube (avatar at the world origin, as in
/// fixtures/worlds/bimanual.yaml: (0.555, 0.25, 0.854) m, 180 degrees about x).
Isometry3d leftPalmDown_W(double z) {
  Isometry3d X = Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(std::numbers::pi, Vector3d::UnitX()).toRotationMatrix();
  X.translation() = Vector3d(0.555, 0.25, z);
  return X;
}

/// The tube under that palm on two static stands under its ends, as in the scenario: the SIH's
/// hook needs the part held still while its fingers sweep round it (floating, held up only by
/// a force, the tube is swept out of the hook).
std::vector<ObjectDescription> tubeOnStands() {
  std::vector<ObjectDescription> out{tube(leftPalmDown_W(0.854))};
  const Vector3d c_W = out[0].X_WB.translation();
  for (double side : {-1.0, 1.0}) {
    ObjectDescription stand;
    stand.name = side < 0 ? "stand_a" : "stand_b";
    stand.shape = ShapeKind::kBox;
    stand.size = Vector3d(0.04, 0.03, 0.10);
    stand.X_WB.translation() = c_W + Vector3d(0, side * 0.08, -(0.013 + 0.05));
    out.push_back(stand);
  }
  return out;
}

/// The left arm starts in the scenario world's start posture (fixtures/worlds/bimanual.yaml
/// initial_q: palm down at (0.55, 0.25, 0.92) m), lowers the SIH over the tube, closes it, then
/// lifts the tube 8 cm clear of the stands.
struct HeldTube {
  static Vector7d startPosture() {
    Vector7d q;
    q << 0.4215, 0.6116, -1.4165, -2.4664, -2.4023, 2.3671, -0.9260;
    return q;
  }
  /// `thumb_opposition`, `thumb_flexion` [rad]; index, middle, ring + little close fully.
  HeldTube(double thumb_opposition, double thumb_flexion)
      : rig(tubeOnStands(), "left_", startPosture()), tube_id(rig.world.body("tube")) {
    const HandCommand open{};
    rig.moveTo(leftPalmDown_W(0.854), 2.0, open);
    close.position_d = {thumb_opposition, thumb_flexion, 1.5708, 1.5708, 1.5708};
    for (int k = 0; k < 1500; ++k) rig.cycle(close);
    rig.moveTo(leftPalmDown_W(0.934), 2.0, close);
    for (int k = 0; k < 500; ++k) rig.cycle(close);
  }
  [[nodiscard]] Vector3d tube_H() const {
    return rig.palm_W().inverse() * rig.world.pose(tube_id).translation();
  }
  GraspRig rig;
  BodyId tube_id;
  HandCommand close;
};

TEST(SimGrasp, TheSihHooksTheHoledTubeOffItsStandsWithTheThumbOpen) {
  // The scenario's grasp (peg-in-hole: the thumb open, so that it cannot meet the peg).
  HeldTube h(0.0, 0.0);
  // Lifted by the hand alone: 8 cm above the stands it still hangs in the hook, where it was put
  // to within the hook's play (closing, the fingers push it up to 2.5 cm toward the wrist).
  EXPECT_GT(h.rig.world.pose(h.tube_id).translation().z(), 0.834 + 0.07);
  EXPECT_LT((h.tube_H() - Vector3d(0.067, 0.0, 0.020)).norm(), 0.025);
  // The fingers press on it: within the SIH's 0.5 A, and above the glove brakes' 0.25 A
  // threshold on at least two of the three finger channels.
  int braking = 0;
  for (std::size_t i = 2; i < 5; ++i) {
    EXPECT_LE(std::abs(h.rig.hand_state.current[i]), 0.5 + 1e-9) << "channel " << i;
    if (h.rig.hand_state.current[i] > 0.25) ++braking;
  }
  EXPECT_GE(braking, 2);
}

TEST(SimGrasp,
     TheHoledTubeInTheOpposedThumbsGraspSlipsLessThanFiveMillimetresAtHalfAMetrePerSecond) {
  // The hook alone lets the tube go under the strokes' 5 m/s^2 (the fingers cannot hold it
  // against 1.5 g); the thumb opposed under it (opposition fully, flexion half) holds it.
  HeldTube h(1.5708, 0.8);
  const Strokes r = runStrokes(h.rig, h.close, h.tube_id);
  ASSERT_EQ(h.rig.state.robot_mode, controllers::RobotMode::kMove) << h.rig.refusal;
  EXPECT_GE(r.peak_speed, 0.5);
  EXPECT_LT(r.slip, 0.005);
  RecordProperty("slip_mm", std::to_string(1e3 * r.slip));
  std::printf("tube slip %.2f mm, peak palm speed %.2f m/s\n", 1e3 * r.slip, r.peak_speed);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_LE(std::abs(h.rig.hand_state.current[i]), 0.5 + 1e-9) << "channel " << i;
  }
}

}  // namespace
}  // namespace hil::sim
