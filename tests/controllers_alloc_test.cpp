// The controllers' loop steps allocate nothing after construction (DESIGN.md: real-time path).
#include <gtest/gtest.h>

#include "controllers/avatar_arm_controller.hpp"
#include "controllers/filters.hpp"
#include "controllers/hand_mapping.hpp"
#include "controllers/operator_arm_controller.hpp"
#include "controllers/pose_math.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/arm_models.hpp"

namespace hil::controllers {
namespace {

// One model, shared by every controller below (each makes its own data).
std::shared_ptr<const ArmModel> model() { return hil::test::pandaFtHandModel(); }

TEST(ControllersAlloc, CountingIsLive) { ASSERT_TRUE(test::allocationCountingActive()); }

TEST(ControllersAlloc, AvatarAndOperatorStepsAllocateNothing) {
  AvatarArmController avatar(model(), "hand_frame");
  OperatorArmConfig cfg;
  cfg.predictive_model = true;
  OperatorArmController op(model(), "ft_sensor_frame", "hand_frame", model(), "hand_frame", cfg);
  ArmState s;
  s.q = {0.1, -0.5, 0.05, -2.1, 0.02, 1.7, 0.8};
  s.dq = {0.1, -0.1, 0.05, 0.2, 0.0, 0.1, -0.1};
  s.robot_mode = RobotMode::kMove;
  AvatarArmCommandInput cmd;
  cmd.received = true;
  OperatorArmInput in;
  in.arm = s;
  in.ft_valid = true;
  in.ft.S_F = {1, 2, 3, 0.1, 0.2, 0.3};
  in.avatar_wrench_valid = true;
  in.q_avatar_valid = true;
  in.q_avatar = toVector(s.q);
  in.q_avatar[0] = 2.85;  // near a limit: the tau_la branch runs
  double sink = 0.0;
  test::AllocationCounter counter;
  for (int k = 0; k < 4000; ++k) {
    s.time = TimeNs{k} * 1'000'000;
    if (k == 2000) s.robot_mode = RobotMode::kReflex;  // walk the state machine too
    if (k == 3000) s.robot_mode = RobotMode::kIdle;
    cmd.X_OH_goal = Eigen::Isometry3d::Identity();
    cmd.X_OH_goal.translation() << 0.4, 0.1 * (k % 7), 0.3;
    sink += avatar.step(s, cmd).command.tau_J[0];
    sink += op.step(in).command.tau_J[0];
  }
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_GT(avatar.transitions().total(), 3u);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(ControllersAlloc, HandMappingAndFiltersAllocateNothing) {
  const HandMapping svh(svhHandMapping());
  HapticBrakes brakes(svhHandMapping().brakes);
  LowPass<6> lp(0.002, 15.0);
  DerivativeFilter<7> d(0.001, 10.0);
  GloveState glove;
  HandState hand;
  hand.channel_count = 9;
  test::AllocationCounter counter;
  double sink = 0.0;
  for (int k = 0; k < 1000; ++k) {
    glove.angle[5] = 0.001 * k;
    hand.current[3] = 0.0005 * k;
    sink += svh.map(glove).position_d[3];
    sink += brakes.update(svh.feedback(hand)).brake[1];
    sink += lp.update(Vector6d::Constant(k))(0);
    sink += d.update(Vector7d::Constant(0.001 * k))(0);
  }
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace hil::controllers
