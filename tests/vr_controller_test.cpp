// The user study's VR controller (mode 3): the trigger clutch and the hand-pose toggle, against
// poses worked out by hand.
#include "controllers/vr_controller.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace hil::controllers {
namespace {

Isometry3d at(double x, double y, double z, double yaw = 0.0) {
  Isometry3d X = Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Vector3d(x, y, z);
  return X;
}

VrControllerInput sample(const Isometry3d& X_RC, bool trigger, bool button = false) {
  VrControllerInput in;
  in.X_RC = X_RC;
  in.trigger = trigger;
  in.button = button;
  return in;
}

void expectPose(const Isometry3d& actual, const Isometry3d& expected) {
  EXPECT_LT((actual.translation() - expected.translation()).norm(), 1e-12);
  EXPECT_LT((actual.linear() - expected.linear()).norm(), 1e-12);
}

HandCommand pose(double v) {
  HandCommand c;
  c.position_d.fill(v);
  return c;
}

TEST(VrController, FollowsOnlyWhileTheTriggerIsHeldAndReanchorsOnEachPress) {
  VrController vr(pose(0.0), pose(1.0));
  const Isometry3d X_RH_start = at(0.5, 0.1, 1.0);
  vr.start(X_RH_start);
  // Released: moving the controller moves nothing.
  expectPose(vr.update(sample(at(0.2, 0.0, 0.0), false)), X_RH_start);
  expectPose(vr.update(sample(at(0.4, 0.3, 0.1), false)), X_RH_start);
  // Press at (0.2, 0, 0): no jump, although the controller is far from the hand.
  expectPose(vr.update(sample(at(0.2, 0.0, 0.0), true)), X_RH_start);
  EXPECT_TRUE(vr.following());
  // Held: +0.1 in x, +0.05 in y and a quarter turn about z: the hand makes the same motion.
  expectPose(vr.update(sample(at(0.3, 0.05, 0.0, M_PI / 2), true)), at(0.6, 0.15, 1.0, M_PI / 2));
  // Released and carried back: the hand holds.
  expectPose(vr.update(sample(at(0.3, 0.05, 0.0, M_PI / 2), false)), at(0.6, 0.15, 1.0, M_PI / 2));
  expectPose(vr.update(sample(at(0.2, 0.0, 0.0), false)), at(0.6, 0.15, 1.0, M_PI / 2));
  EXPECT_FALSE(vr.following());
  // Pressed again at the old place and moved +0.1 in x: the ratchet adds up to +0.2.
  expectPose(vr.update(sample(at(0.2, 0.0, 0.0), true)), at(0.6, 0.15, 1.0, M_PI / 2));
  expectPose(vr.update(sample(at(0.3, 0.0, 0.0), true)), at(0.7, 0.15, 1.0, M_PI / 2));
}

TEST(VrController, RotationIsTheControllersSinceThePressAboutTheReferenceAxes) {
  VrController vr(pose(0.0), pose(1.0));
  // The hand starts turned a quarter about z, the controller a quarter about x: a further
  // quarter turn of the controller about z turns the hand to a half turn about z, and moves
  // nothing (the controller did not move its origin).
  Isometry3d X_RC0 = Isometry3d::Identity();
  X_RC0.linear() = Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitX()).toRotationMatrix();
  vr.start(at(0.5, 0.0, 1.0, M_PI / 2));
  (void)vr.update(sample(X_RC0, false));
  (void)vr.update(sample(X_RC0, true));
  Isometry3d X_RC1 = X_RC0;
  X_RC1.linear() =
      Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ()).toRotationMatrix() * X_RC0.linear();
  expectPose(vr.update(sample(X_RC1, true)), at(0.5, 0.0, 1.0, M_PI));
}

TEST(VrController, ATriggerHeldBeforeTheStartMustBePressedAgain) {
  VrController vr(pose(0.0), pose(1.0));
  (void)vr.update(sample(at(0.0, 0.0, 0.0), true));  // held before the avatar's pose is known
  vr.start(at(0.5, 0.0, 1.0));
  expectPose(vr.update(sample(at(0.1, 0.0, 0.0), true)), at(0.5, 0.0, 1.0));
  EXPECT_FALSE(vr.following());
  (void)vr.update(sample(at(0.1, 0.0, 0.0), false));
  (void)vr.update(sample(at(0.1, 0.0, 0.0), true));
  expectPose(vr.update(sample(at(0.15, 0.0, 0.0), true)), at(0.55, 0.0, 1.0));
}

TEST(VrController, TheButtonTogglesBetweenTheTwoDefinedPosesOnEachPress) {
  VrController vr(pose(0.0), pose(1.0));
  vr.start(Isometry3d::Identity());
  EXPECT_EQ(vr.handCommand().position_d[0], 0.0);  // starts open
  (void)vr.update(sample(Isometry3d::Identity(), false, true));
  EXPECT_TRUE(vr.closed());
  EXPECT_EQ(vr.handCommand().position_d[4], 1.0);
  for (int i = 0; i < 50; ++i) (void)vr.update(sample(Isometry3d::Identity(), false, true));
  EXPECT_TRUE(vr.closed()) << "a held button toggles once";
  (void)vr.update(sample(Isometry3d::Identity(), false, false));
  (void)vr.update(sample(Isometry3d::Identity(), false, true));
  EXPECT_FALSE(vr.closed());
  EXPECT_EQ(vr.handCommand().position_d[4], 0.0);
}

TEST(VrController, DefinedHandPosesFromFlexionUseTheChannelRanges) {
  // The SVH's table (controllers/hand_mapping.cpp): thumb flexion 0..0.9704, opposition
  // 0..0.9879, index distal 0..1.334, proximal 0..0.79849, ..., spread 0..0.5829.
  const HandCommand closed = handPoseAtFlexion(svhHandMapping(), {0.0, 1.0, 1.0, 1.0, 1.0});
  EXPECT_DOUBLE_EQ(closed.position_d[0], 0.0);      // thumb open
  EXPECT_DOUBLE_EQ(closed.position_d[1], 0.0);      // no opposition
  EXPECT_DOUBLE_EQ(closed.position_d[2], 1.334);    // index distal closed
  EXPECT_DOUBLE_EQ(closed.position_d[3], 0.79849);  // index proximal closed
  EXPECT_DOUBLE_EQ(closed.position_d[7], 0.98175);  // pinky closed
  EXPECT_DOUBLE_EQ(closed.position_d[8], 0.0);      // spread: fingers together
  const HandCommand half = handPoseAtFlexion(sihHandMapping(), {0.5, 0.5, 0.0, 0.0, 0.0});
  EXPECT_DOUBLE_EQ(half.position_d[0], 0.5 * 1.5708);  // SIH thumb opposition closes with it
  EXPECT_DOUBLE_EQ(half.position_d[2], 0.5 * 1.5708);  // index
  EXPECT_DOUBLE_EQ(half.position_d[3], 0.0);           // middle open
}

}  // namespace
}  // namespace hil::controllers
