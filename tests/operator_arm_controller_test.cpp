// The operator arm controller as a pure function, each torque term against an independent
// computation (finite-difference Jacobians, hand-evaluated formulas, a second pseudo-inverse).
#include "controllers/operator_arm_controller.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <numbers>

#include "controllers/pose_math.hpp"
#include "tests/support/arm_models.hpp"
#include "tests/support/finite_difference.hpp"

namespace hil::controllers {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::shared_ptr<const ArmModel> model() { return test::pandaFtHandModel(); }

Vector7d workPose() {
  Vector7d q;
  q << 0.1, -0.5, 0.05, -2.1, 0.02, 1.7, 0.8;
  return q;
}

// Body Jacobian at H from the finite-difference zero Jacobian: rotate both halves into H.
Jacobian numericBodyJacobian(const ArmModel& m, ArmData& data, const Vector7d& q, FrameId f) {
  const Jacobian O_J = test::numericZeroJacobian(m, data, q, f);
  const Eigen::Matrix3d R_OH = m.pose(data, q, f).linear();
  Jacobian H_J;
  H_J.topRows<3>() = R_OH.transpose() * O_J.topRows<3>();
  H_J.bottomRows<3>() = R_OH.transpose() * O_J.bottomRows<3>();
  return H_J;
}

OperatorArmConfig quietConfig() {
  OperatorArmConfig c;
  c.nullspace_stiffness = 0.0;  // isolate the term under test
  c.nullspace_damping = 0.0;
  c.predictive_model = false;
  return c;
}

struct Fixture : ::testing::Test {
  const ArmModel& ref = *model();  // the controllers' model, with data of our own
  ArmData ref_data = ref.makeData();
  FrameId hand = ref.frame("hand_frame");
  FrameId sensor = ref.frame("ft_sensor_frame");
  Vector7d q = workPose();
  OperatorArmInput input() const {
    OperatorArmInput in;
    in.arm.q = toArray(q);
    in.arm.robot_mode = RobotMode::kMove;
    return in;
  }
};

TEST(WrenchToFrame, MovesTheMomentToTheNewOrigin) {
  // H is 0.1 m along S's z; a 1 N force along x at S has, about H, the moment
  // r x f = (0, 0, -0.1) x (1, 0, 0) = (0, -0.1, 0).
  Isometry3d X_SH = Isometry3d::Identity();
  X_SH.translation() << 0, 0, 0.1;
  Vector6d S_F;
  S_F << 1, 0, 0, 0, 0, 0;
  Vector6d expected;
  expected << 1, 0, 0, 0, -0.1, 0;
  EXPECT_NEAR((wrenchToFrame(S_F, X_SH) - expected).norm(), 0.0, 1e-15);
  // Rotating H by 90 deg about z: S's x is H's -y.
  X_SH.linear() = Eigen::AngleAxisd(std::numbers::pi / 2, Vector3d::UnitZ()).toRotationMatrix();
  expected << 0, -1, 0, -0.1, 0, 0;
  EXPECT_NEAR((wrenchToFrame(S_F, X_SH) - expected).norm(), 0.0, 1e-15);
}

TEST_F(Fixture, TauCmdIsJacobianTransposeOfTheCompensatedHandWrench) {
  OperatorArmConfig cfg = quietConfig();
  cfg.ft_calibration.force_bias << 2.0, -1.0, 0.5;
  cfg.ft_calibration.torque_bias << 0.05, 0.02, -0.01;
  cfg.ft_calibration.mass = 0.6;  // glove + adapter
  cfg.ft_calibration.com_S << 0.0, 0.01, 0.04;
  OperatorArmController c(model(), "ft_sensor_frame", "hand_frame", model(), "hand_frame", cfg);

  // The human pushes 5 N along the hand's z (into the palm) and twists 0.2 Nm about x, at H.
  Vector6d H_F_human;
  H_F_human << 0, 0, 5, 0.2, 0, 0;
  // What the sensor reads: that wrench moved to S, plus bias and the mounted weight in S.
  const Isometry3d X_OS = ref.pose(ref_data, q, sensor), X_OH = ref.pose(ref_data, q, hand);
  const Isometry3d X_HS = X_OH.inverse() * X_OS;
  const Vector6d S_F_human = wrenchToFrame(H_F_human, X_HS);
  const Vector3d g_S = X_OS.linear().transpose() * Vector3d(0, 0, -9.81);
  OperatorArmInput in = input();
  in.ft_valid = true;
  const Vector6d reading = S_F_human + cfg.ft_calibration.predicted(g_S);
  Eigen::Map<Vector6d>(in.ft.S_F.data()) = reading;

  const OperatorArmOutput& out = c.step(in);
  EXPECT_NEAR((out.H_F_human - H_F_human).norm(), 0.0, 1e-9);
  const Jacobian H_J = numericBodyJacobian(ref, ref_data, q, hand);
  EXPECT_NEAR((out.terms.tau_cmd - H_J.transpose() * H_F_human).norm(), 0.0, 1e-5);
  EXPECT_TRUE(out.terms.alpha.isOnes());
  // Nothing else acts at rest, away from limits, with no avatar data: tau_o = tau_cmd.
  EXPECT_NEAR((toVector(out.command.tau_J) - out.terms.tau_cmd).norm(), 0.0, 1e-9);
}

TEST_F(Fixture, TauHRendersTheAvatarWrench) {
  OperatorArmController c(model(), "ft_sensor_frame", "hand_frame", model(), "hand_frame",
                          quietConfig());
  OperatorArmInput in = input();
  in.avatar_wrench_valid = true;
  in.H_F_avatar << 0, 0, -12, 0, 0.3, 0;  // the avatar's table pushes its palm
  const OperatorArmOutput& out = c.step(in);
  const Jacobian H_J = numericBodyJacobian(ref, ref_data, q, hand);
  EXPECT_NEAR((out.terms.tau_h - H_J.transpose() * in.H_F_avatar).norm(), 0.0, 1e-5);
}

TEST_F(Fixture, AlphaRemovesTauCmdAtAJointHalfwayIntoItsLimitZone) {
  OperatorArmController c(model(), "ft_sensor_frame", "hand_frame", model(), "hand_frame",
                          quietConfig());
  q[3] = ref.limits().q_max[3] - 5 * kDeg;  // joint 4, 5 deg from its upper limit
  OperatorArmInput in = input();
  in.ft_valid = true;
  in.ft.S_F = {0, 0, 10, 0, 0, 0};
  const OperatorArmOutput& out = c.step(in);
  EXPECT_NEAR(out.terms.alpha[3], 0.0, 1e-12);
  EXPECT_NEAR(out.terms.tau_lo[3], -5.7296, 1e-4);  // beta_p (1/5deg - 1/10deg)
  const Vector7d tau = toVector(out.command.tau_J);
  EXPECT_NEAR(tau[3], out.terms.tau_lo[3] + out.terms.tau_co[3], 1e-9);   // tau_cmd gone at joint 4
  EXPECT_NEAR(tau[0], out.terms.tau_cmd[0] + out.terms.tau_co[0], 1e-9);  // untouched at joint 1
}

TEST_F(Fixture, PredictiveModelFindsTheCommandedAvatarPoseAndWarnsOfItsLimit) {
  OperatorArmConfig cfg = quietConfig();
  cfg.predictive_model = true;
  cfg.ik_iterations = 10;
  OperatorArmController c(model(), "ft_sensor_frame", "hand_frame", model(), "hand_frame", cfg);
  // Operator and avatar are the same arm in the same frame (X_RO = X_RA = I), so the
  // commanded avatar pose is FK(q_operator). Put the operator's pose 3 deg from the avatar's
  // joint-1 upper limit and let the (delayed) measured avatar lag 0.05 rad behind it.
  q[0] = ref.limits().q_max[0] - 3 * kDeg;
  OperatorArmInput in = input();
  in.q_avatar_valid = true;
  in.q_avatar = q;
  in.q_avatar[0] -= 0.05;
  in.q_avatar[1] += 0.03;
  const OperatorArmOutput& out = c.step(in);
  // The prediction reaches the commanded hand pose (its joints may differ in the null space).
  EXPECT_NEAR((ref.pose(ref_data, out.terms.q_avatar_pred, hand).translation() -
               ref.pose(ref_data, q, hand).translation())
                  .norm(),
              0.0, 1e-5);
  // Joint 1 of the prediction is inside the 10 deg zone, so the avoidance acts on it.
  ASSERT_LT(ref.limits().q_max[0] - out.terms.q_avatar_pred[0], 10 * kDeg);
  // Limit avoidance on the prediction, by hand: beta_p (1/d - 1/10deg), pushing down.
  const double d = ref.limits().q_max[0] - out.terms.q_avatar_pred[0];
  EXPECT_NEAR(out.tau_la_model[0], -(1.0 / d - 1.0 / (10 * kDeg)), 1e-9);
  // tau_la = J_O^T (J_A^T)^+ tau_la-model, with a second pseudo-inverse (complete orthogonal
  // decomposition, undamped) and finite-difference Jacobians.
  const Jacobian J_A = numericBodyJacobian(ref, ref_data, out.terms.q_avatar_pred, hand);
  const Jacobian J_O = numericBodyJacobian(ref, ref_data, q, hand);
  const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> JAt(J_A.transpose());
  const Vector6d F_la = JAt.solve(out.tau_la_model);
  const Vector7d expected = J_O.transpose() * F_la;
  EXPECT_NEAR((out.terms.tau_la - expected).norm(), 0.0, 0.02 * expected.norm());
  // It pushes the operator's hand so as to move joint 1 away from the limit: the joint-space
  // torque, seen through the shared hand frame, has a negative joint-1 component.
  EXPECT_LT(out.terms.tau_la[0], 0.0);
  // Without the model: no tau_la.
  OperatorArmController off(model(), "ft_sensor_frame", "hand_frame", model(), "hand_frame",
                            quietConfig());
  EXPECT_TRUE(off.step(in).terms.tau_la.isZero());
}

// The avatar's predicted joint velocity is what following the operator's hand asks of it: the
// avatar model's hand, moved along dq_avatar_pred, has the twist the operator's hand has, both
// taken by finite differences of the forward kinematics (the operator's over 1e-6 s of its own
// dq). With a hand speed that asks an avatar joint for more than its velocity limit minus 40
// deg/s, the velocity half of the avoidance acts: beta_v (1/d_v - 1/t_v) against the motion.
TEST_F(Fixture, PredictedAvatarVelocityFollowsTheOperatorsHandTwist) {
  OperatorArmConfig cfg = quietConfig();
  cfg.predictive_model = true;
  cfg.ik_iterations = 10;
  cfg.avatar_limits.beta_p = 0.0;  // the velocity term alone
  OperatorArmController c(model(), "ft_sensor_frame", "hand_frame", model(), "hand_frame", cfg);
  Vector7d dq;
  dq << 0.3, -0.2, 0.4, 0.5, -0.6, 0.2, 0.9;  // [rad/s]
  OperatorArmInput in = input();
  in.arm.dq = toArray(dq);
  in.q_avatar_valid = true;
  in.q_avatar = q;
  in.q_avatar[2] += 0.04;  // a lagging avatar, elsewhere in the null space
  const OperatorArmOutput& out = c.step(in);
  const Vector7d q_pred = out.terms.q_avatar_pred;
  // Hand twist of each in its own hand frame, by finite differences of the poses.
  const auto twist = [this](const Vector7d& q0, const Vector7d& v) {
    const double h = 1e-6;
    const Isometry3d X0 = ref.pose(ref_data, q0, hand);
    const Isometry3d X1 = ref.pose(ref_data, q0 + h * v, hand);
    const Isometry3d d = X0.inverse() * X1;
    Vector6d V;
    V.head<3>() = d.translation() / h;
    V.tail<3>() = Eigen::AngleAxisd(d.linear()).angle() * Eigen::AngleAxisd(d.linear()).axis() / h;
    return V;
  };
  const Vector6d V_operator = twist(q, dq);
  const Vector6d V_avatar = twist(q_pred, out.dq_avatar_pred);
  // Equal up to the pseudo-inverse's damping (lambda = 0.05 against singular values near 1).
  EXPECT_NEAR((V_avatar - V_operator).norm(), 0.0, 0.01 * V_operator.norm());
  // Fast: scale the hand's speed until an avatar joint is asked for more than q_max' - t_v.
  in.arm.dq = toArray(6.0 * dq);
  const OperatorArmOutput& fast = c.step(in);
  const auto& lim = ref.limits();
  bool acted = false;
  for (int i = 0; i < 7; ++i) {
    const double d_v = lim.dq_max[i] - std::abs(fast.dq_avatar_pred[i]);
    if (d_v >= cfg.avatar_limits.t_v) {
      EXPECT_EQ(fast.tau_la_model[i], 0.0) << i;
      continue;
    }
    acted = true;
    const double magnitude = std::min(
        cfg.avatar_limits.beta_v * (1.0 / std::max(d_v, 1e-12) - 1.0 / cfg.avatar_limits.t_v),
        cfg.avatar_limits.tau_sat[i]);
    EXPECT_NEAR(fast.tau_la_model[i], -std::copysign(magnitude, fast.dq_avatar_pred[i]), 1e-9) << i;
  }
  EXPECT_TRUE(acted);
}

TEST_F(Fixture, ElbowPullStaysInTheNullSpace) {
  OperatorArmConfig cfg = quietConfig();
  cfg.nullspace_stiffness = 3.0;
  OperatorArmController c(model(), "ft_sensor_frame", "hand_frame", model(), "hand_frame", cfg);
  q[2] = 0.7;
  const OperatorArmOutput& out = c.step(input());
  const Jacobian H_J = numericBodyJacobian(ref, ref_data, q, hand);
  const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> JT(H_J.transpose());
  const Vector7d tau_0 = 3.0 * (cfg.q_nullspace - q);
  EXPECT_LT(Vector6d(JT.solve(out.terms.tau_no)).norm(), 0.01 * Vector6d(JT.solve(tau_0)).norm());
  EXPECT_GT(out.terms.tau_no.norm(), 0.1);
}

}  // namespace
}  // namespace hil::controllers

namespace hil::controllers {
namespace {

TEST_F(Fixture, NonFiniteInputNeverReachesTheTorque) {
  OperatorArmConfig cfg = quietConfig();
  cfg.predictive_model = true;
  OperatorArmController c(model(), "ft_sensor_frame", "hand_frame", model(), "hand_frame", cfg);
  OperatorArmInput in = input();
  in.ft_valid = true;
  in.ft.S_F = {0, 0, std::nan(""), 0, 0, 0};
  in.avatar_wrench_valid = true;
  in.H_F_avatar << 0, 0, std::numeric_limits<double>::infinity(), 0, 0, 0;
  in.q_avatar_valid = true;
  in.q_avatar = q;
  in.q_avatar[2] = std::nan("");
  const OperatorArmOutput& out = c.step(in);
  EXPECT_TRUE(out.input_fault);
  EXPECT_TRUE(toVector(out.command.tau_J).allFinite());
  EXPECT_TRUE(out.terms.tau_cmd.isZero());
  EXPECT_TRUE(out.terms.tau_h.isZero());
  EXPECT_TRUE(out.terms.tau_la.isZero());
  const Isometry3d X_last = out.X_RH_d;
  in = input();
  in.arm.dq[1] = std::nan("");
  const OperatorArmOutput& zero = c.step(in);
  EXPECT_TRUE(zero.input_fault);
  EXPECT_EQ(toVector(zero.command.tau_J).norm(), 0.0);
  EXPECT_TRUE(zero.X_RH_d.isApprox(X_last));  // the avatar keeps the last good pose
}

}  // namespace
}  // namespace hil::controllers
