// The FCI driver against the libfranka stand-in: URI parsing; RobotState -> ArmState mapping
// with values worked out by hand; the self-clocked loop (dt, motion start and end); the reflex
// -> ControlException -> recovery -> restart path; lost packets; the driver's own 20-cycle
// rule; collision thresholds queued while a motion runs; a robot that does not answer.
#include <gtest/gtest.h>

#include <cstring>
#include <iostream>

#include "controllers/pose_math.hpp"
#include "drivers/fci/fci_mapping.hpp"
#include "drivers/fci/fci_uri.hpp"
#include "tests/support/fci_rig.hpp"

namespace hil::test {

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(ArmConformance);  // fci_rig.hpp brings the suite

namespace {

using controllers::ArmCommand;
using controllers::ArmError;
using controllers::ArmState;
using controllers::RobotMode;
using controllers::Vector3d;
using drivers::StatusCode;
using drivers::fci::parseFciUri;

// ---- URI ------------------------------------------------------------------------------------

TEST(FciUri, HostAndDefaults) {
  const auto p = parseFciUri("fci://172.16.0.2");
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_EQ(p.endpoint.host, "172.16.0.2");
  EXPECT_TRUE(p.endpoint.realtime_enforce);
  EXPECT_FALSE(p.endpoint.limit_rate);
  EXPECT_EQ(p.endpoint.cutoff_hz, 1000.0);
  EXPECT_TRUE(parseFciUri("fci://panda-left.lab/").ok);
}

TEST(FciUri, Options) {
  const auto p = parseFciUri("fci://robot?realtime=ignore&limit_rate=on&cutoff_hz=100");
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_EQ(p.endpoint.host, "robot");
  EXPECT_FALSE(p.endpoint.realtime_enforce);
  EXPECT_TRUE(p.endpoint.limit_rate);
  EXPECT_EQ(p.endpoint.cutoff_hz, 100.0);
}

TEST(FciUri, RejectionsSayWhy) {
  auto error = [](const char* uri) { return parseFciUri(uri).error; };
  EXPECT_NE(error("hexe://172.16.0.2").find("expected fci://HOST"), std::string::npos);
  EXPECT_NE(error("fci://").find("missing host"), std::string::npos);
  EXPECT_NE(error("fci://172.16.0.2:1337").find("fixed ports"), std::string::npos);
  EXPECT_NE(error("fci://a/b").find("unexpected path"), std::string::npos);
  EXPECT_NE(error("fci://a_b").find("invalid character"), std::string::npos);
  EXPECT_NE(error("fci://a?realtime=maybe").find("enforce or ignore"), std::string::npos);
  EXPECT_NE(error("fci://a?cutoff_hz=5").find("10..1000"), std::string::npos);
  EXPECT_NE(error("fci://a?cutoff_hz=1001").find("10..1000"), std::string::npos);
  EXPECT_NE(error("fci://a?limit_rate=on&limit_rate=off").find("twice"), std::string::npos);
  EXPECT_NE(error("fci://a?speed=1").find("unknown query key 'speed'"), std::string::npos);
  EXPECT_NE(error("fci://a?").find("empty query"), std::string::npos);
}

// ---- mapping --------------------------------------------------------------------------------

TEST(FciMapping, RobotStateFieldByField) {
  franka::RobotState s;
  for (std::size_t j = 0; j < 7; ++j) {
    const double k = static_cast<double>(j + 1);
    s.q[j] = 0.1 * k;         // 0.1 .. 0.7 rad
    s.dq[j] = -0.01 * k;      // rad/s
    s.tau_J[j] = 10.0 + k;    // Nm
    s.dtau_J[j] = 100.0 * k;  // Nm/s
    s.tau_J_d[j] = -k;        // Nm
    s.tau_ext_hat_filtered[j] = 0.5 * k;
  }
  // EE rotated +90 degrees about z of O, at (0.3, -0.2, 0.5) m. Column-major: column 0 is the
  // image of x (0, 1, 0), column 1 the image of y (-1, 0, 0), column 3 the translation.
  s.O_T_EE = {0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1, 0, 0.3, -0.2, 0.5, 1};
  s.O_F_ext_hat_K = {1, 2, 3, 0.1, 0.2, 0.3};
  s.K_F_ext_hat_K = {2, -1, 3, 0.2, -0.1, 0.3};
  s.joint_contact[2] = 1.0;        // contact level 1 on joint 3
  s.cartesian_collision[0] = 2.0;  // a level, not a bool: non-zero counts
  std::array<bool, 41> last{};
  last[6] = true;  // joint_reflex is libfranka's 7th flag
  std::array<bool, 41> current{};
  current[31] = true;  // communication_constraints_violation, the 32nd
  s.last_motion_errors = franka::Errors(last);
  s.current_errors = franka::Errors(current);
  s.control_command_success_rate = 0.95;
  s.robot_mode = franka::RobotMode::kReflex;
  s.time = franka::Duration(1234);  // ms

  ArmState a;
  a.joint_collision[4] = true;  // stale values must be overwritten
  drivers::fci::toArmState(s, a);
  EXPECT_DOUBLE_EQ(a.q[0], 0.1);
  EXPECT_DOUBLE_EQ(a.q[6], 0.7);
  EXPECT_DOUBLE_EQ(a.dq[3], -0.04);
  EXPECT_DOUBLE_EQ(a.tau_J[6], 17.0);
  EXPECT_DOUBLE_EQ(a.dtau_J[1], 200.0);
  EXPECT_DOUBLE_EQ(a.tau_J_d[4], -5.0);
  EXPECT_DOUBLE_EQ(a.tau_ext_hat_filtered[5], 3.0);
  EXPECT_EQ(a.O_T_EE[1], 1.0);    // R(1,0)
  EXPECT_EQ(a.O_T_EE[4], -1.0);   // R(0,1)
  EXPECT_EQ(a.O_T_EE[12], 0.3);   // x
  EXPECT_EQ(a.O_T_EE[13], -0.2);  // y
  EXPECT_EQ(a.O_T_EE[14], 0.5);   // z
  EXPECT_EQ(a.O_T_EE[15], 1.0);
  EXPECT_EQ(a.O_F_ext_hat_K[2], 3.0);
  EXPECT_EQ(a.K_F_ext_hat_K[1], -1.0);
  for (std::size_t j = 0; j < 7; ++j) EXPECT_EQ(a.joint_contact[j], j == 2) << j;
  for (std::size_t j = 0; j < 7; ++j) EXPECT_FALSE(a.joint_collision[j]) << j;
  EXPECT_TRUE(a.cartesian_collision[0]);
  EXPECT_FALSE(a.cartesian_collision[1]);
  EXPECT_TRUE(a.last_motion_errors.test(ArmError::joint_reflex));
  EXPECT_EQ(a.last_motion_errors.count(), 1u);
  EXPECT_TRUE(a.current_errors.test(ArmError::communication_constraints_violation));
  EXPECT_EQ(a.current_errors.count(), 1u);
  EXPECT_DOUBLE_EQ(a.control_command_success_rate, 0.95);
  EXPECT_EQ(a.robot_mode, RobotMode::kReflex);
  EXPECT_EQ(a.time, 1'234'000'000);
}

TEST(FciMapping, ErrorFlagsByNameAtLibfrankasPositions) {
  // Positions in libfranka 0.9.2's Errors array, counted by hand from errors.h's list.
  struct Case {
    std::size_t index;
    ArmError flag;
  };
  const Case cases[] = {{0, ArmError::joint_position_limits_violation},
                        {3, ArmError::joint_velocity_violation},
                        {7, ArmError::cartesian_reflex},
                        {29, ArmError::controller_torque_discontinuity},
                        {34, ArmError::tau_j_range_violation},
                        {40, ArmError::base_acceleration_invalid_reading}};
  for (const Case& c : cases) {
    std::array<bool, 41> flags{};
    flags[c.index] = true;
    const franka::Errors errors(flags);
    controllers::ArmErrors mapped;
    drivers::fci::toArmErrors(errors, mapped);
    EXPECT_TRUE(mapped.test(c.flag)) << c.index;
    EXPECT_EQ(mapped.count(), 1u) << c.index;
  }
  std::array<bool, 41> flags{};
  flags[6] = true;
  const franka::Errors errors(flags);
  EXPECT_TRUE(errors.joint_reflex);  // the stand-in's binding, against the hand count
  EXPECT_FALSE(errors.cartesian_reflex);
  EXPECT_EQ(std::string(errors), "[joint_reflex]");
}

TEST(FciMapping, EveryRobotModeByName) {
  using F = franka::RobotMode;
  EXPECT_EQ(drivers::fci::toRobotMode(F::kOther), RobotMode::kOther);
  EXPECT_EQ(drivers::fci::toRobotMode(F::kIdle), RobotMode::kIdle);
  EXPECT_EQ(drivers::fci::toRobotMode(F::kMove), RobotMode::kMove);
  EXPECT_EQ(drivers::fci::toRobotMode(F::kGuiding), RobotMode::kGuiding);
  EXPECT_EQ(drivers::fci::toRobotMode(F::kReflex), RobotMode::kReflex);
  EXPECT_EQ(drivers::fci::toRobotMode(F::kUserStopped), RobotMode::kUserStopped);
  EXPECT_EQ(drivers::fci::toRobotMode(F::kAutomaticErrorRecovery),
            RobotMode::kAutomaticErrorRecovery);
}

// ---- the loop -------------------------------------------------------------------------------

struct Started {
  explicit Started(std::string uri = std::string("fci://") + FciArmRig::kAddress) : rig(uri) {
    rig.arm().configure();
    rig.arm().activate();
  }
  ArmState read() {
    ArmState s;
    last_read = rig.arm().read(rig.now(), s);
    return s;
  }
  drivers::Status write(std::array<double, 7> tau = {}, bool finished = false) {
    ArmCommand c;
    c.tau_J = tau;
    c.motion_finished = finished;
    return rig.arm().write(rig.now(), c);
  }
  FciArmRig rig;
  drivers::Status last_read;
};

TEST(FciArm, SelfClockedAndDtFromTheDevicesClock) {
  Started b;
  EXPECT_EQ(b.rig.arm().clocking(), drivers::Clocking::kSelf);
  b.rig.cycle();  // the loop starts: its first cycle has dt 0
  EXPECT_EQ(b.rig.last_dt_, 0);
  const TimeNs t0 = b.read().time;
  b.rig.cycle();
  EXPECT_EQ(b.rig.last_dt_, 1'000'000);
  EXPECT_EQ(b.read().time, t0 + 1'000'000);
  EXPECT_EQ(b.read().robot_mode, RobotMode::kIdle);  // no write yet: reading, not moving
  EXPECT_EQ(b.rig.fci().diagnostics().control_loops, 0u);
  ASSERT_TRUE(b.write().ok());
  b.rig.cycle();  // the motion starts (one cycle for the Move command, then the callback)
  EXPECT_EQ(b.read().robot_mode, RobotMode::kMove);
  // dt runs on across read() -> control(): the Move command took the one packet between.
  EXPECT_EQ(b.rig.last_dt_, 1'000'000);
  EXPECT_EQ(b.read().time, t0 + 2'000'000);
  EXPECT_EQ(b.rig.fci().diagnostics().control_loops, 1u);
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(b.write().ok());
    b.rig.cycle();
    EXPECT_EQ(b.rig.last_dt_, 1'000'000);
  }
}

TEST(FciArm, TheCommandedTorqueReachesTheArm) {
  Started b;
  b.rig.cycle();
  ASSERT_TRUE(b.write().ok());
  b.rig.cycle();
  // Ramp joint 1 to 0.5 Nm at 0.1 Nm per cycle (100 Nm/s), then hold: tau_J_d echoes it.
  std::array<double, 7> tau{};
  for (int i = 1; i <= 5; ++i) {
    tau[0] = 0.1 * i;
    ASSERT_TRUE(b.write(tau).ok());
    b.rig.cycle();
  }
  EXPECT_NEAR(b.read().tau_J_d[0], 0.5, 1e-12);
  EXPECT_EQ(b.read().robot_mode, RobotMode::kMove);
}

TEST(FciArm, TheRobotsOwnModelAtTheNewestState) {
  // franka::Model through the driver: the zero Jacobian's linear rows times dq must be the
  // flange's velocity, which the test takes by central differences of O_T_EE from three
  // consecutive states (the simulated arm's Bullet kinematics, not the model); the Coriolis
  // vector vanishes at rest (quadratic in dq) and is the model's C(q, dq) dq while moving.
  Started b;
  b.rig.cycle();
  controllers::Vector7d c;
  controllers::Jacobian O_J_EE;
  ASSERT_TRUE(b.rig.fci().robotModel(c, O_J_EE));
  EXPECT_LT(c.norm(), 1e-9) << "at rest";
  ASSERT_TRUE(b.write().ok());
  b.rig.cycle();
  // 1 Nm on joints 1 and 4 beyond gravity, ramped at 100 Nm/s: the arm swings.
  std::array<double, 7> tau{};
  for (int i = 1; i <= 10; ++i) {
    tau[0] = tau[3] = 0.1 * i;
    ASSERT_TRUE(b.write(tau).ok());
    b.rig.cycle();
  }
  for (int i = 0; i < 150; ++i) {
    ASSERT_TRUE(b.write(tau).ok());
    b.rig.cycle();
  }
  auto flange = [](const ArmState& s) {
    return Vector3d(s.O_T_EE[12], s.O_T_EE[13], s.O_T_EE[14]);
  };
  const Vector3d p_before = flange(b.read());
  ASSERT_TRUE(b.write(tau).ok());
  b.rig.cycle();
  const ArmState now = b.read();
  ASSERT_TRUE(b.rig.fci().robotModel(c, O_J_EE));
  ASSERT_TRUE(b.write(tau).ok());
  b.rig.cycle();
  const Vector3d p_after = flange(b.read());
  const Vector3d v_fd = (p_after - p_before) / 2e-3;
  const Vector3d v_model = O_J_EE.topRows<3>() * controllers::toVector(now.dq);
  ASSERT_GT(v_fd.norm(), 0.01) << "the arm should be moving";
  EXPECT_LT((v_model - v_fd).norm(), 0.02 * v_fd.norm())
      << "J dq " << v_model.transpose() << " vs finite differences " << v_fd.transpose();
  controllers::Vector7d c_expected;
  const controllers::ArmModel& model = *b.rig.simArm().model();
  controllers::ArmData data = model.makeData();
  model.coriolis(data, controllers::toVector(now.q), controllers::toVector(now.dq), c_expected);
  EXPECT_GT(c.norm(), 1e-6);
  EXPECT_LT((c - c_expected).norm(), 1e-12);
}

TEST(FciArm, DeactivateAndMotionFinishedEndTheMotion) {
  Started b;
  b.rig.cycle();
  ASSERT_TRUE(b.write().ok());
  b.rig.cycle();
  ASSERT_TRUE(b.write({}, /*finished=*/true).ok());
  b.rig.cycle();
  b.rig.cycle();
  EXPECT_EQ(b.read().robot_mode, RobotMode::kIdle);
  ASSERT_TRUE(b.write().ok());  // a new motion
  b.rig.cycle();
  EXPECT_EQ(b.read().robot_mode, RobotMode::kMove);
  EXPECT_EQ(b.rig.fci().diagnostics().control_loops, 2u);
  b.rig.arm().deactivate();
  b.rig.cycle();
  b.rig.cycle();
  EXPECT_EQ(b.read().robot_mode, RobotMode::kIdle);
  EXPECT_EQ(b.write().code, StatusCode::kRefused);
}

TEST(FciArm, ReflexThenRecoveryThenRestart) {
  Started b;
  controllers::CollisionThresholds t;
  t.lower_torque.fill(1000.0);
  t.upper_torque.fill(1000.0);
  t.lower_force = {5, 5, 5, 1000, 1000, 1000};
  t.upper_force = {10, 10, 10, 1000, 1000, 1000};
  b.rig.arm().setCollisionBehavior(t);  // no loop yet: sent at once
  EXPECT_EQ(b.rig.simArm().config().thresholds.upper_force[0], 10.0);
  b.rig.cycle();
  int cycles = 0;
  for (; cycles < 100 && b.read().robot_mode != RobotMode::kReflex; ++cycles) {
    (void)b.write();
    b.rig.pushEndEffector({0.0, 30.0, 0.0});
    b.rig.cycle();
  }
  ArmState s = b.read();
  ASSERT_EQ(s.robot_mode, RobotMode::kReflex) << "no reflex after " << cycles << " cycles";
  EXPECT_TRUE(s.last_motion_errors.test(ArmError::cartesian_reflex));
  EXPECT_TRUE(s.cartesian_collision[1]);
  const drivers::fci::FciDiagnostics& d = b.rig.fci().diagnostics();
  EXPECT_EQ(d.aborted_motions, 1u);
  EXPECT_NE(std::strstr(b.rig.fci().lastException(), "cartesian_reflex"), nullptr)
      << b.rig.fci().lastException();
  EXPECT_EQ(b.write().code, StatusCode::kRefused);
  // Nothing recovers by itself.
  for (int i = 0; i < 50; ++i) b.rig.cycle();
  EXPECT_EQ(b.read().robot_mode, RobotMode::kReflex);

  ASSERT_TRUE(b.rig.arm().requestAutomaticErrorRecovery().ok());
  EXPECT_EQ(b.read().robot_mode, RobotMode::kAutomaticErrorRecovery);
  EXPECT_EQ(b.write().code, StatusCode::kRefused);
  const TimeNs before = b.read().time;
  b.rig.cycle();  // the loop leaves read(), runs the (blocking) recovery, reads again
  s = b.read();
  EXPECT_EQ(s.robot_mode, RobotMode::kIdle);
  EXPECT_FALSE(s.current_errors.any());
  EXPECT_FALSE(s.cartesian_collision[1]);
  EXPECT_GE(s.time - before, 300'000'000);  // the simulated recovery takes 0.3 s at rest
  EXPECT_EQ(d.recoveries, 1u);
  ASSERT_TRUE(b.write().ok());
  b.rig.cycle();
  EXPECT_EQ(b.read().robot_mode, RobotMode::kMove);
  EXPECT_EQ(d.control_loops, 2u);
  for (int i = 0; i < 100; ++i) {
    ASSERT_TRUE(b.write().ok());
    b.rig.cycle();
  }
  EXPECT_EQ(b.read().robot_mode, RobotMode::kMove);
}

TEST(FciArm, TwentyLostPacketsAbortWithCommunicationConstraintsViolation) {
  Started b;
  b.rig.cycle();
  for (int i = 0; i < 30; ++i) {
    ASSERT_TRUE(b.write().ok());
    b.rig.cycle();
  }
  b.rig.robot().loseCommands(19);  // FCI reuses the last torque 19 times: the motion goes on
  for (int i = 0; i < 25; ++i) {
    ASSERT_TRUE(b.write().ok());
    b.rig.cycle();
  }
  ArmState s = b.read();
  EXPECT_EQ(s.robot_mode, RobotMode::kMove);
  EXPECT_LT(s.control_command_success_rate, 1.0);
  b.rig.robot().loseCommands(20);
  for (int i = 0; i < 22 && b.read().robot_mode == RobotMode::kMove; ++i) {
    (void)b.write();
    b.rig.cycle();
  }
  s = b.read();
  EXPECT_EQ(s.robot_mode, RobotMode::kReflex);
  EXPECT_TRUE(s.last_motion_errors.test(ArmError::communication_constraints_violation));
  EXPECT_EQ(b.rig.fci().diagnostics().aborted_motions, 1u);
}

TEST(FciArm, TwentyCyclesWithoutWriteEndTheMotionAndReadSaysSo) {
  Started b;
  b.rig.cycle();
  ASSERT_TRUE(b.write().ok());
  b.rig.cycle();
  for (int i = 0; i < 19; ++i) b.rig.cycle();  // the torque is resent; still moving
  EXPECT_EQ(b.read().robot_mode, RobotMode::kMove);
  EXPECT_TRUE(b.last_read.ok());
  EXPECT_EQ(b.rig.fci().diagnostics().commands_resent, 19u);
  b.rig.cycle();  // the 20th: the driver returns MotionFinished
  b.rig.cycle();
  const ArmState s = b.read();
  EXPECT_EQ(b.last_read.code, StatusCode::kFault);
  EXPECT_EQ(s.robot_mode, RobotMode::kIdle);  // ended, not aborted: no errors
  EXPECT_FALSE(s.last_motion_errors.any());
  ASSERT_TRUE(b.write().ok());  // a write clears the fault and starts a new motion
  b.rig.cycle();
  (void)b.read();
  EXPECT_TRUE(b.last_read.ok());
  EXPECT_EQ(b.read().robot_mode, RobotMode::kMove);
}

TEST(FciArm, ATooFastTorqueIsSentAndReportedBeforeTheRobotAborts) {
  Started b;
  b.rig.cycle();
  ASSERT_TRUE(b.write().ok());
  b.rig.cycle();
  std::array<double, 7> tau{};
  tau[3] = 1.5;  // 1500 Nm/s
  EXPECT_EQ(b.write(tau).code, StatusCode::kFault);
  b.rig.cycle();
  const ArmState s = b.read();
  EXPECT_EQ(s.robot_mode, RobotMode::kReflex);
  EXPECT_TRUE(s.last_motion_errors.test(ArmError::controller_torque_discontinuity));
}

TEST(FciArm, LibfrankasLimiterWhenTheUriAsksForIt) {
  Started b(std::string("fci://") + FciArmRig::kAddress + "?limit_rate=on");
  b.rig.cycle();
  ASSERT_TRUE(b.write().ok());
  b.rig.cycle();
  std::array<double, 7> tau{};
  tau[3] = 1.5;
  EXPECT_TRUE(b.write(tau).ok());  // the limiter takes it to 1 Nm per cycle
  b.rig.cycle();
  EXPECT_EQ(b.read().robot_mode, RobotMode::kMove);
  EXPECT_NEAR(b.read().tau_J_d[3], 1.0, 1e-6);
  ASSERT_TRUE(b.write(tau).ok());
  b.rig.cycle();
  EXPECT_NEAR(b.read().tau_J_d[3], 1.5, 1e-12);
}

TEST(FciArm, ThresholdsWhileMovingAreSentWhenTheMotionEnds) {
  Started b;
  b.rig.cycle();
  ASSERT_TRUE(b.write().ok());
  b.rig.cycle();
  controllers::CollisionThresholds t;
  t.upper_force = {40, 40, 40, 30, 30, 30};
  t.lower_force = {30, 30, 30, 25, 25, 25};
  b.rig.arm().setCollisionBehavior(t);  // FCI would refuse it now: queued
  ASSERT_TRUE(b.write().ok());
  b.rig.cycle();
  EXPECT_EQ(b.rig.simArm().config().thresholds.upper_force[0], 20.0);  // libfranka's default
  ASSERT_TRUE(b.write({}, true).ok());
  b.rig.cycle();
  b.rig.cycle();
  EXPECT_EQ(b.rig.simArm().config().thresholds.upper_force[0], 40.0);
  EXPECT_THROW(b.rig.arm().setCollisionBehavior([] {
    controllers::CollisionThresholds bad;
    bad.lower_torque[2] = 50.0;  // above its upper threshold
    return bad;
  }()),
               std::invalid_argument);
}

TEST(FciArm, ARobotThatDoesNotAnswerIsAConfigurationError) {
  FciArmRig rig("fci://172.16.0.99");
  try {
    rig.arm().configure();
    FAIL() << "configure() succeeded";
  } catch (const drivers::ConfigurationError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot connect to the robot at 172.16.0.99"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(rig.arm().lifecycle(), drivers::Lifecycle::kUnconfigured);
  EXPECT_THROW(drivers::fci::FciArm("x", {"fci://a:1", {}}), drivers::ConfigurationError);
}

TEST(FciArm, CallbackTime) {
  Started b;
  b.rig.cycle();
  for (int i = 0; i < 2000; ++i) {
    (void)b.write();
    b.rig.cycle();
  }
  const drivers::fci::FciDiagnostics& d = b.rig.fci().diagnostics();
  ASSERT_GT(d.cycles, 2000u);
  // The figure includes the rig's hand-over to the test thread (two condition-variable
  // wake-ups), so it bounds the driver's own share from above. Reported, not judged.
  std::cout << "[ figures  ] callback incl. sink: mean "
            << d.callback_ns_total / static_cast<std::int64_t>(d.cycles) << " ns, max "
            << d.callback_ns_max << " ns over " << d.cycles << " cycles\n";
}

}  // namespace
}  // namespace hil::test
