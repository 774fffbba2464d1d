// SimArm's FCI semantics, each against numbers worked out independently of the code under test:
// positions from the fixture's geometry, forces from F = m a and the applied push, limits from
// libfranka's table, timing from the 1 ms cycle.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <numbers>
#include <vector>

#include "controllers/urdf_to_kdl.hpp"
#include "drivers/sim/sim_arm.hpp"

namespace hil::sim {
namespace {

using controllers::ArmCommand;
using controllers::ArmState;
using controllers::CollisionThresholds;
using drivers::StatusCode;

const std::string kPandaFtHand = std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/panda_ft_hand.urdf";

WorldDescription singleArm() {
  WorldDescription d;
  AssemblyDescription a;
  a.urdf_path = kPandaFtHand;
  d.assemblies.push_back(a);
  return d;
}

Vector7d toVector(const std::array<double, 7>& a) { return Eigen::Map<const Vector7d>(a.data()); }

/// A joint PD law with FCI's rate limit applied on the controller side (as libfranka's
/// limitRate would), so the test controller itself never trips the discontinuity check.
struct RateLimitedPd {
  Vector7d K{(Vector7d() << 600, 600, 600, 600, 250, 150, 50).finished()};  // [Nm/rad]
  Vector7d D{(Vector7d() << 50, 50, 50, 50, 30, 25, 15).finished()};        // [Nm s/rad]
  Vector7d last{Vector7d::Zero()};
  Vector7d operator()(const ArmState& s, const Vector7d& q_d, const Vector7d& dq_d) {
    const Vector7d tau =
        K.cwiseProduct(q_d - toVector(s.q)) + D.cwiseProduct(dq_d - toVector(s.dq));
    const Vector7d step = (tau - last).cwiseMax(-0.99).cwiseMin(0.99);  // < 1 Nm per 1 ms
    last += step;
    return last;
  }
};

class Bench {
 public:
  explicit Bench(SimArmConfig config = {}, const Vector7d& q0 = pandaReadyPose())
      : world_(singleArm()), arm_(world_, "sim/panda", std::move(config)), q_hold_(q0) {
    world_.setArmState(world_.arm("panda_link0"), q0);
    arm_.configure();
    arm_.activate();
    EXPECT_TRUE(arm_.read(world_.time(), state_).ok());
  }

  /// One cycle: the controller sees the newest state, its command is written, physics steps.
  /// Returns the write status; an empty controller writes nothing (a missed command).
  drivers::Status cycle(const std::function<Vector7d(const ArmState&)>& controller) {
    drivers::Status status = drivers::Status::Ok();
    if (controller) {
      ArmCommand cmd;
      const Vector7d tau = controller(state_);
      Eigen::Map<Vector7d>(cmd.tau_J.data()) = tau;
      status = arm_.write(world_.time(), cmd);
    }
    world_.step();
    EXPECT_TRUE(arm_.read(world_.time(), state_).ok());
    if (!status.ok()) last_refusal_ = status.reason;
    return status;
  }
  /// For failure messages: mode, the errors that ended the motion, the last refusal.
  std::string describe() const {
    std::string out = "mode " + std::string(toString(state_.robot_mode)) + ", errors:";
    for (std::size_t i = 0; i < controllers::kArmErrorCount; ++i) {
      const auto e = static_cast<ArmError>(i);
      if (state_.last_motion_errors.test(e)) out += " " + std::string(toString(e));
    }
    return out + ", last refusal: " + last_refusal_;
  }
  drivers::Status zeroTorqueCycle() {
    return cycle([](const ArmState&) { return Vector7d::Zero().eval(); });
  }
  /// A cycle of a joint PD law holding the start pose: a pushed arm then stays put, as an
  /// impedance-controlled arm in contact does, instead of spinning its light wrist up.
  drivers::Status holdCycle() {
    return cycle([this](const ArmState& s) { return hold_(s, q_hold_, Vector7d::Zero()); });
  }

  Vector3d handPosition() const { return world_.pose(world_.body("hand_frame")).translation(); }
  void pushHand(const Vector3d& f_W) {
    world_.applyExternalForce(world_.body("hand_base"), f_W, handPosition());
  }

  void refresh() { EXPECT_TRUE(arm_.read(world_.time(), state_).ok()); }
  World& world() { return world_; }
  SimArm& arm() { return arm_; }
  const ArmState& state() const { return state_; }

 private:
  World world_;
  SimArm arm_;
  ArmState state_;
  std::string last_refusal_;
  RateLimitedPd hold_;
  Vector7d q_hold_;
};

const Vector7d kConfigs[] = {
    pandaReadyPose(),
    (Vector7d() << 0.5, -0.3, 0.2, -2.0, 0.3, 1.8, -0.5).finished(),
    (Vector7d() << -1.0, 0.4, -0.5, -1.2, -0.8, 2.5, 1.0).finished(),
};

// --- gravity --------------------------------------------------------------------------------

TEST(SimArm, ZeroTorqueHoldsStillForTenSeconds) {
  for (const Vector7d& q0 : kConfigs) {
    Bench b({}, q0);
    const Vector3d p0 = b.handPosition();
    double worst = 0.0;
    for (int i = 0; i < 10'000; ++i) {
      ASSERT_TRUE(b.zeroTorqueCycle().ok());
      worst = std::max(worst, (b.handPosition() - p0).norm());
    }
    EXPECT_LT(worst, 1e-3) << "from q0 = " << q0.transpose();
    EXPECT_EQ(b.state().robot_mode, RobotMode::kMove);
    EXPECT_FALSE(b.state().current_errors.any());
  }
}

// --- setLoad --------------------------------------------------------------------------------

TEST(SimArm, SetLoadAddsThePointMassTorqueToGravityCompensation) {
  // A bare Panda (nothing beyond the flange): setLoad(m at c) must add, on each joint i, the
  // torque that holds a point mass m at c against gravity: tau_i = z_i . ((p_c - o_i) x m g_up),
  // with o_i, z_i joint i's origin and axis (link i's frame: the Panda's joints turn about
  // their link's z axis), all read off the world's own link poses.
  WorldDescription d;
  AssemblyDescription a;
  a.urdf_path = std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/panda.urdf";
  d.assemblies.push_back(a);
  for (const Vector7d& q0 : kConfigs) {
    World world(d);
    world.setArmState(world.arm("panda_link0"), q0);
    SimArm arm(world, "sim/panda", {});
    arm.configure();
    arm.activate();
    ArmCommand zero;
    ArmState s0, s1;
    for (int i = 0; i < 3; ++i) {
      ASSERT_TRUE(arm.write(world.time(), zero).ok());
      world.step();
    }
    ASSERT_TRUE(arm.read(world.time(), s0).ok());
    const double m = 2.5;                   // [kg]
    const Vector3d F_c(0.04, -0.03, 0.12);  // [m], in the flange frame
    arm.setLoad({m, {F_c.x(), F_c.y(), F_c.z()}, {}});
    Vector7d expected;
    const Isometry3d X_WF = world.pose(world.body("panda_link8"));
    const Vector3d p_c = X_WF * F_c;
    const Vector3d f_up = -m * world.gravity_W();
    for (int i = 0; i < kArmJoints; ++i) {
      const Isometry3d X_Wi = world.pose(world.body("panda_link" + std::to_string(i + 1)));
      expected[i] = X_Wi.linear().col(2).dot((p_c - X_Wi.translation()).cross(f_up));
    }
    ASSERT_TRUE(arm.write(world.time(), zero).ok());
    world.step();
    ASSERT_TRUE(arm.read(world.time(), s1).ok());
    // The arm was at rest: tau_J of the step is tau_g (+ the load), so the difference is the
    // load's torque alone (to what 1 ms of motion and the joint damping change).
    const Vector7d measured = toVector(s1.tau_J) - toVector(s0.tau_J);
    EXPECT_LT(std::abs(expected[0]), 1e-9) << "joint 1 is vertical: no torque from weight";
    for (int i = 0; i < kArmJoints; ++i) {
      EXPECT_NEAR(measured[i], expected[i], 1e-3) << "joint " << i + 1 << " at " << q0.transpose();
    }
    EXPECT_GT(expected.cwiseAbs().maxCoeff(), 1.0);  // the case is not a trivial zero
  }
}

TEST(SimArm, SetLoadReplacesTheMountedLoadAsFciDoes) {
  // The fixture mounts, beyond the flange, the sensor (0.347 kg, centre 0.025 m along F's z)
  // and the hand (1.0 kg, 0.05 + 0.06 m along z): by hand, 1.347 kg at
  // (0.347 * 0.025 + 1.0 * 0.11) / 1.347 = 0.0881032 m. The arm starts with that load set (a
  // zero command holds: ZeroTorqueHoldsStillForTenSeconds), and setLoad replaces it.
  {
    Bench b;  // no load at all: the 13 N of sensor and hand are uncompensated, the hand sinks
    const Vector3d p0 = b.handPosition();
    b.arm().setLoad({0.0, {0, 0, 0}, {}});
    for (int i = 0; i < 200; ++i) ASSERT_TRUE(b.zeroTorqueCycle().ok()) << b.describe();
    EXPECT_LT((b.handPosition() - p0).z(), -5e-3) << "uncompensated, the hand must sink";
  }
  {
    Bench b;  // the true load, given explicitly: it holds as well as the default
    const Vector3d p0 = b.handPosition();
    b.arm().setLoad({1.347, {0, 0, (0.347 * 0.025 + 1.0 * 0.11) / 1.347}, {}});
    double worst = 0.0;
    for (int i = 0; i < 2000; ++i) {
      ASSERT_TRUE(b.zeroTorqueCycle().ok()) << b.describe();
      worst = std::max(worst, (b.handPosition() - p0).norm());
    }
    EXPECT_LT(worst, 1e-3);
  }
  EXPECT_THROW(Bench().arm().setLoad({-1.0, {0, 0, 0}, {}}), std::invalid_argument);
}

TEST(SimArm, WithFrictionSimulatedAndCompensatedItStillHolds) {
  // The published friction model acts in the joints and FCI-style compensation adds it back to
  // tau_c: the two cancel, so a zero command still holds (and tau_J, being link-side, is tau_g).
  SimArmConfig cfg;
  cfg.joint_friction = true;
  Bench b(cfg);
  const Vector3d p0 = b.handPosition();
  for (int i = 0; i < 2000; ++i) ASSERT_TRUE(b.zeroTorqueCycle().ok()) << b.describe();
  EXPECT_LT((b.handPosition() - p0).norm(), 1e-3);
}

/// Joint 7 driven by a constant torque while a PD holds the others: its speed after `seconds`,
/// or the fastest it got before a refused write (a reflex) ended the run, and whether all went.
struct WristRun {
  double dq_7{0.0};  ///< [rad/s]
  bool all_written{true};
};
WristRun wristSpeedUnderTorque(const SimArmConfig& cfg, double tau_7, double seconds) {
  Bench b(cfg);
  RateLimitedPd hold;
  hold.K[6] = 0.0;
  hold.D[6] = 0.0;
  const Vector7d q0 = pandaReadyPose();
  WristRun run;
  for (int i = 0; i < static_cast<int>(seconds * 1000.0); ++i) {
    const bool ok = b.cycle([&](const ArmState& s) {
                       Vector7d tau = hold(s, q0, Vector7d::Zero());
                       tau[6] = std::min(tau_7, 0.5e-3 * (i + 1));  // ramped in: FCI's rate limit
                       return tau;
                     }).ok();
    if (!ok) {
      run.all_written = false;
      break;
    }
    run.dq_7 = b.state().dq[6];
  }
  return run;
}

TEST(SimArm, LinkFrictionIsGazEtAlsModelBehindTheTorqueSensor) {
  // Joint 7 (axis vertical in the ready pose: no gravity about it) under 0.15 Nm settles where
  // the published friction (Gaz et al. 2019, joint 7: phi = 0.56489, 10.336, 0.0035526) plus the
  // URDF's viscous damping (0.003 Nm s/rad) take all of it:
  //   0.15 = phi1 / (1 + e^(-phi2 (dq + phi3))) - phi1 / (1 + e^(-phi2 phi3)) + 0.003 dq,
  // solved here by bisection: dq = 0.1159 rad/s. Without the friction nothing but the damping
  // holds it back (0.15 / 0.003 = 50 rad/s): it is soon far faster.
  const double phi1 = 0.56489, phi2 = 10.336, phi3 = 0.0035526;
  const auto residual = [&](double dq) {
    return phi1 / (1.0 + std::exp(-phi2 * (dq + phi3))) - phi1 / (1.0 + std::exp(-phi2 * phi3)) +
           0.003 * dq - 0.15;
  };
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 60; ++i) (residual(0.5 * (lo + hi)) > 0.0 ? hi : lo) = 0.5 * (lo + hi);
  const double dq_expected = 0.5 * (lo + hi);
  EXPECT_NEAR(dq_expected, 0.1159, 1e-3);  // the hand calculation in the comment
  SimArmConfig with;
  with.link_friction = true;
  const WristRun with_friction = wristSpeedUnderTorque(with, 0.15, 1.5);
  EXPECT_TRUE(with_friction.all_written);
  EXPECT_NEAR(with_friction.dq_7, dq_expected, 0.05 * dq_expected);
  // Without: it spins up until FCI's velocity limit (2.61 rad/s) stops it, or runs far faster.
  const WristRun without = wristSpeedUnderTorque(SimArmConfig{}, 0.15, 1.0);
  EXPECT_GT(without.dq_7, 5.0 * dq_expected);
}

TEST(SimArm, LinkFrictionShowsInTheExternalTorqueNotInTauJ) {
  // Behind the sensor: moving at 0.116 rad/s, tau_J on joint 7 is what the motor gives (the
  // 0.15 Nm command plus gravity's ~0), and tau_ext_hat = tau_J - model holds the friction the
  // model does not know, ~0.15 Nm at the steady speed (the ddq term is ~0 there).
  SimArmConfig cfg;
  cfg.link_friction = true;
  cfg.tau_ext_cutoff_hz = 1000.0;
  Bench b(cfg);
  RateLimitedPd hold;
  hold.K[6] = hold.D[6] = 0.0;
  const Vector7d q0 = pandaReadyPose();
  for (int i = 0; i < 1500; ++i) {
    ASSERT_TRUE(b.cycle([&](const ArmState& s) {
                   Vector7d tau = hold(s, q0, Vector7d::Zero());
                   tau[6] = std::min(0.15, 0.5e-3 * (i + 1));
                   return tau;
                 }).ok());
  }
  EXPECT_NEAR(b.state().tau_J[6] - b.state().tau_J_d[6], 0.0, 0.01);
  EXPECT_NEAR(b.state().tau_ext_hat_filtered[6], 0.15, 0.02);
}

TEST(SimArm, WithoutGravityCompensationItFalls) {
  SimArmConfig cfg;
  cfg.gravity_compensation = false;
  Bench b(cfg);
  const Vector3d p0 = b.handPosition();
  for (int i = 0; i < 200; ++i) (void)b.zeroTorqueCycle();
  // 200 ms of (partial) free fall: a hand that held would not have moved 1 cm.
  EXPECT_LT(b.handPosition().z() - p0.z(), -0.01);
}

void runQuietTest(const SimArmConfig& cfg, double& worst_tau, double& worst_f);

TEST(SimArm, ExternalTorqueEstimateIsExactWithoutFilters) {
  // Filters off (libfranka's 1000 Hz convention): model and simulator share the URDF and the
  // integrator's ddq is exactly (dq_k+1 - dq_k) / dt, so only rounding is left.
  SimArmConfig cfg;
  cfg.ddq_cutoff_hz = 1000.0;
  cfg.tau_ext_cutoff_hz = 1000.0;
  double worst_tau = 0.0, worst_f = 0.0;
  runQuietTest(cfg, worst_tau, worst_f);
  EXPECT_LT(worst_tau, 1e-6);
  EXPECT_LT(worst_f, 1e-5);
}

void runQuietTest(const SimArmConfig& cfg, double& worst_tau, double& worst_f) {
  Bench b(cfg);
  RateLimitedPd pd;
  const Vector7d q0 = pandaReadyPose();
  for (int i = 0; i < 3000; ++i) {
    const double t = i * 1e-3;
    Vector7d q_d = q0, dq_d = Vector7d::Zero();
    q_d[0] += 0.3 * std::sin(2 * std::numbers::pi * 0.5 * t);
    dq_d[0] = 0.3 * 2 * std::numbers::pi * 0.5 * std::cos(2 * std::numbers::pi * 0.5 * t);
    ASSERT_TRUE(b.cycle([&](const ArmState& s) { return pd(s, q_d, dq_d); }).ok()) << b.describe();
    worst_tau = std::max(worst_tau, toVector(b.state().tau_ext_hat_filtered).cwiseAbs().maxCoeff());
    worst_f = std::max(worst_f,
                       Eigen::Map<const Vector6d>(b.state().O_F_ext_hat_K.data()).head<3>().norm());
  }
}

TEST(SimArm, ExternalTorqueEstimateIsQuietInFreeMotion) {
  double worst_tau = 0.0, worst_f = 0.0;
  runQuietTest({}, worst_tau, worst_f);
  // What is left is the ddq filter's lag (M (ddq - ddq_filtered)), far below any threshold.
  EXPECT_LT(worst_tau, 0.5);
  EXPECT_LT(worst_f, 1.5);
}

// --- tracking and the torque-rate limit -------------------------------------------------------

TEST(SimArm, JointPdTracksAStepAndASine) {
  Bench b;
  RateLimitedPd pd;
  const Vector7d q0 = pandaReadyPose();
  Vector7d q_step = q0;
  q_step[0] += 0.1;  // K e / D = 1.2 rad/s at most: inside dq_max = 2.175 rad/s
  q_step[3] -= 0.1;
  for (int i = 0; i < 2000; ++i) {
    ASSERT_TRUE(b.cycle([&](const ArmState& s) { return pd(s, q_step, Vector7d::Zero()); }).ok())
        << b.describe();
  }
  EXPECT_LT((toVector(b.state().q) - q_step).cwiseAbs().maxCoeff(), 2e-3);

  // Sine on joint 4: 0.15 rad at 0.5 Hz. With K = 600 on ~1 kg m^2 the loop's bandwidth is
  // ~4 Hz, so the error stays a few percent of the amplitude.
  const double w = 2 * std::numbers::pi * 0.5, A = 0.15;
  double worst = 0.0;
  for (int i = 0; i < 4000; ++i) {
    const double t = i * 1e-3;
    Vector7d q_d = q_step, dq_d = Vector7d::Zero();
    q_d[3] += A * std::sin(w * t);
    dq_d[3] = A * w * std::cos(w * t);
    ASSERT_TRUE(b.cycle([&](const ArmState& s) { return pd(s, q_d, dq_d); }).ok()) << b.describe();
    if (i > 1000) worst = std::max(worst, std::abs(b.state().q[3] - q_d[3]));
  }
  EXPECT_LT(worst, 0.1 * A);
}

TEST(SimArm, TorqueStepAbove1000NmPerSecondIsADiscontinuity) {
  Bench b;
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(b.zeroTorqueCycle().ok());
  // +2 Nm in one 1 ms cycle = 2000 Nm/s.
  const drivers::Status s = b.cycle([](const ArmState&) {
    Vector7d tau = Vector7d::Zero();
    tau[1] = 2.0;
    return tau;
  });
  EXPECT_EQ(s.code, StatusCode::kFault);
  EXPECT_EQ(b.state().robot_mode, RobotMode::kReflex);
  EXPECT_TRUE(b.state().last_motion_errors.test(ArmError::controller_torque_discontinuity));
  EXPECT_EQ(b.zeroTorqueCycle().code, StatusCode::kRefused);
}

TEST(SimArm, TorqueRampOf900NmPerSecondIsAccepted) {
  Bench b;
  // Up 0.9 Nm per cycle for 20 cycles (18 Nm), hold, and down again: 900 Nm/s.
  for (int i = 1; i <= 60; ++i) {
    const double tau1 = 0.9 * std::min({i, 20, std::max(0, 60 - i)});
    ASSERT_TRUE(b.cycle([&](const ArmState&) {
                   Vector7d tau = Vector7d::Zero();
                   tau[1] = tau1;
                   return tau;
                 }).ok())
        << "cycle " << i;
  }
  EXPECT_EQ(b.state().robot_mode, RobotMode::kMove);
  EXPECT_FALSE(b.state().last_motion_errors.any());
}

// --- collisions and recovery ------------------------------------------------------------------

CollisionThresholds cartesianOnly(double lower, double upper) {
  CollisionThresholds t;
  t.lower_torque.fill(1000.0);
  t.upper_torque.fill(1000.0);
  t.lower_force = {lower, lower, lower, 1000.0, 1000.0, 1000.0};
  t.upper_force = {upper, upper, upper, 1000.0, 1000.0, 1000.0};
  return t;
}

TEST(SimArm, EstimatesAPushWithLibfrankasSign) {
  Bench b;
  b.arm().setCollisionBehavior(cartesianOnly(100.0, 100.0));
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(b.holdCycle().ok());
  const Vector3d f_push(15.0, 0.0, 0.0);  // the environment pushes the hand along +x of O = W
  for (int i = 0; i < 50; ++i) {
    b.pushHand(f_push);
    ASSERT_TRUE(b.holdCycle().ok());
  }
  const Eigen::Map<const Vector6d> F(b.state().O_F_ext_hat_K.data());
  // libfranka: the force exerted *by the robot* is positive, so the estimate is -f_push.
  EXPECT_NEAR(F[0], -15.0, 0.75);
  EXPECT_NEAR(F[1], 0.0, 0.75);
  EXPECT_NEAR(F[2], 0.0, 0.75);
  // K_F_ext_hat_K is the same force in the hand frame.
  Eigen::Matrix4d O_T_EE = Eigen::Map<const Eigen::Matrix4d>(b.state().O_T_EE.data());
  const Vector3d f_K = O_T_EE.topLeftCorner<3, 3>().transpose() * F.head<3>();
  const Eigen::Map<const Vector6d> F_K(b.state().K_F_ext_hat_K.data());
  EXPECT_LT((F_K.head<3>() - f_K).norm(), 1e-9);
}

TEST(SimArm, PushBelowLowerThresholdDoesNothing) {
  Bench b;
  b.arm().setCollisionBehavior(cartesianOnly(10.0, 20.0));
  for (int i = 0; i < 300; ++i) {
    b.pushHand(Vector3d(5.0, 0, 0));
    ASSERT_TRUE(b.holdCycle().ok()) << b.describe();
    ASSERT_FALSE(b.state().cartesian_contact[0]) << "cycle " << i;
  }
  EXPECT_EQ(b.state().robot_mode, RobotMode::kMove);
}

TEST(SimArm, PushBetweenThresholdsOnlyFlagsContact) {
  Bench b;
  b.arm().setCollisionBehavior(cartesianOnly(10.0, 20.0));
  bool contact = false;
  for (int i = 0; i < 200; ++i) {
    b.pushHand(Vector3d(15.0, 0, 0));
    ASSERT_TRUE(b.holdCycle().ok()) << "cycle " << i << ": " << b.describe();
    contact = contact || b.state().cartesian_contact[0];
  }
  EXPECT_TRUE(contact);
  EXPECT_TRUE(b.state().cartesian_contact[0]);
  EXPECT_EQ(b.state().robot_mode, RobotMode::kMove);
  EXPECT_FALSE(b.state().cartesian_collision[0]);
}

TEST(SimArm, PushAboveUpperThresholdReflexesWithinTwoMsAndRecovers) {
  Bench b;
  b.arm().setCollisionBehavior(cartesianOnly(10.0, 20.0));
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(b.holdCycle().ok());
  int cycles = 0;
  while (b.state().robot_mode == RobotMode::kMove && cycles < 10) {
    b.pushHand(Vector3d(40.0, 0, 0));
    (void)b.holdCycle();
    ++cycles;
  }
  EXPECT_LE(cycles, 2) << "the push began " << cycles << " ms before the reflex";
  EXPECT_EQ(b.state().robot_mode, RobotMode::kReflex);
  EXPECT_TRUE(b.state().last_motion_errors.test(ArmError::cartesian_reflex));
  EXPECT_TRUE(b.state().cartesian_collision[0]);

  // Refused while in the reflex; the arm stops and holds.
  for (int i = 0; i < 300; ++i) ASSERT_EQ(b.holdCycle().code, StatusCode::kRefused);
  EXPECT_LT(toVector(b.state().dq).cwiseAbs().maxCoeff(), 1e-3);
  const Vector3d p_stopped = b.handPosition();

  ASSERT_TRUE(b.arm().requestAutomaticErrorRecovery().ok());
  b.refresh();
  EXPECT_EQ(b.state().robot_mode, RobotMode::kAutomaticErrorRecovery);
  int recovery_ms = 0;
  while (b.state().robot_mode == RobotMode::kAutomaticErrorRecovery && recovery_ms < 2000) {
    ASSERT_EQ(b.holdCycle().code, StatusCode::kRefused);
    ++recovery_ms;
  }
  EXPECT_EQ(b.state().robot_mode, RobotMode::kIdle);
  EXPECT_NEAR(recovery_ms, 300, 2);  // at rest already, so just the recovery duration
  EXPECT_FALSE(b.state().current_errors.any());
  EXPECT_FALSE(b.state().cartesian_collision[0]);
  EXPECT_LT((b.handPosition() - p_stopped).norm(), 1e-3);

  ASSERT_TRUE(b.holdCycle().ok());
  EXPECT_EQ(b.state().robot_mode, RobotMode::kMove);
  EXPECT_FALSE(b.state().last_motion_errors.any());  // a new motion began
}

TEST(SimArm, JointTorqueAboveUpperThresholdIsAJointReflex) {
  Bench b;
  CollisionThresholds t;  // libfranka's example values, 20 Nm and less
  t.lower_force.fill(1000.0);
  t.upper_force.fill(1000.0);
  b.arm().setCollisionBehavior(t);
  ASSERT_TRUE(b.holdCycle().ok());
  for (int i = 0; i < 50 && b.state().robot_mode == RobotMode::kMove; ++i) {
    b.pushHand(Vector3d(0, 120.0, 0));  // ~120 N at ~0.3-0.6 m from joint 1: > 20 Nm
    (void)b.holdCycle();
  }
  EXPECT_EQ(b.state().robot_mode, RobotMode::kReflex);
  EXPECT_TRUE(b.state().last_motion_errors.test(ArmError::joint_reflex));
  EXPECT_FALSE(b.state().last_motion_errors.test(ArmError::cartesian_reflex));
}

TEST(SimArm, UserStopBrakesAndRefuses) {
  Bench b;
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(b.zeroTorqueCycle().ok());
  b.arm().setUserStop(true);
  EXPECT_EQ(b.zeroTorqueCycle().code, StatusCode::kRefused);
  EXPECT_EQ(b.state().robot_mode, RobotMode::kUserStopped);
  b.arm().setUserStop(false);
  (void)b.cycle({});
  EXPECT_EQ(b.state().robot_mode, RobotMode::kIdle);
  EXPECT_TRUE(b.zeroTorqueCycle().ok());
  EXPECT_EQ(b.state().robot_mode, RobotMode::kMove);
}

TEST(SimArm, MissedCommandsReuseTheLastTorqueThenViolate) {
  Bench b;
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(b.zeroTorqueCycle().ok());
  EXPECT_DOUBLE_EQ(b.state().control_command_success_rate, 1.0);
  for (int i = 0; i < 19; ++i) (void)b.cycle({});
  EXPECT_EQ(b.state().robot_mode, RobotMode::kMove);  // 19 in a row: still running
  EXPECT_NEAR(b.state().control_command_success_rate, 0.81, 1e-12);
  ASSERT_TRUE(b.zeroTorqueCycle().ok());
  for (int i = 0; i < 20; ++i) (void)b.cycle({});
  EXPECT_EQ(b.state().robot_mode, RobotMode::kReflex);
  EXPECT_TRUE(b.state().last_motion_errors.test(ArmError::communication_constraints_violation));
}

// --- limits ----------------------------------------------------------------------------------

TEST(SimArm, JointHardStopsHoldAgainstFullTorque) {
  // Joint 4 starts 0.1 mrad below its upper stop -0.0698 and joint 7 as close to its lower
  // stop -2.8973 (a light joint given a run-up would hit dq_max first); full torque (87 Nm,
  // -12 Nm) is ramped in at 900 Nm/s and held for a second.
  Vector7d q0 = pandaReadyPose();
  q0[3] = -0.0699;
  q0[6] = -2.8972;
  SimArmConfig cfg;
  cfg.thresholds = cartesianOnly(1e4, 1e4);
  cfg.thresholds.lower_torque.fill(1e4);
  cfg.thresholds.upper_torque.fill(1e4);
  cfg.joint_position_limits = false;  // the stops behind FCI's limits (the next tests)
  Bench b(cfg, q0);
  RateLimitedPd pd;
  const ArmInfo& info = b.world().armInfo(b.arm().armId());
  double worst_over = 0.0;
  for (int i = 0; i < 1200; ++i) {
    ASSERT_TRUE(b.cycle([&](const ArmState& s) {
                   Vector7d tau = pd(s, q0, Vector7d::Zero());
                   tau[3] = std::min(0.9 * i, 87.0);
                   tau[6] = -std::min(0.9 * i, 12.0);
                   pd.last[3] = tau[3];
                   pd.last[6] = tau[6];
                   return tau;
                 }).ok())
        << "cycle " << i << ": " << b.describe();
    worst_over =
        std::max({worst_over, b.state().q[3] - info.q_max[3], info.q_min[6] - b.state().q[6]});
  }
  EXPECT_LT(worst_over, 2e-3);  // [rad]
  EXPECT_NEAR(b.state().q[3], info.q_max[3], 2e-3);
  EXPECT_NEAR(b.state().q[6], info.q_min[6], 2e-3);
}

// FCI's joint position limits, the published figures (libfranka.md 5): joint 4's upper limit
// -0.0698 rad, joint 1's lower one -2.8973 rad. A PD law holds the other joints; the joint under
// test is pushed toward its limit with a constant torque.
struct LimitRun {
  bool reflex{false};
  double q_before{-1e9};  ///< [rad] the joint's last position while the motion ran
  double q_at{-1e9};      ///< [rad] where the reflex caught it
};

LimitRun pushToLimit(Bench& b, const Vector7d& q0, int joint, double push) {
  RateLimitedPd pd;
  LimitRun r;
  for (int i = 0; i < 3000 && !r.reflex; ++i) {
    const drivers::Status st = b.cycle([&](const ArmState& s) {
      const double last = pd.last[joint];
      Vector7d tau = pd(s, q0, Vector7d::Zero());
      tau[joint] = std::clamp(push, last - 0.9, last + 0.9);  // ramped in below 1000 Nm/s
      pd.last[joint] = tau[joint];
      return tau;
    });
    EXPECT_TRUE(st.ok()) << b.describe();
    if (b.state().robot_mode == RobotMode::kMove) {
      r.q_before = b.state().q[static_cast<std::size_t>(joint)];
    } else {
      r.reflex = true;
      r.q_at = b.state().q[static_cast<std::size_t>(joint)];
    }
  }
  return r;
}

TEST(SimArm, JointPositionLimitViolationAtFcisUpperLimit) {
  Vector7d q0 = pandaReadyPose();
  q0[3] = -0.0798;  // 10 mrad below joint 4's upper limit
  Bench b(SimArmConfig{}, q0);
  const LimitRun r = pushToLimit(b, q0, 3, 8.0);  // +8 Nm: toward the upper limit
  ASSERT_TRUE(r.reflex) << b.describe();
  EXPECT_EQ(b.state().robot_mode, RobotMode::kReflex);
  EXPECT_TRUE(b.state().last_motion_errors.test(ArmError::joint_position_limits_violation));
  EXPECT_LT(r.q_before, -0.0698);                           // the motion ran up to the limit ...
  EXPECT_GT(r.q_before, -0.0698 - 2e-3);                    // ... right up to it
  EXPECT_NEAR(r.q_at, -0.0698, 1e-3);                       // and ended there
  for (int i = 0; i < 500; ++i) (void)b.zeroTorqueCycle();  // refused: the brakes hold
  EXPECT_LT(toVector(b.state().dq).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT(b.state().q[3], -0.0698 + 1e-3);
}

TEST(SimArm, JointPositionLimitViolationAtFcisLowerLimit) {
  Vector7d q0 = pandaReadyPose();
  q0[0] = -2.8873;  // 10 mrad above joint 1's lower limit
  Bench b(SimArmConfig{}, q0);
  const LimitRun r = pushToLimit(b, q0, 0, -10.0);  // -10 Nm about the base's vertical axis
  ASSERT_TRUE(r.reflex) << b.describe();
  EXPECT_TRUE(b.state().last_motion_errors.test(ArmError::joint_position_limits_violation));
  EXPECT_GT(r.q_before, -2.8973);
  EXPECT_LT(r.q_before, -2.8973 + 2e-3);
  EXPECT_NEAR(r.q_at, -2.8973, 1e-3);
}

TEST(SimArm, NoPositionLimitViolationJustInsideTheLimit) {
  // 2 mrad inside joint 4's upper limit, held there for a second: the motion goes on.
  Vector7d q0 = pandaReadyPose();
  q0[3] = -0.0718;
  Bench b(SimArmConfig{}, q0);
  RateLimitedPd pd;
  for (int i = 0; i < 1000; ++i) {
    ASSERT_TRUE(b.cycle([&](const ArmState& s) { return pd(s, q0, Vector7d::Zero()); }).ok())
        << "cycle " << i << ": " << b.describe();
  }
  EXPECT_EQ(b.state().robot_mode, RobotMode::kMove);
  EXPECT_NEAR(b.state().q[3], -0.0718, 5e-4);
}

TEST(SimArm, FciLimitsAreThePublishedOnes) {
  // libfranka.md 5 ("Limits for Panda"), typed in again here rather than taken from the code.
  const std::array<double, 7> q_min{-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973};
  const std::array<double, 7> q_max{2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973};
  EXPECT_EQ(kFciQMin, q_min);
  EXPECT_EQ(kFciQMax, q_max);
}

TEST(SimArm, VelocityNeverExceedsItsLimitByMoreThanFivePercent) {
  SimArmConfig cfg;
  cfg.thresholds = cartesianOnly(1e4, 1e4);
  cfg.thresholds.lower_torque.fill(1e4);
  cfg.thresholds.upper_torque.fill(1e4);
  Bench b(cfg);
  const ArmInfo& info = b.world().armInfo(b.arm().armId());
  ASSERT_TRUE(b.zeroTorqueCycle().ok());
  double worst_ratio = 0.0;
  for (int i = 0; i < 2000 && b.state().robot_mode == RobotMode::kMove; ++i) {
    (void)b.cycle([&](const ArmState&) {
      Vector7d tau = Vector7d::Zero();
      tau[0] = std::min(0.9 * i, 87.0);  // joint 1 spun up as hard as FCI allows
      tau[6] = std::min(0.9 * i, 12.0);  // joint 7: light, so it gets there within ms
      return tau;
    });
    worst_ratio = std::max(worst_ratio,
                           toVector(b.state().dq).cwiseAbs().cwiseQuotient(info.dq_max).maxCoeff());
  }
  EXPECT_EQ(b.state().robot_mode, RobotMode::kReflex);
  EXPECT_TRUE(b.state().last_motion_errors.test(ArmError::joint_velocity_violation));
  for (int i = 0; i < 500; ++i) {
    (void)b.zeroTorqueCycle();
    worst_ratio = std::max(worst_ratio,
                           toVector(b.state().dq).cwiseAbs().cwiseQuotient(info.dq_max).maxCoeff());
  }
  EXPECT_LE(worst_ratio, 1.05);
  EXPECT_LT(toVector(b.state().dq).cwiseAbs().maxCoeff(), 1e-3);  // the brakes stopped it
}

TEST(SimArm, TorqueIsSaturatedAtTauMax) {
  Bench b;
  RateLimitedPd pd;
  const Vector7d q0 = pandaReadyPose();
  double worst = 0.0;
  for (int i = 1; i <= 40 && (i == 1 || b.state().robot_mode == RobotMode::kMove); ++i) {
    (void)b.cycle([&](const ArmState& s) {
      Vector7d tau = pd(s, q0, Vector7d::Zero());
      tau[5] = 0.9 * i;  // up to 36 Nm asked of a 12 Nm joint (gravity adds ~3 Nm)
      return tau;
    });
    if (b.state().robot_mode == RobotMode::kMove) {
      worst = std::max(worst, std::abs(b.state().tau_J[5]));
    }
  }
  // The motor saturates at 12 Nm; the link side sees that minus the URDF's viscous damping
  // (0.003 Nm s/rad times a few rad/s at most).
  EXPECT_LE(worst, 12.0 + 1e-9);
  EXPECT_GT(worst, 12.0 - 0.01);
}

// --- determinism -----------------------------------------------------------------------------

TEST(SimArm, TwoRunsOfTheSameMotionAreBitIdentical) {
  auto run = [] {
    Bench b;
    RateLimitedPd pd;
    const Vector7d q0 = pandaReadyPose();
    std::vector<double> trace;
    trace.reserve(10'000 * 7);
    for (int i = 0; i < 10'000; ++i) {
      const double t = i * 1e-3;
      Vector7d q_d = q0, dq_d = Vector7d::Zero();
      for (int j = 0; j < 7; ++j) {
        q_d[j] += 0.2 * std::sin(2 * std::numbers::pi * (0.2 + 0.05 * j) * t);
        dq_d[j] = 0.2 * 2 * std::numbers::pi * (0.2 + 0.05 * j) *
                  std::cos(2 * std::numbers::pi * (0.2 + 0.05 * j) * t);
      }
      (void)b.cycle([&](const ArmState& s) { return pd(s, q_d, dq_d); });
      trace.insert(trace.end(), b.state().q.begin(), b.state().q.end());
    }
    return trace;
  };
  const std::vector<double> a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
}

TEST(SimArm, TakesItsDeviceModelFromOutsideAndRefusesAnother) {
  // A bench that parses each URDF once builds the device model with SimArm::deviceModel and
  // hands it in; the arm then evaluates that very model, whose numbers are the ones it would
  // have built itself.
  World world(singleArm());
  const ArmId id = world.arm("panda_link0");
  const urdf::ModelInterfaceSharedPtr urdf = controllers::parseUrdfFile(kPandaFtHand);
  SimArmConfig config;
  config.model =
      std::make_shared<const controllers::ArmModel>(SimArm::deviceModel(world, id, *urdf));
  SimArm handed(world, "sim/handed", config);
  handed.configure();
  EXPECT_EQ(handed.model().get(), config.model.get());
  SimArm own(world, "sim/own", SimArmConfig{});
  own.configure();
  controllers::ArmData handed_data = handed.model()->makeData();
  controllers::ArmData own_data = own.model()->makeData();
  const Vector7d q = kConfigs[1];
  Vector7d tau_handed, tau_own;
  handed.model()->inverseDynamics(handed_data, q, -q, 2 * q, tau_handed);
  own.model()->inverseDynamics(own_data, q, -q, 2 * q, tau_own);
  EXPECT_EQ(tau_handed, tau_own);
  // The controllers' model of the same arm (its chain ends at the hand frame) is not the
  // device's: refused at configure, not used with the wrong dynamics.
  SimArmConfig wrong;
  wrong.model = std::make_shared<const controllers::ArmModel>(
      controllers::ArmModel::fromUrdf(*urdf, kPandaFtHand, "panda_link0", "hand_frame"));
  SimArm other(world, "sim/other", wrong);
  EXPECT_THROW(other.configure(), drivers::ConfigurationError);
}

}  // namespace
}  // namespace hil::sim

namespace hil::sim {
namespace {

TEST(SimArm, MountedArmsOfTheBimanualWorldHoldStill) {
  // The avatar's arms hang sideways from the torso and the operator's from their frame: the
  // model's gravity in O comes from the mount, so a wrong mount rotation would show here.
  World world(loadWorldFile(std::string(HIL_SOURCE_DIR) + "/fixtures/worlds/bimanual.yaml"));
  std::vector<std::unique_ptr<SimArm>> arms;
  std::vector<BodyId> hands;
  for (const std::string side :
       {"avatar/right_", "avatar/left_", "operator/right_", "operator/left_"}) {
    SimArmConfig cfg;
    cfg.base_link = side + "panda_link0";
    arms.push_back(std::make_unique<SimArm>(world, side, cfg));
    arms.back()->configure();
    arms.back()->activate();
    hands.push_back(world.body(side + "hand_frame"));
  }
  std::vector<Vector3d> p0;
  for (const BodyId h : hands) p0.push_back(world.pose(h).translation());
  ArmCommand zero;
  ArmState s;
  for (int i = 0; i < 3000; ++i) {
    for (auto& a : arms) ASSERT_TRUE(a->write(world.time(), zero).ok()) << a->name();
    world.step();
  }
  for (std::size_t k = 0; k < arms.size(); ++k) {
    ASSERT_TRUE(arms[k]->read(world.time(), s).ok());
    EXPECT_EQ(s.robot_mode, RobotMode::kMove) << arms[k]->name();
    EXPECT_LT((world.pose(hands[k]).translation() - p0[k]).norm(), 1e-3) << arms[k]->name();
  }
}

}  // namespace
}  // namespace hil::sim

namespace hil::sim {
namespace {

TEST(SimArm, ShutdownLeavesTheArmOnItsBrakes) {
  WorldDescription d;
  AssemblyDescription a;
  a.urdf_path = kPandaFtHand;
  d.assemblies.push_back(a);
  World world(d);
  const BodyId hand = world.body("hand_frame");
  {
    SimArm arm(world, "sim/panda", {});
    arm.configure();
    arm.activate();
    ArmCommand zero;
    for (int i = 0; i < 10; ++i) {
      ASSERT_TRUE(arm.write(world.time(), zero).ok());
      world.step();
    }
    arm.shutdown();  // mid-motion: brakes released until now
  }
  const Vector3d p0 = world.pose(hand).translation();
  for (int i = 0; i < 500; ++i) world.step();
  EXPECT_LT((world.pose(hand).translation() - p0).norm(), 1e-4);
}

}  // namespace
}  // namespace hil::sim
