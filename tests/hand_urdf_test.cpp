// The hands' URDF fixtures (fixtures/urdf/svh.urdf, sih.urdf: 20 and 15 joints with their
// couplings as <mimic> and their limits) against the simulated hands (drivers/sim/sim_hand.cpp),
// which carry the same kinematics in code: every joint of the hand is in the URDF, coupled as
// its mimic says, with the published upper limit (multiplier x the channel's URDF limit), and
// forward kinematics of the URDF, written here from urdfdom's joint origins and axes, puts each
// fingertip where the simulated hand has it (a second implementation of the same chain).
#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "drivers/sim/sim_hand.hpp"
#include "tests/support/sim_hand_rig.hpp"

namespace hil::sim {
namespace {

using controllers::HandCommand;
using Kind = SimHandConfig::Kind;

Isometry3d toIsometry(const urdf::Pose& p) {
  Isometry3d X = Isometry3d::Identity();
  X.linear() =
      Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).toRotationMatrix();
  X.translation() = Vector3d(p.position.x, p.position.y, p.position.z);
  return X;
}

/// The pose of `link` in the URDF's root frame with the joint values `q` (by joint name).
Isometry3d forwardKinematics(const urdf::ModelInterface& model, const std::string& link,
                             const std::function<double(const std::string&)>& q) {
  Isometry3d X = Isometry3d::Identity();
  urdf::LinkConstSharedPtr l = model.getLink(link);
  while (l && l->parent_joint) {
    const urdf::Joint& j = *l->parent_joint;
    Isometry3d X_joint = toIsometry(j.parent_to_joint_origin_transform);
    if (j.type == urdf::Joint::REVOLUTE) {
      const Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
      X_joint.rotate(Eigen::AngleAxisd(q(j.name), axis.normalized()));
    }
    X = X_joint * X;
    l = model.getLink(j.parent_link_name);
  }
  return X;
}

struct HandCase {
  Kind kind;
  const char* urdf;
  const char* prefix;
  std::size_t joints;
  std::vector<std::string> tips;
};

class HandUrdf : public ::testing::TestWithParam<HandCase> {
 protected:
  void SetUp() override {
    const HandCase& c = GetParam();
    model_ = urdf::parseURDFFile(std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/" + c.urdf);
    ASSERT_TRUE(model_) << c.urdf;
    SimHandConfig hc;
    hc.kind = c.kind;
    hc.arm_base_link = std::string("avatar/") + c.prefix + "panda_link0";
    hc.current_noise_std = 0.0;
    hc.start_at_idle = false;
    world_ = std::make_unique<World>(test::avatarOnlyWorld());
    hand_ = std::make_unique<SimHand>(*world_, "hand", hc);
    hand_->configure();
    hand_->activate();
    arm_ = world_->arm(hc.arm_base_link);
    Vector7d dq;
    world_->armJointState(arm_, q_arm_, dq);
  }
  void TearDown() override { hand_.reset(); }

  /// Commands `fraction` of every channel's range and steps 4 s (the slowest channel, the SVH's
  /// spread, crosses its range in 1.8 s), the arm held where it is.
  void moveTo(const std::vector<double>& fraction) {
    HandCommand cmd;
    for (std::size_t i = 0; i < hand_->channelCount(); ++i) {
      cmd.position_d[i] = fraction[i % fraction.size()] * hand_->channel(i).position_max;
    }
    controllers::HandState state;
    for (int k = 0; k < 4000; ++k) {
      world_->setArmState(arm_, q_arm_);
      ASSERT_TRUE(hand_->write(world_->time(), cmd).ok());
      world_->step();
      ASSERT_TRUE(hand_->read(world_->time(), state).ok());
    }
    // One more step places the fingertips from the hand frame at the step's start, the arm at
    // q_arm_; putting the arm back there lets world_->pose() return that same hand frame.
    world_->setArmState(arm_, q_arm_);
    world_->step();
    world_->setArmState(arm_, q_arm_);
    for (std::size_t i = 0; i < hand_->channelCount(); ++i) {
      ASSERT_NEAR(state.position[i], cmd.position_d[i], 1e-6)
          << "channel " << i << " did not reach its target";
    }
  }

  [[nodiscard]] double joint(const std::string& name) const {
    for (std::size_t j = 0; j < hand_->jointCount(); ++j) {
      if (hand_->jointName(j) == name) return hand_->jointPosition(j);
    }
    ADD_FAILURE() << "the simulated hand has no joint " << name;
    return 0.0;
  }

  urdf::ModelInterfaceSharedPtr model_;
  std::unique_ptr<World> world_;
  std::unique_ptr<SimHand> hand_;
  ArmId arm_{};
  Vector7d q_arm_;
};

TEST_P(HandUrdf, EveryJointOfTheHandIsInTheUrdfWithItsLimitAndCoupling) {
  const HandCase& c = GetParam();
  ASSERT_EQ(hand_->jointCount(), c.joints);
  int revolute = 0;
  for (const auto& [name, j] : model_->joints_) revolute += j->type == urdf::Joint::REVOLUTE;
  EXPECT_EQ(revolute, static_cast<int>(c.joints));
  moveTo({1.0});  // every channel at its upper limit: every joint at its own
  for (std::size_t i = 0; i < hand_->jointCount(); ++i) {
    const std::string name(hand_->jointName(i));
    const urdf::JointConstSharedPtr j = model_->getJoint(name);
    ASSERT_TRUE(j) << name << " is not in " << c.urdf;
    EXPECT_EQ(j->type, urdf::Joint::REVOLUTE) << name;
    ASSERT_TRUE(j->limits) << name;
    EXPECT_EQ(j->limits->lower, 0.0) << name;
    EXPECT_NEAR(j->limits->upper, hand_->jointPosition(i), 1e-6) << name;
    if (j->mimic) {
      EXPECT_NEAR(hand_->jointPosition(i),
                  j->mimic->multiplier * joint(j->mimic->joint_name) + j->mimic->offset, 1e-9)
          << name << " mimics " << j->mimic->joint_name;
    }
  }
}

TEST_P(HandUrdf, TheUrdfPutsEveryFingertipWhereTheSimulatedHandHasIt) {
  const HandCase& c = GetParam();
  const BodyId hand_frame = world_->body(std::string("avatar/") + c.prefix + "hand_frame");
  // Open, half, closed, and uneven (each channel at its own fraction).
  const std::vector<std::vector<double>> poses = {
      {0.0}, {0.5}, {1.0}, {0.9, 0.2, 0.7, 0.4, 1.0, 0.1, 0.6, 0.3, 0.8}};
  for (const auto& pose : poses) {
    moveTo(pose);
    const Isometry3d X_HW = world_->pose(hand_frame).inverse();
    auto q = [this](const std::string& name) { return joint(name); };
    for (std::size_t f = 0; f < c.tips.size(); ++f) {
      const Vector3d tip_urdf = forwardKinematics(*model_, c.tips[f], q).translation();
      const Vector3d tip_sim = X_HW * hand_->fingertip_W(f);
      EXPECT_LT((tip_urdf - tip_sim).norm(), 1e-9)
          << c.tips[f] << " at " << pose.front() << ": URDF " << tip_urdf.transpose()
          << ", simulated hand " << tip_sim.transpose();
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Hands, HandUrdf,
    ::testing::Values(HandCase{Kind::kSvh,
                               "svh.urdf",
                               "right_",
                               20,
                               {"thumb_tip", "index_tip", "middle_tip", "ring_tip", "pinky_tip"}},
                      HandCase{Kind::kSih,
                               "sih.urdf",
                               "left_",
                               15,
                               {"thumb_tip", "index_tip", "middle_tip", "ring_tip", "little_tip"}}),
    [](const ::testing::TestParamInfo<HandCase>& hand) {
      return hand.param.kind == Kind::kSvh ? std::string("Svh") : std::string("Sih");
    });

}  // namespace
}  // namespace hil::sim
