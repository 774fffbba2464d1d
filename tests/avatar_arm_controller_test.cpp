// The avatar arm controller as a pure function of state and command (Drake's habit: no
// simulator), against the impedance law evaluated with an independent Jacobian.
#include "controllers/avatar_arm_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "controllers/pose_math.hpp"
#include "tests/support/arm_models.hpp"
#include "tests/support/finite_difference.hpp"

namespace hil::controllers {
namespace {

constexpr TimeNs kMs = 1'000'000;

std::shared_ptr<const ArmModel> model() { return test::pandaFtHandModel(); }

Vector7d readyPose() {
  Vector7d q;
  q << 0.1, -0.6, 0.05, -2.2, 0.02, 1.7, 0.8;
  return q;
}

ArmState stateAt(const Vector7d& q, TimeNs t, RobotMode mode = RobotMode::kMove) {
  ArmState s;
  s.q = toArray(q);
  s.time = t;
  s.robot_mode = mode;
  return s;
}

class AvatarArm : public ::testing::Test {
 protected:
  AvatarArmController controller{model(), "hand_frame"};
  const ArmModel& reference = *model();     // the controller's model, with data of our own:
  ArmData ref_data = reference.makeData();  // poses for the expectations
  Vector7d q = readyPose();
  FrameId hand = reference.frame("hand_frame");
  TimeNs t = 0;

  const AvatarArmOutput& run(const AvatarArmCommandInput& in, RobotMode mode = RobotMode::kMove) {
    const AvatarArmOutput& out = controller.step(stateAt(q, t, mode), in);
    t += kMs;
    return out;
  }
  AvatarArmCommandInput commandTo(const Isometry3d& X) const {
    AvatarArmCommandInput in;
    in.received = true;
    in.age = 0.002;
    in.X_OH_goal = X;
    return in;
  }
};

TEST_F(AvatarArm, StartsHoldingWhereTheArmIs) {
  const AvatarArmOutput& out = run({});
  EXPECT_EQ(out.mode, AvatarArmMode::kHold);
  EXPECT_TRUE(out.X_OH_d.isApprox(reference.pose(ref_data, q, hand), 1e-12));
  EXPECT_NEAR(out.terms.tau_init.norm(), 0.0, 1e-9);  // at the equilibrium and at rest: no spring
  EXPECT_NEAR(out.terms.tau_cmd.norm(), 0.0, 1e-12);
}

TEST_F(AvatarArm, FadesLinearlyOverThreeSecondsThenFollows) {
  run({});
  const Isometry3d X_start = reference.pose(ref_data, q, hand);
  Isometry3d X_goal = X_start;
  X_goal.translation() += Vector3d(0.10, -0.04, 0.02);
  const AvatarArmCommandInput in = commandTo(X_goal);
  for (int k = 0; k < 1500; ++k) run(in);  // 1.5 s into the fade
  const AvatarArmOutput& mid = run(in);
  EXPECT_EQ(mid.mode, AvatarArmMode::kInit);
  // 1.500 s after the command arrived: s = 0.5, the equilibrium is halfway.
  EXPECT_NEAR(mid.init_progress, 0.5, 1e-9);
  EXPECT_NEAR(
      (mid.X_OH_d.translation() - (X_start.translation() + Vector3d(0.05, -0.02, 0.01))).norm(),
      0.0, 1e-9);
  EXPECT_NEAR(mid.terms.tau_cmd.norm(), 0.0, 1e-12);  // during the fade the spring is tau_init
  EXPECT_GT(mid.terms.tau_init.norm(), 1.0);
  for (int k = 0; k < 1500; ++k) run(in);
  const AvatarArmOutput& done = run(in);
  EXPECT_EQ(done.mode, AvatarArmMode::kTeleop);
  EXPECT_TRUE(done.X_OH_d.isApprox(X_goal, 1e-12));
  EXPECT_NEAR(done.terms.tau_init.norm(), 0.0, 1e-12);
}

TEST_F(AvatarArm, SpringTorqueIsJacobianTransposeOfStiffnessTimesError) {
  AvatarArmConfig cfg;
  cfg.init_duration = 0.0;  // straight to teleop
  cfg.nullspace_stiffness = 0.0;
  cfg.nullspace_damping = 0.0;
  AvatarArmController c(model(), "hand_frame", cfg);
  const Isometry3d X = reference.pose(ref_data, q, hand);
  Isometry3d X_goal = X;
  X_goal.translation() += Vector3d(0.01, 0.0, -0.005);  // 1 cm forward, 5 mm down
  X_goal.linear() = X.linear() * Eigen::AngleAxisd(0.02, Vector3d::UnitZ()).toRotationMatrix();
  AvatarArmCommandInput in = commandTo(X_goal);
  c.step(stateAt(q, 0), in);
  const AvatarArmOutput& out = c.step(stateAt(q, kMs), in);
  ASSERT_EQ(out.mode, AvatarArmMode::kTeleop);
  // -S Delta p by hand: 800 N/m * (0.01, 0, -0.005) = (8, 0, -4) N; rotation error of
  // R R_goal^T is -0.02 rad about the hand z expressed in O, so the moment is +40 * 0.02 = 0.8 Nm
  // about that axis.
  const Vector3d z_O = X.linear().col(2);
  Vector6d F;
  F << 8.0, 0.0, -4.0, 0.8 * z_O;
  const Jacobian J = test::numericZeroJacobian(reference, ref_data, q, hand);
  Vector7d coriolis;
  reference.coriolis(ref_data, q, Vector7d::Zero(), coriolis);
  EXPECT_NEAR((out.terms.tau_cmd - J.transpose() * F).norm(), 0.0, 1e-5);
  EXPECT_NEAR((toVector(out.command.tau_J) - J.transpose() * F).norm(), 0.0, 1e-5);
}

TEST_F(AvatarArm, NullspacePullDoesNotPushTheHand) {
  q[2] = 0.6;  // away from q_nullspace, so tau_0 is large
  const AvatarArmOutput& out = run({});
  const Jacobian J = test::numericZeroJacobian(reference, ref_data, q, hand);
  const Vector7d tau_0 =
      controller.config().nullspace_stiffness * (controller.config().q_nullspace - q);
  EXPECT_GT(tau_0.norm(), 1.0);
  // The hand wrench this torque would exert (least squares) is near zero relative to tau_0's.
  const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> JT(J.transpose());
  const Vector6d F_na = JT.solve(out.terms.tau_na);
  const Vector6d F_0 = JT.solve(tau_0);
  EXPECT_LT(F_na.norm(), 0.01 * F_0.norm());
}

// projectToNullspace's written-out Cholesky against the formula solved by Eigen's pivoted LDLT,
// for well-conditioned and nearly singular Jacobians (two rows 1e-6 apart) and for lambda = 0.
TEST(PoseMath, NullspaceProjectorMatchesTheDampedPseudoInverse) {
  unsigned state = 12345u;
  auto uniform = [&state] {
    state = state * 1664525u + 1013904223u;
    return static_cast<double>(state >> 8) / static_cast<double>(1u << 24) - 0.5;
  };
  for (int trial = 0; trial < 200; ++trial) {
    Jacobian J;
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < 7; ++c) J(r, c) = uniform();
    }
    if (trial % 2 == 1) J.row(5) = J.row(4) * (1.0 + 1e-6);
    Vector7d tau_0;
    for (int c = 0; c < 7; ++c) tau_0[c] = 20.0 * uniform();
    for (const double lambda : {0.01, 0.1}) {
      const Matrix6d A = J * J.transpose() + lambda * lambda * Matrix6d::Identity();
      const Vector7d expected = tau_0 - J.transpose() * A.ldlt().solve(J * tau_0);
      EXPECT_LT((projectToNullspace(J, tau_0, lambda) - expected).norm(), 1e-9 * tau_0.norm())
          << "trial " << trial << ", lambda " << lambda;
    }
    if (trial % 2 == 0) {  // lambda = 0 (full rank): the exact projector, J tau = 0
      EXPECT_LT((J * projectToNullspace(J, tau_0, 0.0)).norm(), 1e-9 * tau_0.norm());
    }
  }
}

// Staleness is judged on arrival: 20 ms (20 periods of the 1 kHz link) without a new command
// is an outage; a command arriving every cycle is not stale however late it is, up to the
// 0.5 s age bound.
TEST_F(AvatarArm, StaleAfterTwentyMissedLinkPeriodsNotForLatency) {
  run({});
  AvatarArmCommandInput in = commandTo(reference.pose(ref_data, q, hand));
  for (int k = 0; k < 3100; ++k) run(in);
  ASSERT_EQ(controller.mode(), AvatarArmMode::kTeleop);
  // 300 ms of latency, every message 1 ms after the previous one: still teleoperating (the
  // old 0.1 s age rule held the arm forever at this latency).
  in.age = 0.300;
  for (int k = 0; k < 1000; ++k) ASSERT_EQ(run(in).mode, AvatarArmMode::kTeleop) << k;
  in.age = 0.500;
  EXPECT_EQ(run(in).mode, AvatarArmMode::kTeleop);  // the age bound, inclusive
  in.age = 0.501;
  EXPECT_EQ(run(in).mode, AvatarArmMode::kHold);
  in.age = 0.002;
  EXPECT_EQ(run(in).mode, AvatarArmMode::kInit);
  for (int k = 0; k < 3100; ++k) run(in);
  ASSERT_EQ(controller.mode(), AvatarArmMode::kTeleop);
  // A gap: 20 ms since the last arrival is still fresh, 21 ms is not.
  in.since_arrival = 0.020;
  EXPECT_EQ(run(in).mode, AvatarArmMode::kTeleop);
  in.since_arrival = 0.021;
  const AvatarArmOutput& hold = run(in);
  EXPECT_EQ(hold.mode, AvatarArmMode::kHold);
  const Transition* last = controller.transitions().at(controller.transitions().total() - 1);
  ASSERT_NE(last, nullptr);
  EXPECT_STREQ(last->reason, "command stale");
  in.since_arrival = 0.0;
  EXPECT_EQ(run(in).mode, AvatarArmMode::kInit);
}

TEST(AvatarArmFresh, ReceivedArrivedWithinTheTimeoutAndNotTooOld) {
  const AvatarArmConfig cfg;  // 0.02 s, 0.5 s
  AvatarArmCommandInput in;
  EXPECT_FALSE(commandFresh(cfg, in));  // nothing received yet
  in.received = true;
  EXPECT_TRUE(commandFresh(cfg, in));
  in.since_arrival = 0.0201;
  EXPECT_FALSE(commandFresh(cfg, in));
  in.since_arrival = 0.0;
  in.age = 0.5001;
  EXPECT_FALSE(commandFresh(cfg, in));
  in.age = std::nan("");
  EXPECT_FALSE(commandFresh(cfg, in));
  in.age = 0.0;
  in.since_arrival = std::nan("");
  EXPECT_FALSE(commandFresh(cfg, in));
}

// The hold on a stale command is where the arm was when the last command arrived, not where it
// is when the gap is noticed 21 ms later.
TEST_F(AvatarArm, StaleCommandHoldsWhereTheArmWasAtTheLastArrival) {
  run({});
  AvatarArmCommandInput in = commandTo(reference.pose(ref_data, q, hand));
  for (int k = 0; k < 3100; ++k) run(in);
  ASSERT_EQ(controller.mode(), AvatarArmMode::kTeleop);
  q[0] += 0.01;  // the cycle of the last arrival: the arm is here
  run(in);
  const Isometry3d X_cut = reference.pose(ref_data, q, hand);
  for (int k = 1; k <= 20; ++k) {  // nothing new arrives; the arm moves on, 1 mrad per ms
    q[0] += 0.001;
    in.since_arrival = 0.001 * k;
    ASSERT_EQ(run(in).mode, AvatarArmMode::kTeleop) << k;
  }
  q[0] += 0.001;
  in.since_arrival = 0.021;
  const AvatarArmOutput& hold = run(in);
  ASSERT_EQ(hold.mode, AvatarArmMode::kHold);
  const Isometry3d X_now = reference.pose(ref_data, q, hand);
  // Joint 1 (the base z axis) turned 21 mrad since the cut: the hand moved along a chord of
  // 2 r sin(10.5 mrad) = 0.021 r, over 6 mm for the hand more than 0.3 m off that axis.
  const double r = X_cut.translation().head<2>().norm();
  ASSERT_GT(r, 0.3);
  EXPECT_NEAR((X_now.translation() - X_cut.translation()).norm(), 2.0 * r * std::sin(0.0105), 1e-9);
  EXPECT_TRUE(hold.X_OH_d.isApprox(X_cut, 1e-12));
  for (int k = 0; k < 100; ++k) EXPECT_TRUE(run(in).X_OH_d.isApprox(X_cut, 1e-12));
  // A command again: the fade starts from the held pose (s = 0 in the first cycle).
  in.since_arrival = 0.0;
  const AvatarArmOutput& init = run(in);
  ASSERT_EQ(init.mode, AvatarArmMode::kInit);
  EXPECT_TRUE(init.X_OH_d.isApprox(X_cut, 1e-12));
}

TEST_F(AvatarArm, ReflexIsReportedRecoveryRequestedOnceThenFadeIn) {
  run({});
  AvatarArmCommandInput in = commandTo(reference.pose(ref_data, q, hand));
  for (int k = 0; k < 3100; ++k) run(in);
  ASSERT_EQ(controller.mode(), AvatarArmMode::kTeleop);
  const AvatarArmOutput& stop = run(in, RobotMode::kReflex);
  EXPECT_EQ(stop.mode, AvatarArmMode::kStopped);
  EXPECT_TRUE(stop.stopped);
  EXPECT_EQ(toVector(stop.command.tau_J).norm(), 0.0);
  int requests = 0;
  for (int k = 0; k < 600; ++k) requests += run(in, RobotMode::kReflex).request_recovery;
  EXPECT_EQ(requests, 1);  // after recovery_delay = 0.5 s, once
  EXPECT_EQ(controller.mode(), AvatarArmMode::kRecovering);
  for (int k = 0; k < 300; ++k) run(in, RobotMode::kAutomaticErrorRecovery);
  EXPECT_EQ(controller.mode(), AvatarArmMode::kRecovering);
  EXPECT_EQ(run(in, RobotMode::kIdle).mode, AvatarArmMode::kHold);
  EXPECT_EQ(run(in, RobotMode::kIdle).mode, AvatarArmMode::kInit);  // fresh command: fade in
  // The transitions are logged in order.
  const TransitionLog& log = controller.transitions();
  const std::uint64_t n = log.total();
  ASSERT_GE(n, 6u);
  const auto entry = [&](std::uint64_t i) {
    const Transition* e = log.at(i);
    return e != nullptr ? *e : Transition{-1, 0, 255, "(missing)"};
  };
  const auto to = [&](std::uint64_t i) { return static_cast<AvatarArmMode>(entry(i).to); };
  EXPECT_EQ(to(n - 4), AvatarArmMode::kStopped);
  EXPECT_EQ(to(n - 3), AvatarArmMode::kRecovering);
  EXPECT_EQ(to(n - 2), AvatarArmMode::kHold);
  EXPECT_EQ(to(n - 1), AvatarArmMode::kInit);
  EXPECT_STREQ(entry(n - 4).reason, "arm reflex");
}

TEST_F(AvatarArm, UserStopWaitsForReleaseBeforeRecovery) {
  run({});
  int requests = 0;
  for (int k = 0; k < 2000; ++k) requests += run({}, RobotMode::kUserStopped).request_recovery;
  EXPECT_EQ(requests, 0);
  EXPECT_EQ(controller.mode(), AvatarArmMode::kStopped);
  requests = 0;
  for (int k = 0; k < 600; ++k) requests += run({}, RobotMode::kReflex).request_recovery;
  EXPECT_EQ(requests, 1);
}

}  // namespace
}  // namespace hil::controllers

namespace hil::controllers {
namespace {

TEST_F(AvatarArm, NonFiniteInputNeverReachesTheTorque) {
  run({});
  AvatarArmCommandInput in = commandTo(reference.pose(ref_data, q, hand));
  for (int k = 0; k < 3100; ++k) run(in);
  ASSERT_EQ(controller.mode(), AvatarArmMode::kTeleop);
  // A NaN goal is no command: hold, report, finite torque.
  AvatarArmCommandInput bad = in;
  bad.X_OH_goal.translation().x() = std::nan("");
  const AvatarArmOutput& held = run(bad);
  EXPECT_TRUE(held.input_fault);
  EXPECT_EQ(held.mode, AvatarArmMode::kHold);
  EXPECT_TRUE(toVector(held.command.tau_J).allFinite());
  // A NaN joint state: zero torque (FCI's gravity compensation holds), reported.
  const Vector7d q_good = q;
  q[3] = std::numeric_limits<double>::infinity();
  const AvatarArmOutput& zero = run(in);
  EXPECT_TRUE(zero.input_fault);
  EXPECT_EQ(toVector(zero.command.tau_J).norm(), 0.0);
  q = q_good;
  const AvatarArmOutput& back = run(in);
  EXPECT_FALSE(back.input_fault);
  EXPECT_EQ(back.mode, AvatarArmMode::kInit);  // fades back in from the held pose
}

}  // namespace
}  // namespace hil::controllers
