// The F/T sensor conformance suite: the contract of drivers/ft_sensor.hpp that every
// implementation keeps, typed over a rig factory, so the RDT driver against its emulator and
// (later) the Bullet sensor run the same tests.
//
// A factory is a type F with
//     static std::unique_ptr<hil::test::FtRig> make();
// returning a rig around an *unconfigured* sensor. Instantiate with
//     using Factories = ::testing::Types<MyFactory>;
//     INSTANTIATE_TYPED_TEST_SUITE_P(MySensor, FtConformance, Factories);
//
// The contract checked:
//   - read() is refused before configure() and after shutdown();
//   - after activate() the sensor becomes readable (Ok) within kFirstSampleWithin;
//   - new samples carry a strictly increasing sequence (modulo 2^32) and time;
//   - a wrench applied at the sensor is read back within the rig's tolerance;
//   - once cut off, read() reports kDisconnected within the sensor's 100 ms timeout (plus the
//     rig's scheduling slack), and never kOk meanwhile with a new sample;
//   - after reconnecting, read() is Ok again with fresh samples and the right wrench.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>

#include "drivers/ft_sensor.hpp"

namespace hil::test {

using Wrench = std::array<double, 6>;  ///< S_F [N, N, N, Nm, Nm, Nm]

/// What the suite needs from a bench around one F/T sensor. Keep it small: a Bullet rig
/// implements it with physics steps, an RDT rig with an emulator and the wall clock.
class FtRig {
 public:
  virtual ~FtRig() = default;
  /// The sensor under test (unconfigured when the rig is made).
  virtual drivers::FtSensor& sensor() = 0;
  /// The clock read() is stamped with and samples are timed on [ns].
  virtual controllers::TimeNs now() = 0;
  /// Lets `dt` [ns] of the sensor's time pass: sleeps for a real-time device, steps physics
  /// in simulation. Bounded by `dt` (plus scheduling) in every case.
  virtual void advance(controllers::TimeNs dt) = 0;
  /// Makes the true wrench at the sensor S_F from now on, and returns what the sensor should
  /// then read once settled. Usually S_F itself; a rig that cannot remove a constant load (the
  /// hand's weight in simulation) returns S_F plus that load.
  virtual Wrench apply(const Wrench& S_F) = 0;
  /// Read-back tolerance per axis for the implementation's noise and quantisation
  /// [N, N, N, Nm, Nm, Nm].
  virtual Wrench tolerance() const = 0;
  /// Time for an applied wrench to show in the output (sensor-side filter) [ns].
  virtual controllers::TimeNs settleTime() const = 0;
  /// Cuts the sensor off (cable pulled, emulator process gone, stream stopped).
  virtual void disconnect() = 0;
  /// Undoes disconnect() (a fresh emulator on the same port, stream resumed).
  virtual void reconnect() = 0;
  /// Extra time the rig's scheduling may add to a timeout [ns].
  virtual controllers::TimeNs slack() const { return 20'000'000; }
};

inline constexpr controllers::TimeNs kMs = 1'000'000;
/// The sensor's no-data timeout that DESIGN and the F/T interface promise at most [ns].
inline constexpr controllers::TimeNs kDisconnectWithin = 100 * kMs;
/// An activated sensor delivers its first sample within this [ns].
inline constexpr controllers::TimeNs kFirstSampleWithin = 100 * kMs;
/// A reconnected sensor is Ok again within this [ns] (a timeout to notice, one to restart).
inline constexpr controllers::TimeNs kRecoverWithin = 500 * kMs;

template <typename Factory>
class FtConformance : public ::testing::Test {
 protected:
  void SetUp() override { rig_ = Factory::make(); }

  drivers::FtSensor& sensor() { return rig_->sensor(); }
  drivers::Status read(controllers::WrenchSample& s) { return sensor().read(rig_->now(), s); }

  /// Advances in 1 ms steps until read() is Ok or `within` passes; returns whether it got Ok.
  bool waitOk(controllers::TimeNs within, controllers::WrenchSample& s) {
    const controllers::TimeNs t0 = rig_->now();
    while (rig_->now() - t0 <= within) {
      if (read(s).ok()) return true;
      rig_->advance(kMs);
    }
    return read(s).ok();
  }

  void start() {
    sensor().configure();
    sensor().activate();
    controllers::WrenchSample s;
    ASSERT_TRUE(waitOk(kFirstSampleWithin, s)) << "no Ok read within 100 ms of activate()";
  }

  /// Mean of `n` distinct samples (by sequence) taken while advancing 1 ms at a time.
  Wrench meanOfSamples(int n) {
    Wrench sum{};
    int got = 0;
    std::uint32_t last = 0;
    bool first = true;
    for (int i = 0; i < 50 * n && got < n; ++i) {
      controllers::WrenchSample s;
      if (read(s).ok() && (first || s.sequence != last)) {
        for (std::size_t k = 0; k < 6; ++k) sum[k] += s.S_F[k];
        ++got;
        last = s.sequence;
        first = false;
      }
      rig_->advance(kMs);
    }
    EXPECT_EQ(got, n) << "too few samples";
    for (double& v : sum) v /= got > 0 ? got : 1;
    return sum;
  }

  void expectReads(const Wrench& expected) {
    rig_->advance(rig_->settleTime());
    const Wrench mean = meanOfSamples(20);
    const Wrench tol = rig_->tolerance();
    for (std::size_t k = 0; k < 6; ++k) {
      EXPECT_NEAR(mean[k], expected[k], tol[k]) << "axis " << k;
    }
  }

  std::unique_ptr<FtRig> rig_;
};

TYPED_TEST_SUITE_P(FtConformance);

TYPED_TEST_P(FtConformance, LifecycleReadRefusedUntilConfiguredThenReadable) {
  controllers::WrenchSample s;
  EXPECT_EQ(this->read(s).code, drivers::StatusCode::kRefused);
  this->sensor().configure();
  EXPECT_EQ(this->sensor().lifecycle(), drivers::Lifecycle::kInactive);
  this->sensor().activate();
  EXPECT_TRUE(this->waitOk(kFirstSampleWithin, s)) << "not readable within 100 ms of activate";
  this->sensor().deactivate();
  EXPECT_EQ(this->sensor().lifecycle(), drivers::Lifecycle::kInactive);
  this->sensor().activate();  // a second activation streams again
  EXPECT_TRUE(this->waitOk(kFirstSampleWithin, s)) << "not readable after re-activation";
  this->sensor().shutdown();
  EXPECT_EQ(this->sensor().lifecycle(), drivers::Lifecycle::kFinalized);
  EXPECT_EQ(this->read(s).code, drivers::StatusCode::kRefused);
}

TYPED_TEST_P(FtConformance, SequenceAndTimeIncreaseWithEveryNewSample) {
  this->start();
  controllers::WrenchSample prev;
  ASSERT_TRUE(this->read(prev).ok());
  int fresh = 0;
  for (int i = 0; i < 200; ++i) {
    this->rig_->advance(kMs);
    controllers::WrenchSample s;
    ASSERT_TRUE(this->read(s).ok()) << "cycle " << i;
    if (s.sequence == prev.sequence) {
      EXPECT_EQ(s.time, prev.time) << "same sample, different time";
      continue;
    }
    ++fresh;
    // Forward modulo 2^32: the difference, seen as unsigned, is below 2^31.
    EXPECT_LT(static_cast<std::uint32_t>(s.sequence - prev.sequence), 0x8000'0000u);
    EXPECT_GT(s.time, prev.time);
    prev = s;
  }
  EXPECT_GT(fresh, 50) << "200 ms at a 500 Hz sensor should bring ~100 new samples";
}

TYPED_TEST_P(FtConformance, AppliedWrenchIsReadBack) {
  this->start();
  const Wrench a = this->rig_->apply({10.0, -20.0, 30.0, 1.0, -0.5, 0.25});
  this->expectReads(a);
  const Wrench b = this->rig_->apply({-3.0, 0.0, 7.5, 0.0, 0.2, -1.0});
  this->expectReads(b);
}

TYPED_TEST_P(FtConformance, DisconnectIsReportedWithinTheTimeout) {
  this->start();
  controllers::WrenchSample s;
  ASSERT_TRUE(this->read(s).ok());
  this->rig_->disconnect();
  const controllers::TimeNs t0 = this->rig_->now();
  const controllers::TimeNs limit = kDisconnectWithin + this->rig_->slack();
  drivers::Status status = this->read(s);
  while (status.code != drivers::StatusCode::kDisconnected && this->rig_->now() - t0 <= limit) {
    this->rig_->advance(kMs);
    status = this->read(s);
  }
  const controllers::TimeNs elapsed = this->rig_->now() - t0;
  EXPECT_EQ(status.code, drivers::StatusCode::kDisconnected) << status.reason;
  EXPECT_LE(elapsed, limit) << "disconnect noticed after " << elapsed / kMs << " ms";
}

TYPED_TEST_P(FtConformance, RecoversAfterReconnect) {
  this->start();
  controllers::WrenchSample before;
  ASSERT_TRUE(this->read(before).ok());
  this->rig_->disconnect();
  this->rig_->advance(kDisconnectWithin + this->rig_->slack());
  controllers::WrenchSample s;
  EXPECT_EQ(this->read(s).code, drivers::StatusCode::kDisconnected);
  this->rig_->reconnect();
  ASSERT_TRUE(this->waitOk(kRecoverWithin, s)) << "not Ok within 500 ms of reconnecting";
  EXPECT_GT(s.time, before.time);
  const Wrench w = this->rig_->apply({5.0, 5.0, -5.0, 0.1, 0.1, -0.1});
  this->expectReads(w);
}

REGISTER_TYPED_TEST_SUITE_P(FtConformance, LifecycleReadRefusedUntilConfiguredThenReadable,
                            SequenceAndTimeIncreaseWithEveryNewSample, AppliedWrenchIsReadBack,
                            DisconnectIsReportedWithinTheTimeout, RecoversAfterReconnect);

}  // namespace hil::test
