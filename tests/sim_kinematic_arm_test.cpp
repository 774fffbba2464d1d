// A real arm's body in the simulated world (drivers/sim/kinematic_arm.hpp): its links follow
// the measured joints exactly (checked against the arm's own model, a second implementation of
// its kinematics), it pushes a simulated box out of its way, and the box cannot push it back.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "controllers/arm_model.hpp"
#include "drivers/sim/kinematic_arm.hpp"
#include "drivers/sim/world.hpp"

namespace hil::sim {
namespace {

using controllers::Vector7d;

const std::string kPandaFtHand = std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/panda_ft_hand.urdf";

WorldDescription armAndBox(bool with_box, const Vector3d& box_at) {
  WorldDescription d;
  AssemblyDescription a;
  a.urdf_path = kPandaFtHand;
  d.assemblies.push_back(a);
  if (with_box) {
    ObjectDescription box;
    box.name = "box";
    box.size = Vector3d(0.08, 0.08, 0.08);
    box.mass = 0.5;
    box.X_WB.translation() = box_at;
    d.objects.push_back(box);
  }
  d.gravity_W.setZero();  // the box stays where the hand finds it
  return d;
}

// q(t): joint 1 sweeps 0.6 rad in 1.2 s (a cosine ramp), the others at the ready pose.
Vector7d sweep(double t, const Vector7d& q0, Vector7d& dq) {
  const double T = 1.2, A = 0.6;
  const double s = t < T ? 0.5 * (1.0 - std::cos(std::numbers::pi * t / T)) : 1.0;
  const double ds = t < T ? 0.5 * std::numbers::pi / T * std::sin(std::numbers::pi * t / T) : 0.0;
  Vector7d q = q0;
  q[0] += A * s;
  dq.setZero();
  dq[0] = A * ds;
  return q;
}

struct FollowRun {
  double worst_joint{0.0};  // largest |q_world - q_measured| after a step [rad]
  double last_joint{0.0};   // the same after the last step, the box long left behind [rad]
  double worst_hand{0.0};   // hand frame in the world vs the model at the world's joints [m]
  double box_moved{0.0};    // [m]
};

FollowRun follow(bool with_box) {
  // Where the hand is half way through the sweep: the box sits there, in the hand's way.
  const auto model = controllers::ArmModel::fromFile(kPandaFtHand, "panda_link0", "hand_frame");
  controllers::ArmData data = model.makeData();
  Vector7d q0, dq;
  {
    World probe(armAndBox(false, Vector3d::Zero()));
    probe.armJointState(probe.arm("panda_link0"), q0, dq);
  }
  const Vector3d p_mid =
      model.pose(data, sweep(0.6, q0, dq), model.frame("hand_frame")).translation();
  World world(armAndBox(with_box, p_mid));
  const ArmId arm = world.arm("panda_link0");
  const BodyId hand = world.body("hand_frame");
  KinematicArm follower(world, arm);
  FollowRun r;
  Vector3d box0 = Vector3d::Zero();
  if (with_box) box0 = world.pose(world.body("box")).translation();
  for (int k = 0; k < 1500; ++k) {
    const double t = k * 1e-3;
    follower.follow(sweep(t, q0, dq), dq);
    world.step();
    // After the step the links have moved on with dq for 1 ms: where the real arm is then.
    Vector7d dq_next, q_w, dq_w;
    const Vector7d q_next = sweep(t + 1e-3, q0, dq_next);
    world.armJointState(arm, q_w, dq_w);
    r.last_joint = (q_w - q_next).cwiseAbs().maxCoeff();
    r.worst_joint = std::max(r.worst_joint, r.last_joint);
    const Vector3d p_model = model.pose(data, q_w, model.frame("hand_frame")).translation();
    r.worst_hand = std::max(r.worst_hand, (world.pose(hand).translation() - p_model).norm());
  }
  if (with_box) r.box_moved = (world.pose(world.body("box")).translation() - box0).norm();
  return r;
}

TEST(KinematicArm, LinksFollowTheMeasuredJointsAndPushWhatTheyMeet) {
  // Free: explicit Euler over one step against the exact ramp, |q''| dt^2 / 2 <= 1.1e-6 rad
  // (|q''| <= A (pi/T)^2 / 2 = 2.06 rad/s^2; no gravity in this world).
  const FollowRun free = follow(false);
  EXPECT_LT(free.worst_joint, 2e-6);
  EXPECT_LT(free.worst_hand, 1e-9)
      << "links away from the model's kinematics at the world's joints";
  // With the box in the way: the hand pushes it by centimetres. Within a step the contact
  // deflects the links a little (the multibody takes the impulse: measured 2.7e-4 rad); the
  // next step puts them back where the real arm is, so it never adds up: once past the box the
  // arm is on its measured joints again to the Euler error.
  const FollowRun boxed = follow(true);
  EXPECT_GT(boxed.box_moved, 0.03);
  EXPECT_LT(boxed.worst_joint, 1e-3);
  EXPECT_LT(boxed.last_joint, 2e-6) << "the box's push stayed in the arm";
  EXPECT_LT(boxed.worst_hand, 1e-9);
}

}  // namespace
}  // namespace hil::sim
