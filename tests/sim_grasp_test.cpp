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

/// The avatar's right arm with its SVH and HEX-E, a joint PD about a desired trajectory that
/// differential IK makes from a Cartesian palm path (SimArm adds gravity compensation, as FCI).
struct GraspRig {
  static constexpr const char* kBase = "avatar/right_panda_link0";

  explicit GraspRig(std::vector<ObjectDescription> objects)
      : world(test::avatarOnlyWorld(std::move(objects))),
        model(controllers::ArmModel::fromFile(std::string(HIL_SOURCE_DIR) +
                                                  "/fixtures/urdf/avatar.urdf",
                                              "right_panda_link0", "right_hand_frame")) {
    SimArmConfig ac;
    ac.base_link = kBase;
    // The fast back-and-forth is on purpose: reflex thresholds out of the way.
    ac.thresholds.upper_torque = ac.thresholds.lower_torque = {87, 87, 87, 87, 12, 12, 12};
    ac.thresholds.upper_force = ac.thresholds.lower_force = {100, 100, 100, 30, 30, 30};
    arm = std::make_unique<SimArm>(world, "arm", ac);
    SimFtSensorConfig fc;
    fc.arm_base_link = kBase;
    fc.force_noise_std = 0.0;
    fc.torque_noise_std = 0.0;
    ft = std::make_unique<SimFtSensor>(world, "ft", fc);
    SimHandConfig hc;
    hc.kind = Kind::kSvh;
    hc.arm_base_link = kBase;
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
    X_OP_d = model.pose(q_d, model.tipFrame());
    X_WO = world.armInfo(world.arm(kBase)).X_WO;
    (void)hand->read(world.time(), hand_state);
  }
  ~GraspRig() {
    hand.reset();
    ft.reset();
    arm.reset();
  }

  /// One 1 ms cycle; `v_W` [m/s] moves the palm's desired pose.
  void cycle(const HandCommand& hand_cmd, const Vector3d& v_W = Vector3d::Zero()) {
    X_OP_d.translation() += X_WO.linear().transpose() * v_W * kStepS;
    const Vector7d q_prev = q_d;
    for (int k = 0; k < 3; ++k) q_d += model.ikStep(q_d, X_OP_d, model.tipFrame(), 0.01);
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

  [[nodiscard]] Isometry3d palm_W() const {
    return world.pose(world.body("avatar/right_hand_frame"));
  }

  World world;
  controllers::ArmModel model;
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
    close.position_d = {0.3 * 0.9704, 0.9879, 1.334, 0.79849, 1.334, 0.79849, 0.98175, 0.98175, 0.0};
    for (int k = 0; k < kHandoverSteps; ++k) {
      rig.world.applyExternalForce(bar_id, Vector3d(0, 0, kBarMass * kG),
                                   rig.world.pose(bar_id).translation());
      rig.cycle(close);
    }
    for (int k = 0; k < 500; ++k) rig.cycle(close);  // settle on the hand alone
  }
  [[nodiscard]] Vector3d bar_H() const {
    return rig.palm_W().inverse() * rig.world.pose(bar_id).translation();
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

TEST(SimGrasp, ABarMovedAtHalfAMetrePerSecondSlipsLessThanFiveMillimetresInTenSeconds) {
  HeldBar h;
  const Vector3d start_H = h.bar_H();
  const BodyId palm = h.rig.world.body("avatar/right_hand_frame");
  double peak_speed = 0.0, slip = 0.0;
  for (int k = 0; k < 10'000; ++k) {
    h.rig.cycle(h.close, Vector3d(0, 0, strokeSpeed(k * kStepS)));
    peak_speed = std::max(peak_speed, h.rig.world.velocity(palm).norm());
    slip = std::max(slip, (h.bar_H() - start_H).norm());
  }
  ASSERT_EQ(h.rig.state.robot_mode, controllers::RobotMode::kMove) << h.rig.refusal;
  EXPECT_GE(peak_speed, 0.5);  // the strokes really ran at 0.5 m/s
  EXPECT_LT(slip, 0.005);
  RecordProperty("slip_mm", std::to_string(1e3 * slip));
  RecordProperty("peak_speed_m_per_s", std::to_string(peak_speed));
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

}  // namespace
}  // namespace hil::sim
