// The hand conformance suite: the contract of drivers/hand.hpp that every implementation keeps,
// typed over a rig factory, so the SVH driver against its emulator and (later) the Bullet hands
// run the same tests.
//
// A factory is a type F with
//     static std::unique_ptr<hil::test::HandRig> make();
// returning a rig around an *unconfigured* hand. Instantiate with
//     using Factories = ::testing::Types<MyFactory>;
//     INSTANTIATE_TYPED_TEST_SUITE_P(MyHand, HandConformance, Factories);
//
// The contract checked:
//   - read() is refused before configure() and after shutdown(); write() is refused until
//     activate() and after deactivate(); configure() leaves the hand readable (Ok) and homed,
//     with channel_count == channelCount();
//   - channel(i) describes every channel (a name, position_max > 0, current_limit > 0);
//   - a target outside [0, position_max] of any channel (or NaN) is refused whole;
//   - commanded positions inside the range are reached within the rig's tolerance and settle
//     time, on every channel;
//   - motor currents are reported: within +-current_limit (plus the rig's margin), and not all
//     zero while the channels move;
//   - activate() holds the measured position (no jump to an old set point);
//   - once cut off, read() reports kDisconnected within 100 ms (plus the rig's slack).
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>

#include "drivers/hand.hpp"

namespace hil::test {

/// What the suite needs from a bench around one hand.
class HandRig {
 public:
  virtual ~HandRig() = default;
  /// The hand under test (unconfigured when the rig is made).
  virtual drivers::Hand& hand() = 0;
  /// The clock read()/write() are called with [ns].
  virtual controllers::TimeNs now() = 0;
  /// Lets `dt` [ns] of the hand's time pass: sleeps for a real device, steps physics in
  /// simulation.
  virtual void advance(controllers::TimeNs dt) = 0;
  /// Position tolerance once settled [rad].
  virtual double tolerance() const { return 1e-3; }
  /// Time for a move across a channel's whole range to settle [ns].
  virtual controllers::TimeNs settleTime() const = 0;
  /// Allowed excess of |current| over the channel's current_limit [A] (sensor noise).
  virtual double currentMargin() const { return 0.0; }
  /// Cuts the hand off (cable pulled, emulator gone).
  virtual void disconnect() = 0;
  /// Extra time the rig's scheduling may add to the 100 ms timeout [ns].
  virtual controllers::TimeNs slack() const { return 20'000'000; }
};

inline constexpr controllers::TimeNs kHandMs = 1'000'000;
inline constexpr controllers::TimeNs kHandDisconnectWithin = 100 * kHandMs;

template <typename Factory>
class HandConformance : public ::testing::Test {
 protected:
  void SetUp() override { rig_ = Factory::make(); }

  drivers::Hand& hand() { return rig_->hand(); }

  void start() {
    hand().configure();
    hand().activate();
    ASSERT_TRUE(hand().read(rig_->now(), state_).ok());
  }

  /// One cycle: write (when active) then read, then 1 ms passes. Returns read's status.
  drivers::Status cycle(const controllers::HandCommand& cmd) {
    if (hand().active()) (void)hand().write(rig_->now(), cmd);
    const drivers::Status s = hand().read(rig_->now(), state_);
    rig_->advance(kHandMs);
    return s;
  }

  /// The command that holds the last measured position.
  controllers::HandCommand holdCommand() const {
    controllers::HandCommand cmd;
    for (std::size_t i = 0; i < controllers::kMaxHandChannels; ++i) {
      cmd.position_d[i] = state_.position[i];
    }
    return cmd;
  }

  /// Cycles until every channel is within tolerance of cmd or settleTime passes.
  bool reach(const controllers::HandCommand& cmd) {
    const controllers::TimeNs t0 = rig_->now();
    while (rig_->now() - t0 <= rig_->settleTime()) {
      if (!cycle(cmd).ok()) return false;
      bool all = true;
      for (std::size_t i = 0; i < hand().channelCount(); ++i) {
        all = all && std::fabs(state_.position[i] - cmd.position_d[i]) <= rig_->tolerance();
      }
      if (all) return true;
    }
    return false;
  }

  std::unique_ptr<HandRig> rig_;
  controllers::HandState state_;
};

TYPED_TEST_SUITE_P(HandConformance);

TYPED_TEST_P(HandConformance, Lifecycle) {
  controllers::HandState s;
  controllers::HandCommand cmd;
  EXPECT_EQ(this->hand().read(this->rig_->now(), s).code, drivers::StatusCode::kRefused);
  EXPECT_EQ(this->hand().write(this->rig_->now(), cmd).code, drivers::StatusCode::kRefused);
  this->hand().configure();
  EXPECT_EQ(this->hand().lifecycle(), drivers::Lifecycle::kInactive);
  EXPECT_TRUE(this->hand().read(this->rig_->now(), s).ok());
  EXPECT_TRUE(s.homed);
  EXPECT_EQ(s.channel_count, this->hand().channelCount());
  EXPECT_EQ(this->hand().write(this->rig_->now(), cmd).code, drivers::StatusCode::kRefused);
  this->hand().activate();
  EXPECT_EQ(this->hand().lifecycle(), drivers::Lifecycle::kActive);
  this->state_ = s;
  EXPECT_TRUE(this->hand().write(this->rig_->now(), this->holdCommand()).ok());
  this->hand().deactivate();
  EXPECT_EQ(this->hand().write(this->rig_->now(), cmd).code, drivers::StatusCode::kRefused);
  this->hand().activate();
  EXPECT_TRUE(this->cycle(this->holdCommand()).ok());
  this->hand().shutdown();
  EXPECT_EQ(this->hand().lifecycle(), drivers::Lifecycle::kFinalized);
  EXPECT_EQ(this->hand().read(this->rig_->now(), s).code, drivers::StatusCode::kRefused);
}

TYPED_TEST_P(HandConformance, ChannelsAreDescribed) {
  ASSERT_GT(this->hand().channelCount(), 0u);
  ASSERT_LE(this->hand().channelCount(), controllers::kMaxHandChannels);
  for (std::size_t i = 0; i < this->hand().channelCount(); ++i) {
    const drivers::HandChannelInfo c = this->hand().channel(i);
    EXPECT_FALSE(c.name.empty()) << i;
    EXPECT_GT(c.position_max, 0.0) << i;
    EXPECT_GT(c.current_limit, 0.0) << i;
  }
}

TYPED_TEST_P(HandConformance, RefusesOutOfRangeTargetsWhole) {
  this->start();
  const controllers::HandCommand hold = this->holdCommand();
  for (std::size_t i = 0; i < this->hand().channelCount(); ++i) {
    const double max = this->hand().channel(i).position_max;
    for (const double bad : {-1e-3, max + 1e-3, std::numeric_limits<double>::quiet_NaN()}) {
      controllers::HandCommand cmd = hold;
      cmd.position_d[i] = bad;
      EXPECT_EQ(this->hand().write(this->rig_->now(), cmd).code, drivers::StatusCode::kRefused)
          << "channel " << i << " target " << bad;
    }
  }
  // The ends themselves are accepted.
  controllers::HandCommand ends = hold;
  for (std::size_t i = 0; i < this->hand().channelCount(); ++i) {
    ends.position_d[i] = i % 2 == 0 ? 0.0 : this->hand().channel(i).position_max;
  }
  EXPECT_TRUE(this->hand().write(this->rig_->now(), ends).ok());
}

TYPED_TEST_P(HandConformance, ReachesCommandedPositions) {
  this->start();
  for (const double fraction : {0.5, 0.2, 0.9}) {
    controllers::HandCommand cmd;
    for (std::size_t i = 0; i < this->hand().channelCount(); ++i) {
      cmd.position_d[i] = fraction * this->hand().channel(i).position_max;
    }
    EXPECT_TRUE(this->reach(cmd)) << "fraction " << fraction;
    for (std::size_t i = 0; i < this->hand().channelCount(); ++i) {
      EXPECT_NEAR(this->state_.position[i], cmd.position_d[i], this->rig_->tolerance())
          << "channel " << i << " fraction " << fraction;
    }
  }
}

TYPED_TEST_P(HandConformance, ReportsCurrentsWithinLimits) {
  this->start();
  controllers::HandCommand cmd;
  for (std::size_t i = 0; i < this->hand().channelCount(); ++i) {
    cmd.position_d[i] = 0.8 * this->hand().channel(i).position_max;
  }
  bool any_nonzero = false;
  const controllers::TimeNs t0 = this->rig_->now();
  while (this->rig_->now() - t0 < this->rig_->settleTime()) {
    ASSERT_TRUE(this->cycle(cmd).ok());
    for (std::size_t i = 0; i < this->hand().channelCount(); ++i) {
      const double limit = this->hand().channel(i).current_limit + this->rig_->currentMargin();
      EXPECT_LE(std::fabs(this->state_.current[i]), limit) << "channel " << i;
      any_nonzero = any_nonzero || this->state_.current[i] != 0.0;
    }
  }
  EXPECT_TRUE(any_nonzero) << "no current reported while moving";
}

TYPED_TEST_P(HandConformance, ActivateHoldsTheMeasuredPosition) {
  this->start();
  controllers::HandCommand cmd;
  for (std::size_t i = 0; i < this->hand().channelCount(); ++i) {
    cmd.position_d[i] = 0.5 * this->hand().channel(i).position_max;
  }
  ASSERT_TRUE(this->reach(cmd));
  this->hand().deactivate();
  this->hand().activate();
  ASSERT_TRUE(this->hand().read(this->rig_->now(), this->state_).ok());
  const controllers::HandState at_activation = this->state_;
  // Read for 100 ms without writing: the hand must not move to any other set point.
  for (int k = 0; k < 100; ++k) {
    ASSERT_TRUE(this->hand().read(this->rig_->now(), this->state_).ok()) << k;
    this->rig_->advance(kHandMs);
  }
  for (std::size_t i = 0; i < this->hand().channelCount(); ++i) {
    EXPECT_NEAR(this->state_.position[i], at_activation.position[i], this->rig_->tolerance()) << i;
  }
}

TYPED_TEST_P(HandConformance, DisconnectIsReportedWithinTheTimeout) {
  this->start();
  const controllers::HandCommand hold = this->holdCommand();
  ASSERT_TRUE(this->cycle(hold).ok());
  this->rig_->disconnect();
  const controllers::TimeNs t0 = this->rig_->now();
  const controllers::TimeNs limit = kHandDisconnectWithin + this->rig_->slack();
  drivers::Status status = this->cycle(hold);
  while (status.code != drivers::StatusCode::kDisconnected && this->rig_->now() - t0 <= limit) {
    status = this->cycle(hold);
  }
  const controllers::TimeNs elapsed = this->rig_->now() - t0;
  EXPECT_EQ(status.code, drivers::StatusCode::kDisconnected) << status.reason;
  EXPECT_LE(elapsed, limit) << "disconnect noticed after " << elapsed / kHandMs << " ms";
}

REGISTER_TYPED_TEST_SUITE_P(HandConformance, Lifecycle, ChannelsAreDescribed,
                            RefusesOutOfRangeTargetsWhole, ReachesCommandedPositions,
                            ReportsCurrentsWithinLimits, ActivateHoldsTheMeasuredPosition,
                            DisconnectIsReportedWithinTheTimeout);

}  // namespace hil::test
