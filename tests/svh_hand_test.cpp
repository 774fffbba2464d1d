// SvhHand against SvhEmulator over a pseudo-terminal, in wall time: the enable sequence the
// emulator sees, homing against the emulator's hard stops, tick/rad conversion against numbers
// worked out by hand, tracking, faults on the line and the emulator going away.
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "drivers/monotonic_clock.hpp"
#include "drivers/svh/svh_emulator.hpp"
#include "drivers/svh/svh_hand.hpp"

namespace hil::drivers {
namespace {

using svh::SvhEmulator;
using svh::SvhEmulatorConfig;

constexpr TimeNs kMs = 1'000'000;

void sleepMs(int ms) { sleepNs(ms * kMs); }

std::unique_ptr<SvhHand> makeHand(const SvhEmulator& e, SvhHandConfig c = {}) {
  c.uri = "svh://" + e.slavePath();
  return std::make_unique<SvhHand>("test/svh", c);
}

// One loop cycle every 1 ms for `ms` ms: write (when active and given), then read.
Status cycle(SvhHand& hand, int ms, HandState& state, const HandCommand* command = nullptr) {
  Status last = Status::Ok();
  for (int i = 0; i < ms; ++i) {
    if (command != nullptr && hand.active()) (void)hand.write(monotonicNs(), *command);
    last = hand.read(monotonicNs(), state);
    sleepMs(1);
  }
  return last;
}

TEST(SvhHand, ConfigureSendsFirmwareRequestThenTheEnableSequenceInOrder) {
  SvhEmulator emulator;
  auto hand = makeHand(emulator);
  hand->configure();
  EXPECT_EQ(hand->firmware().version_major, 2);
  EXPECT_EQ(hand->firmware().version_minor, 3);

  const std::vector<svh::ReceivedFrame> rx = emulator.received();
  ASSERT_GE(rx.size(), 5u);
  EXPECT_EQ(rx[0].frame.address, 0x0C);  // firmware info
  // Three controller-state frames (address 0x09), each the full state, in this order:
  const std::array<svh::ControllerState, 3> expected{{
      {0x001F, 0x001F, 0x0000, 0x0000, 0, 0},  // clear faults
      {0x001F, 0x001F, 0x03FF, 0x03FF, 0, 0},  // DC-DC (bit 9) + channels 0..8
      {0x001F, 0x001F, 0x03FF, 0x03FF, 1, 1},  // position and current controllers
  }};
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(rx[1 + k].frame.address, 0x09) << k;
    svh::ControllerState s;
    ASSERT_TRUE(svh::decodeControllerState(rx[1 + k].frame, s));
    EXPECT_EQ(s, expected[k]) << "step " << k;
  }
  EXPECT_EQ(rx[4].frame.address, 0x02);  // then feedback before homing
  EXPECT_EQ(emulator.stats().state, expected[2]);
  EXPECT_TRUE(hand->homed());

  hand->shutdown();
  sleepMs(20);
  // Shutdown disables: only pwm_fault = pwm_otw = 0x001F.
  const svh::ControllerState off{0x001F, 0x001F, 0, 0, 0, 0};
  EXPECT_EQ(emulator.stats().state, off);
}

TEST(SvhHand, HomingFindsEachHardStopAndSetsSoftLimits) {
  SvhEmulatorConfig config;
  config.hard_stop_ticks = {40'000,  35'000, 20'000, -25'000, 21'000,
                            -26'000, 22'000, 23'000, 24'000};
  SvhEmulator emulator(std::move(config));
  auto hand = makeHand(emulator);
  const auto t0 = std::chrono::steady_clock::now();
  hand->configure();
  const auto took = std::chrono::steady_clock::now() - t0;
  EXPECT_LT(took, std::chrono::seconds(5));
  ASSERT_TRUE(hand->homed());

  // Soft limits = hard stop + offsets (worked out by hand):
  // ch0 Thumb_Flexion  40000 + (-175000, -5000, -15000)
  EXPECT_EQ(hand->softLimits(0).min_ticks, -135'000);
  EXPECT_EQ(hand->softLimits(0).max_ticks, 35'000);
  EXPECT_EQ(hand->softLimits(0).idle_ticks, 25'000);
  // ch1 Thumb_Opposition  35000 + (-150000, -5000, -15000)
  EXPECT_EQ(hand->softLimits(1).min_ticks, -115'000);
  EXPECT_EQ(hand->softLimits(1).max_ticks, 30'000);
  EXPECT_EQ(hand->softLimits(1).idle_ticks, 20'000);
  // ch3 Index_Finger_Proximal  -25000 + (2000, 42000, 8000)
  EXPECT_EQ(hand->softLimits(3).min_ticks, -23'000);
  EXPECT_EQ(hand->softLimits(3).max_ticks, 17'000);
  EXPECT_EQ(hand->softLimits(3).idle_ticks, -17'000);
  // ch5 Middle_Finger_Proximal  -26000 + (2000, 42000, 8000)
  EXPECT_EQ(hand->softLimits(5).min_ticks, -24'000);
  // ch8 Finger_Spread  24000 + (-47000, -2000, -25000) (reset factor 0.4)
  EXPECT_EQ(hand->softLimits(8).min_ticks, -23'000);
  EXPECT_EQ(hand->softLimits(8).max_ticks, 22'000);
  EXPECT_EQ(hand->softLimits(8).idle_ticks, -1'000);

  // Every channel ends at its idle position (within the 1000-tick homing tolerance).
  std::array<std::int32_t, 9> ticks{};
  std::array<std::int16_t, 9> mA{};
  sleepMs(50);
  emulator.measure(ticks, mA);
  for (std::size_t i = 0; i < 9; ++i) {
    EXPECT_NEAR(ticks[i], hand->softLimits(i).idle_ticks, 1000) << "channel " << i;
  }
}

// Channel physics that record the order in which channels are first driven toward their hard
// stop (target at direction * 1e6), around the default model: also shows the physics can be
// swapped for another implementation of svh::ChannelPhysics.
struct HomingLog {
  std::mutex mutex;
  std::vector<std::size_t> order;
};
class RecordingPhysics final : public svh::ChannelPhysics {
 public:
  explicit RecordingPhysics(std::shared_ptr<HomingLog> log)
      : inner_(SvhEmulatorConfig{}.hard_stop_ticks), log_(std::move(log)) {}
  void step(const svh::ChannelDrive& drive) override {
    for (std::size_t i = 0; i < 9; ++i) {
      if (!seen_[i] && std::abs(drive.target_ticks[i]) == 1'000'000) {
        seen_[i] = true;
        std::lock_guard lock(log_->mutex);
        log_->order.push_back(i);
      }
    }
    inner_.step(drive);
  }
  void measure(std::array<std::int32_t, 9>& ticks, std::array<std::int16_t, 9>& mA) const override {
    inner_.measure(ticks, mA);
  }

 private:
  svh::SimpleChannelPhysics inner_;
  std::shared_ptr<HomingLog> log_;
  std::array<bool, 9> seen_{};
};

TEST(SvhHand, HomingRunsChannelByChannelInTheListedOrder) {
  auto log = std::make_shared<HomingLog>();
  SvhEmulatorConfig config;
  config.physics = std::make_unique<RecordingPhysics>(log);
  SvhEmulator emulator(std::move(config));
  auto hand = makeHand(emulator);
  hand->configure();
  std::lock_guard lock(log->mutex);
  // index prox., middle prox., thumb opp., thumb flex., spread, middle distal, index distal,
  // ring, pinky
  EXPECT_EQ(log->order, (std::vector<std::size_t>{3, 5, 1, 0, 8, 4, 2, 6, 7}));
}

TEST(SvhHand, ReadConvertsTicksToRadAndMilliampsToAmps) {
  SvhEmulator emulator;  // hard stops at +-30000
  auto hand = makeHand(emulator);
  hand->configure();
  sleepMs(50);  // let the idle moves finish
  HandState state;
  ASSERT_TRUE(cycle(*hand, 30, state).ok());
  EXPECT_EQ(state.channel_count, 9);
  EXPECT_TRUE(state.homed);
  std::array<std::int32_t, 9> ticks{};
  std::array<std::int16_t, 9> mA{};
  emulator.measure(ticks, mA);
  // ch0: 0 rad at 25000 ticks, -0.97/170000 rad per tick (by hand).
  EXPECT_NEAR(state.position[0], (static_cast<double>(ticks[0]) - 25'000.0) * (-0.97 / 170'000.0),
              1e-9);
  // At idle 15000: 10000 * 0.97 / 170000 = 0.0570588 rad.
  EXPECT_NEAR(state.position[0], 0.0570588, 0.97 / 170.0);  // within the 1000-tick tolerance
  // ch3: 0 rad at -28000, +0.8/40000 rad per tick; idle -22000 -> 0.12 rad.
  EXPECT_NEAR(state.position[3], (static_cast<double>(ticks[3]) + 28'000.0) * 2e-5, 1e-9);
  EXPECT_NEAR(state.position[3], 0.12, 0.02);
  for (std::size_t i = 0; i < 9; ++i) {
    EXPECT_NEAR(state.current[i], mA[i] * 1e-3, 1e-12) << i;
  }
}

TEST(SvhHand, WriteSendsTicksWorkedOutByHandAndTheHandTracks) {
  SvhEmulator emulator;
  auto hand = makeHand(emulator);
  hand->configure();
  hand->activate();
  HandState state;
  ASSERT_TRUE(cycle(*hand, 10, state).ok());
  HandCommand cmd;
  for (std::size_t i = 0; i < 9; ++i) cmd.position_d[i] = state.position[i];
  cmd.position_d[0] = 0.485;  // ch0: 25000 - 0.485 / (0.97/170000) = -60000
  cmd.position_d[3] = 0.4;    // ch3: -28000 + 0.4 / 2e-5 = -8000
  cmd.position_d[8] = 0.29;   // ch8: 28000 - 0.29 / (0.58/45000) = 5500
  ASSERT_TRUE(cycle(*hand, 400, state, &cmd).ok());
  const std::array<std::int32_t, 9> t = emulator.targets();
  EXPECT_EQ(t[0], -60'000);
  EXPECT_EQ(t[3], -8'000);
  EXPECT_EQ(t[8], 5'500);
  EXPECT_NEAR(state.position[0], 0.485, 1e-4);
  EXPECT_NEAR(state.position[3], 0.4, 1e-4);
  EXPECT_NEAR(state.position[8], 0.29, 1e-4);

  // A ramp on ch2 (Index_Finger_Distal, 1.33 rad over 45000 ticks): the reading follows with a
  // lag of at most a few cycles of the emulator's speed limit and the loop.
  double worst = 0.0;
  for (int k = 0; k <= 500; ++k) {
    cmd.position_d[2] = 1.0 * k / 500.0;
    (void)hand->write(monotonicNs(), cmd);
    sleepMs(1);
    ASSERT_TRUE(hand->read(monotonicNs(), state).ok());
    if (k > 20) worst = std::max(worst, std::fabs(state.position[2] - cmd.position_d[2]));
  }
  EXPECT_LT(worst, 0.05) << "rad behind the ramp";
  ASSERT_TRUE(cycle(*hand, 50, state, &cmd).ok());
  EXPECT_NEAR(state.position[2], 1.0, 1e-4);
}

TEST(SvhHand, WriteRefusedWhileInactiveAndOutOfRange) {
  SvhEmulator emulator;
  auto hand = makeHand(emulator);
  HandCommand cmd;
  EXPECT_EQ(hand->write(monotonicNs(), cmd).code, StatusCode::kRefused);
  hand->configure();
  EXPECT_EQ(hand->write(monotonicNs(), cmd).code, StatusCode::kRefused);
  hand->activate();
  EXPECT_TRUE(hand->write(monotonicNs(), cmd).ok());
  cmd.position_d[5] = 0.8;  // Middle_Finger_Proximal's limit is 0.79849
  EXPECT_EQ(hand->write(monotonicNs(), cmd).code, StatusCode::kRefused);
}

TEST(SvhHand, GarbageAndBadChecksumsOnTheLineAreCountedAndSurvived) {
  SvhEmulator emulator;
  auto hand = makeHand(emulator);
  hand->configure();
  hand->activate();
  HandState state;
  HandCommand cmd;
  ASSERT_TRUE(cycle(*hand, 20, state, &cmd).ok());
  const SvhCounters before = hand->counters();
  emulator.injectGarbage(100);
  emulator.injectBadChecksum(5);
  EXPECT_TRUE(cycle(*hand, 50, state, &cmd).ok());
  const SvhCounters after = hand->counters();
  EXPECT_EQ(after.parser.bad_checksum - before.parser.bad_checksum, 5u);
  // 100 garbage bytes plus, for each bad frame, the 71 bytes after its dropped sync byte.
  EXPECT_EQ(after.parser.garbage_bytes - before.parser.garbage_bytes, 100u + 5u * 71u);
  EXPECT_GT(after.feedback_received, before.feedback_received + 20);
}

TEST(SvhHand, SilentHandIsDisconnectedWithinTimeoutAndRecovers) {
  SvhEmulator emulator;
  auto hand = makeHand(emulator);
  hand->configure();
  hand->activate();
  HandState state;
  HandCommand cmd;
  ASSERT_TRUE(cycle(*hand, 20, state, &cmd).ok());
  emulator.setSilent(true);
  const TimeNs t0 = monotonicNs();
  Status s = Status::Ok();
  while (s.ok() && monotonicNs() - t0 < 500 * kMs) s = cycle(*hand, 1, state, &cmd);
  const TimeNs elapsed = monotonicNs() - t0;
  EXPECT_EQ(s.code, StatusCode::kDisconnected);
  EXPECT_LE(elapsed, 120 * kMs);
  EXPECT_GE(elapsed, 90 * kMs);
  emulator.setSilent(false);
  EXPECT_TRUE(cycle(*hand, 20, state, &cmd).ok());
}

TEST(SvhHand, EmulatorGoneIsDisconnectedWithin100ms) {
  auto emulator = std::make_unique<SvhEmulator>();
  auto hand = makeHand(*emulator);
  hand->configure();
  hand->activate();
  HandState state;
  HandCommand cmd;
  ASSERT_TRUE(cycle(*hand, 20, state, &cmd).ok());
  emulator->stop();
  const TimeNs t0 = monotonicNs();
  Status s = Status::Ok();
  while (s.ok() && monotonicNs() - t0 < 500 * kMs) s = cycle(*hand, 1, state, &cmd);
  const TimeNs elapsed = monotonicNs() - t0;
  EXPECT_EQ(s.code, StatusCode::kDisconnected) << s.reason;
  EXPECT_LE(elapsed, 100 * kMs + 20 * kMs);
  emulator.reset();
  // Stays disconnected, never throws, never blocks.
  const TimeNs t1 = monotonicNs();
  EXPECT_EQ(hand->read(monotonicNs(), state).code, StatusCode::kDisconnected);
  EXPECT_EQ(hand->write(monotonicNs(), cmd).code, StatusCode::kDisconnected);
  EXPECT_LT(monotonicNs() - t1, 5 * kMs);
}

TEST(SvhHand, ConfigureFailuresThrowWithTheReason) {
  {
    SvhHand hand("bad/uri", SvhHandConfig{"serial:///dev/x"});
    EXPECT_THROW(hand.configure(), ConfigurationError);
    EXPECT_EQ(hand.lifecycle(), Lifecycle::kUnconfigured);
  }
  {
    SvhHand hand("bad/path", SvhHandConfig{"svh:///nonexistent/tty"});
    try {
      hand.configure();
      FAIL() << "configure() should throw";
    } catch (const ConfigurationError& e) {
      EXPECT_NE(std::string(e.what()).find("/nonexistent/tty"), std::string::npos) << e.what();
    }
  }
  {
    SvhHand hand("not/tty", SvhHandConfig{"svh:///dev/null"});
    EXPECT_THROW(hand.configure(), ConfigurationError);
  }
  {
    // A hand that never answers: bounded (3 attempts of 50 ms), then a clear error.
    SvhEmulator emulator;
    emulator.setSilent(true);
    SvhHandConfig c;
    c.reply_wait = 50 * kMs;
    auto hand = makeHand(emulator, c);
    const TimeNs t0 = monotonicNs();
    try {
      hand->configure();
      FAIL() << "configure() should throw";
    } catch (const ConfigurationError& e) {
      EXPECT_NE(std::string(e.what()).find("firmware info"), std::string::npos) << e.what();
    }
    EXPECT_LT(monotonicNs() - t0, 500 * kMs);
  }
}

TEST(SvhHand, ActivateHomesWhenConfigureDidNotAndHoldsTheMeasuredPosition) {
  SvhEmulator emulator;
  SvhHandConfig c;
  c.home_on_configure = false;
  auto hand = makeHand(emulator, c);
  hand->configure();
  EXPECT_FALSE(hand->homed());
  HandState state;
  EXPECT_TRUE(cycle(*hand, 20, state).ok());  // an inactive hand is polled and reports
  EXPECT_FALSE(state.homed);
  hand->activate();
  EXPECT_TRUE(hand->homed());
  std::array<std::int32_t, 9> ticks{};
  std::array<std::int16_t, 9> mA{};
  emulator.measure(ticks, mA);
  const std::array<std::int32_t, 9> held = emulator.targets();
  for (std::size_t i = 0; i < 9; ++i) EXPECT_NEAR(held[i], ticks[i], 1000) << i;
}

}  // namespace
}  // namespace hil::drivers
