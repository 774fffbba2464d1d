// The lifecycle and real-time boundary that every driver inherits from drivers/device.hpp.
// The device here is a test double of the *base class's* users: it records which hooks ran.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "drivers/arm.hpp"
#include "drivers/hand.hpp"

namespace hil::drivers {
namespace {

class RecordingArm final : public Arm {
 public:
  RecordingArm() : Arm("test/arm") {}
  bool fail_configure = false;
  bool throw_in_read = false;
  int configured = 0, activated = 0, deactivated = 0, shut = 0, writes = 0;
  ArmCommand held;  // what the "device" would apply

  Status requestAutomaticErrorRecovery() noexcept override { return Status::Ok(); }
  void setCollisionBehavior(const CollisionThresholds&) override {}
  void setLoad(const ArmLoad&) override {}

 protected:
  void onConfigure() override {
    if (fail_configure) throw std::runtime_error("no route to 172.16.0.2");
    ++configured;
  }
  void onActivate() override {
    held = ArmCommand{};  // re-synchronise: zero torque = hold under gravity compensation
    ++activated;
  }
  void onDeactivate() noexcept override { ++deactivated; }
  void onShutdown() noexcept override { ++shut; }
  Status doRead(TimeNs now, ArmState& s) override {
    if (throw_in_read) throw std::runtime_error("boom");
    s.time = now;
    return Status::Ok();
  }
  Status doWrite(TimeNs, const ArmCommand& c) override {
    held = c;
    ++writes;
    return Status::Ok();
  }
};

TEST(DeviceLifecycle, WalksTheStateMachine) {
  RecordingArm arm;
  ArmState state;
  EXPECT_EQ(arm.lifecycle(), Lifecycle::kUnconfigured);
  EXPECT_EQ(arm.read(0, state).code, StatusCode::kRefused);  // nothing to read yet
  arm.configure();
  EXPECT_EQ(arm.lifecycle(), Lifecycle::kInactive);
  EXPECT_TRUE(arm.read(1000, state).ok());  // inactive: readable
  EXPECT_EQ(state.time, 1000);
  ArmCommand cmd;
  cmd.tau_J[0] = 1.0;
  const Status refused = arm.write(1000, cmd);
  EXPECT_EQ(refused.code, StatusCode::kRefused);  // inactive: no commands
  EXPECT_STREQ(refused.reason, kRefusedInactive);
  EXPECT_EQ(arm.writes, 0);
  arm.activate();
  EXPECT_TRUE(arm.write(2000, cmd).ok());
  EXPECT_EQ(arm.writes, 1);
  arm.deactivate();
  EXPECT_EQ(arm.lifecycle(), Lifecycle::kInactive);
  EXPECT_FALSE(arm.write(3000, cmd).ok());
  arm.activate();  // re-activation re-synchronises the held command
  EXPECT_EQ(arm.held.tau_J[0], 0.0);
  arm.shutdown();
  EXPECT_EQ(arm.lifecycle(), Lifecycle::kFinalized);
  EXPECT_EQ(arm.deactivated, 2);
  EXPECT_EQ(arm.shut, 1);
  EXPECT_EQ(arm.read(4000, state).code, StatusCode::kRefused);
}

TEST(DeviceLifecycle, FailedConfigureNamesTheDeviceAndStaysUnconfigured) {
  RecordingArm arm;
  arm.fail_configure = true;
  try {
    arm.configure();
    FAIL() << "configure() should have thrown";
  } catch (const ConfigurationError& e) {
    EXPECT_NE(std::string(e.what()).find("test/arm"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("172.16.0.2"), std::string::npos) << e.what();
  }
  EXPECT_EQ(arm.lifecycle(), Lifecycle::kUnconfigured);
  EXPECT_THROW(arm.activate(), ConfigurationError);  // wrong state, named
}

TEST(DeviceLifecycle, ExceptionsNeverEscapeTheRealTimeCalls) {
  RecordingArm arm;
  arm.configure();
  arm.throw_in_read = true;
  ArmState state;
  Status s = arm.read(0, state);  // noexcept: would terminate if it escaped
  EXPECT_EQ(s.code, StatusCode::kFault);
  EXPECT_STREQ(s.reason, kFaultException);
}

TEST(DeviceLifecycle, ArmRefusesNonFiniteTorque) {
  RecordingArm arm;
  arm.configure();
  arm.activate();
  ArmCommand cmd;
  cmd.tau_J[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(arm.write(0, cmd).code, StatusCode::kRefused);
  cmd.tau_J[3] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(arm.write(0, cmd).code, StatusCode::kRefused);
  EXPECT_EQ(arm.writes, 0);
}

class TwoChannelHand final : public Hand {
 public:
  TwoChannelHand() : Hand("test/hand") {}
  std::size_t channelCount() const noexcept override { return 2; }
  HandChannelInfo channel(std::size_t i) const noexcept override {
    return {i == 0 ? "a" : "b", i == 0 ? 1.0 : 0.5, 0.3};
  }
  int writes = 0;

 protected:
  void onConfigure() override {}
  void onActivate() override {}
  Status doRead(TimeNs, HandState&) override { return Status::Ok(); }
  Status doWrite(TimeNs, const HandCommand&) override {
    ++writes;
    return Status::Ok();
  }
};

TEST(DeviceLifecycle, HandRefusesOutOfRangeTargetsWhole) {
  TwoChannelHand hand;
  hand.configure();
  hand.activate();
  HandCommand cmd;
  cmd.position_d = {1.0, 0.5};
  EXPECT_TRUE(hand.write(0, cmd).ok());  // both at their upper ends: in range
  cmd.position_d = {0.2, 0.51};
  EXPECT_EQ(hand.write(0, cmd).code, StatusCode::kRefused);
  cmd.position_d = {-0.01, 0.1};
  EXPECT_EQ(hand.write(0, cmd).code, StatusCode::kRefused);
  cmd.position_d = {std::nan(""), 0.1};
  EXPECT_EQ(hand.write(0, cmd).code, StatusCode::kRefused);
  EXPECT_EQ(hand.writes, 1);
}

}  // namespace
}  // namespace hil::drivers
