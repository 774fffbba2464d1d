// The arm conformance suite: the contract of drivers/arm.hpp that every implementation keeps,
// typed over a rig factory so the Bullet arm and the FCI driver (over the libfranka stand-in,
// tests/fci_arm_conformance_test.cpp) run the same tests.
//
// The suite is written bench-clocked (read, write, cycle). A self-clocked arm runs it through a
// rig that parks the arm's loop thread inside each callback and lets one cycle pass per
// cycle() (tests/support/fci_rig.hpp), so the test thread's calls land where a controller's
// would. One contract differs by clocking and says so: a self-clocked arm cannot miss a
// command (its callback always answers), so TwentyMissedCommands skips for it.
//
// A factory is a type F with
//     static std::unique_ptr<hil::test::ArmRig> make();
// returning a rig with an unconfigured arm. Instantiate with
//     using Factories = ::testing::Types<MyFactory>;
//     INSTANTIATE_TYPED_TEST_SUITE_P(MyArm, ArmConformance, Factories);
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

#include "drivers/arm.hpp"

namespace hil::test {

/// What the suite needs from a bench around one arm.
class ArmRig {
 public:
  virtual ~ArmRig() = default;
  virtual drivers::Arm& arm() = 0;
  /// Advances the device by one 1 ms cycle (a physics step, or one emulated FCI packet).
  virtual void cycle() = 0;
  /// The device's clock now [ns] (what read/write are stamped with).
  virtual controllers::TimeNs now() = 0;
  /// Applies `f_O` [N] (in the arm's base frame O) on the end effector during the next cycle.
  virtual void pushEndEffector(const std::array<double, 3>& f_O) = 0;
};

template <typename Factory>
class ArmConformance : public ::testing::Test {
 protected:
  void SetUp() override { rig_ = Factory::make(); }

  drivers::Arm& arm() { return rig_->arm(); }
  controllers::ArmState read() {
    controllers::ArmState s;
    EXPECT_TRUE(arm().read(rig_->now(), s).ok());
    return s;
  }
  drivers::Status write(const std::array<double, 7>& tau) {
    controllers::ArmCommand c;
    c.tau_J = tau;
    return arm().write(rig_->now(), c);
  }
  drivers::Status writeZero() { return write({}); }
  void start() {
    arm().configure();
    arm().activate();
  }

  std::unique_ptr<ArmRig> rig_;
};

TYPED_TEST_SUITE_P(ArmConformance);

TYPED_TEST_P(ArmConformance, LifecycleAndRefusalsWhileInactive) {
  controllers::ArmState s;
  EXPECT_EQ(this->arm().read(this->rig_->now(), s).code, drivers::StatusCode::kRefused);
  EXPECT_EQ(this->writeZero().code, drivers::StatusCode::kRefused);
  this->arm().configure();
  EXPECT_EQ(this->arm().lifecycle(), drivers::Lifecycle::kInactive);
  const controllers::ArmState before = this->read();
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(this->writeZero().code, drivers::StatusCode::kRefused);
    this->rig_->cycle();
  }
  const controllers::ArmState after = this->read();  // readable, and held still while inactive
  for (std::size_t j = 0; j < 7; ++j) EXPECT_NEAR(after.q[j], before.q[j], 1e-4);
  this->arm().activate();
  EXPECT_TRUE(this->writeZero().ok());
  this->rig_->cycle();
  this->arm().deactivate();
  EXPECT_EQ(this->writeZero().code, drivers::StatusCode::kRefused);
  this->arm().shutdown();
  EXPECT_EQ(this->arm().lifecycle(), drivers::Lifecycle::kFinalized);
  EXPECT_EQ(this->arm().read(this->rig_->now(), s).code, drivers::StatusCode::kRefused);
}

TYPED_TEST_P(ArmConformance, NonFiniteTorqueIsRefused) {
  this->start();
  std::array<double, 7> tau{};
  tau[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(this->write(tau).code, drivers::StatusCode::kRefused);
}

TYPED_TEST_P(ArmConformance, TorqueWithoutGravityHoldsStill) {
  this->start();
  ASSERT_TRUE(this->writeZero().ok());
  this->rig_->cycle();
  const controllers::ArmState s0 = this->read();
  for (int i = 0; i < 2000; ++i) {
    ASSERT_TRUE(this->writeZero().ok()) << "cycle " << i;
    this->rig_->cycle();
  }
  const controllers::ArmState s1 = this->read();
  EXPECT_EQ(s1.robot_mode, controllers::RobotMode::kMove);
  for (std::size_t j = 0; j < 7; ++j) EXPECT_NEAR(s1.q[j], s0.q[j], 1e-3) << "joint " << j;
}

TYPED_TEST_P(ArmConformance, TimeIsStrictlyIncreasing) {
  this->start();
  controllers::TimeNs last = this->read().time;
  for (int i = 0; i < 200; ++i) {
    if (i % 3 != 0) (void)this->writeZero();  // with and without commands
    this->rig_->cycle();
    const controllers::TimeNs t = this->read().time;
    EXPECT_GT(t, last);
    last = t;
  }
}

TYPED_TEST_P(ArmConformance, TorqueDiscontinuityAbortsTheMotion) {
  this->start();
  ASSERT_TRUE(this->writeZero().ok());
  this->rig_->cycle();
  std::array<double, 7> tau{};
  tau[0] = 2.0;  // 2000 Nm/s
  EXPECT_FALSE(this->write(tau).ok());
  this->rig_->cycle();
  const controllers::ArmState s = this->read();
  EXPECT_EQ(s.robot_mode, controllers::RobotMode::kReflex);
  EXPECT_TRUE(s.last_motion_errors.test(controllers::ArmError::controller_torque_discontinuity));
}

TYPED_TEST_P(ArmConformance, ReflexRefusesUntilRecoveryEnds) {
  this->start();
  controllers::CollisionThresholds t;
  t.lower_torque.fill(1000.0);
  t.upper_torque.fill(1000.0);
  t.lower_force = {5, 5, 5, 1000, 1000, 1000};
  t.upper_force = {10, 10, 10, 1000, 1000, 1000};
  this->arm().setCollisionBehavior(t);
  int cycles = 0;
  for (; cycles < 50; ++cycles) {
    if (!this->writeZero().ok()) break;
    this->rig_->pushEndEffector({30.0, 0.0, 0.0});
    this->rig_->cycle();
    if (this->read().robot_mode == controllers::RobotMode::kReflex) break;
  }
  controllers::ArmState s = this->read();
  ASSERT_EQ(s.robot_mode, controllers::RobotMode::kReflex) << "no reflex after " << cycles;
  EXPECT_TRUE(s.last_motion_errors.test(controllers::ArmError::cartesian_reflex));
  EXPECT_TRUE(s.cartesian_collision[0]);
  EXPECT_EQ(this->writeZero().code, drivers::StatusCode::kRefused);

  ASSERT_TRUE(this->arm().requestAutomaticErrorRecovery().ok());
  int waited = 0;
  for (; waited < 5000; ++waited) {
    s = this->read();
    if (s.robot_mode != controllers::RobotMode::kAutomaticErrorRecovery) break;
    EXPECT_EQ(this->writeZero().code, drivers::StatusCode::kRefused) << waited << " ms";
    this->rig_->cycle();
  }
  EXPECT_GT(waited, 0);  // recovery takes time, and the state was readable throughout
  EXPECT_EQ(s.robot_mode, controllers::RobotMode::kIdle);
  EXPECT_FALSE(s.current_errors.any());
  EXPECT_FALSE(s.cartesian_collision[0]);  // the latch is reset by the recovery
  EXPECT_TRUE(this->writeZero().ok());
  this->rig_->cycle();
  EXPECT_EQ(this->read().robot_mode, controllers::RobotMode::kMove);
}

TYPED_TEST_P(ArmConformance, TwentyMissedCommandsAreACommunicationViolation) {
  if (this->arm().clocking() == drivers::Clocking::kSelf) {
    // A self-clocked arm asks for its command inside its own callback, which always returns
    // one: a cycle without write() resends the last torque (what FCI does with a lost packet)
    // and cannot reach the device as a missing command. Lost packets on the wire, and the
    // driver ending a motion after 20 cycles without write(), are tested per driver
    // (tests/fci_arm_test.cpp).
    GTEST_SKIP() << "a self-clocked arm always answers its callback";
  }
  this->start();
  for (int i = 0; i < 50; ++i) {
    ASSERT_TRUE(this->writeZero().ok());
    this->rig_->cycle();
  }
  EXPECT_DOUBLE_EQ(this->read().control_command_success_rate, 1.0);
  for (int i = 0; i < 19; ++i) this->rig_->cycle();
  EXPECT_EQ(this->read().robot_mode, controllers::RobotMode::kMove);
  this->rig_->cycle();  // the 20th in a row
  const controllers::ArmState s = this->read();
  EXPECT_EQ(s.robot_mode, controllers::RobotMode::kReflex);
  EXPECT_TRUE(
      s.last_motion_errors.test(controllers::ArmError::communication_constraints_violation));
  EXPECT_LT(s.control_command_success_rate, 1.0);
}

// setLoad changes what the arm's gravity compensation carries. Both rigs stand the arm upright
// (O's z up), so the weight of a point mass at the flange origin, vertical, loads no torque on
// joint 1 (vertical axis) and none on joint 7 (the flange origin lies on its axis), and some on
// the shoulder and elbow. The difference of two loads is measured (not one load against the
// mounted hand, which the suite does not know), each at the start of a motion, where tau_J is
// what the arm applies to hold still: gravity, with the load set. setLoad is sent outside a
// motion (FCI refuses it in one; the driver queues it meanwhile).
TYPED_TEST_P(ArmConformance, SetLoadChangesTheGravityCompensation) {
  this->start();
  const auto heldTorque = [this](double mass) {
    this->arm().setLoad({mass, {0.0, 0.0, 0.0}, {}});
    for (int i = 0; i < 3; ++i) this->rig_->cycle();  // a queued load goes out between loops
    for (int i = 0; i < 3; ++i) {
      EXPECT_TRUE(this->writeZero().ok());
      this->rig_->cycle();
    }
    const controllers::ArmState s = this->read();
    EXPECT_EQ(s.robot_mode, controllers::RobotMode::kMove);
    controllers::ArmCommand finish;
    finish.motion_finished = true;
    EXPECT_TRUE(this->arm().write(this->rig_->now(), finish).ok());
    for (int i = 0; i < 3; ++i) this->rig_->cycle();
    return s.tau_J;
  };
  const std::array<double, 7> light = heldTorque(1.0);
  const std::array<double, 7> heavy = heldTorque(3.0);  // 2 kg more at the flange origin
  EXPECT_NEAR(heavy[0] - light[0], 0.0, 0.02);
  EXPECT_NEAR(heavy[6] - light[6], 0.0, 0.02);
  EXPECT_GT(std::abs(heavy[1] - light[1]), 1.0);  // the shoulder lifts 19.6 N more
  EXPECT_GT(std::abs(heavy[3] - light[3]), 1.0);  // and so does the elbow
  EXPECT_THROW(this->arm().setLoad({std::nan(""), {0.0, 0.0, 0.0}, {}}), std::invalid_argument);
}

// An arm whose user stop a program can press (a simulated one) brakes, reports kUserStopped
// and refuses commands until it is released; one whose button only a person can press (a real
// Panda) refuses the request and carries on.
TYPED_TEST_P(ArmConformance, UserStopPressedOnlyWhereScriptable) {
  this->start();
  ASSERT_TRUE(this->writeZero().ok());
  this->rig_->cycle();
  const drivers::Status pressed = this->arm().pressUserStop(true);
  if (!this->arm().userStopScriptable()) {
    EXPECT_EQ(pressed.code, drivers::StatusCode::kRefused);
    EXPECT_TRUE(this->writeZero().ok());
    this->rig_->cycle();
    EXPECT_EQ(this->read().robot_mode, controllers::RobotMode::kMove);
    return;
  }
  ASSERT_TRUE(pressed.ok());
  this->rig_->cycle();
  EXPECT_EQ(this->read().robot_mode, controllers::RobotMode::kUserStopped);
  EXPECT_EQ(this->writeZero().code, drivers::StatusCode::kRefused);
  ASSERT_TRUE(this->arm().pressUserStop(false).ok());
  this->rig_->cycle();
  EXPECT_EQ(this->read().robot_mode, controllers::RobotMode::kIdle);
  EXPECT_TRUE(this->writeZero().ok());
}

REGISTER_TYPED_TEST_SUITE_P(ArmConformance, LifecycleAndRefusalsWhileInactive,
                            NonFiniteTorqueIsRefused, TorqueWithoutGravityHoldsStill,
                            TimeIsStrictlyIncreasing, TorqueDiscontinuityAbortsTheMotion,
                            ReflexRefusesUntilRecoveryEnds,
                            TwentyMissedCommandsAreACommunicationViolation,
                            UserStopPressedOnlyWhereScriptable,
                            SetLoadChangesTheGravityCompensation);

}  // namespace hil::test
