// Limit avoidance and alpha against the paper's formulas evaluated by hand.
#include "controllers/limit_avoidance.hpp"

#include <gtest/gtest.h>

#include <numbers>

namespace hil::controllers {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

JointLimits pandaLimits() {
  JointLimits l;
  l.q_min << -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973;
  l.q_max << 2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973;
  l.dq_max << 2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61;
  l.tau_max << 87, 87, 87, 87, 12, 12, 12;
  return l;
}

// A configuration well inside every limit, at rest.
Vector7d middle(const JointLimits& l) { return 0.5 * (l.q_min + l.q_max); }

TEST(LimitAvoidance, ZeroAndAlphaOneAwayFromLimits) {
  const JointLimits l = pandaLimits();
  const LimitAvoidanceResult r = limitAvoidance(middle(l), Vector7d::Zero(), l, {});
  EXPECT_TRUE(r.tau_lo.isZero());
  EXPECT_TRUE(r.alpha.isOnes());
}

TEST(LimitAvoidance, PositionTermIsTheHyperbolaPushingAway) {
  const JointLimits l = pandaLimits();
  const LimitAvoidanceConfig c;  // t_p = 10 deg, beta_p = 1 Nm rad
  Vector7d q = middle(l);
  q[0] = l.q_max[0] - 5 * kDeg;    // halfway into the 10 deg zone, upper side
  q[3] = l.q_min[3] + 7.5 * kDeg;  // lower side, a quarter in
  const LimitAvoidanceResult r = limitAvoidance(q, Vector7d::Zero(), l, c);
  // 1 (1/(5 deg) - 1/(10 deg)) = 1/0.0872665 - 1/0.1745329 = 11.4592 - 5.7296 = 5.7296 Nm
  EXPECT_NEAR(r.tau_lo[0], -5.7296, 1e-4);
  // 1/(7.5 deg) - 1/(10 deg) = 7.6394 - 5.7296 = 1.9099 Nm, pushing up (away from q_min)
  EXPECT_NEAR(r.tau_lo[3], 1.9099, 1e-4);
  // alpha = 2 * 0.5 - 1 = 0 at half the threshold, 2 * 0.75 - 1 = 0.5 at three quarters.
  EXPECT_NEAR(r.alpha[0], 0.0, 1e-12);
  EXPECT_NEAR(r.alpha[3], 0.5, 1e-12);
  EXPECT_EQ(r.tau_lo[1], 0.0);
}

TEST(LimitAvoidance, VelocityTermOpposesTheMotion) {
  const JointLimits l = pandaLimits();
  const LimitAvoidanceConfig c;  // t_v = 40 deg/s, beta_v = 2 Nm rad/s
  Vector7d dq = Vector7d::Zero();
  dq[1] = l.dq_max[1] - 20 * kDeg;     // 20 deg/s from the limit, moving up
  dq[5] = -(l.dq_max[5] - 30 * kDeg);  // 30 deg/s from the limit, moving down
  const LimitAvoidanceResult r = limitAvoidance(middle(l), dq, l, c);
  // 2 (1/0.349066 - 1/0.698132) = 2 (2.86479 - 1.43239) = 2.86479 Nm against +dq
  EXPECT_NEAR(r.tau_lo[1], -2.86479, 1e-4);
  // 2 (1/0.523599 - 1/0.698132) = 2 (1.90986 - 1.43239) = 0.95493 Nm against -dq
  EXPECT_NEAR(r.tau_lo[5], 0.95493, 1e-4);
  EXPECT_NEAR(r.alpha[1], 0.0, 1e-12);
  EXPECT_NEAR(r.alpha[5], 0.5, 1e-12);
}

TEST(LimitAvoidance, AlphaUsesTheTighterOfPositionAndVelocity) {
  const JointLimits l = pandaLimits();
  Vector7d q = middle(l), dq = Vector7d::Zero();
  q[2] = l.q_max[2] - 9 * kDeg;     // d_p / t_p = 0.9 -> alone alpha 0.8
  dq[2] = l.dq_max[2] - 32 * kDeg;  // d_v / t_v = 0.8 -> alpha 0.6
  EXPECT_NEAR(limitAvoidance(q, dq, l, {}).alpha[2], 0.6, 1e-12);
}

TEST(LimitAvoidance, SaturatesNearAndBeyondTheLimit) {
  const JointLimits l = pandaLimits();
  const LimitAvoidanceConfig c;
  Vector7d q = middle(l);
  q[0] = l.q_max[0] - 1e-4;  // the hyperbola would give ~10000 Nm
  q[4] = l.q_min[4] - 0.01;  // already past the lower limit
  const LimitAvoidanceResult r = limitAvoidance(q, Vector7d::Zero(), l, c);
  EXPECT_EQ(r.tau_lo[0], -c.tau_sat[0]);
  EXPECT_EQ(r.tau_lo[4], c.tau_sat[4]);
  EXPECT_EQ(r.alpha[4], 0.0);
}

}  // namespace
}  // namespace hil::controllers
