// The wire emulators pumped in lockstep with the Bullet world, backed by the simulated devices
// (hil/devices/emulation.hpp), with the real drivers on the other end of the real wire:
//   - RdtEmulator + SimFtSensor -> UDP on loopback -> RdtFtSensor: the driver reads, at every
//     cycle, the simulated sensor's sample of that cycle (no delay), within the HEX-E scaling's
//     quantisation (10000 counts/N, 100000 counts/Nm: half a count is 5e-5 N, 5e-6 Nm), and
//     the hanging hand's weight as worked out by hand (1 kg, COM 0.06 m along S z);
//   - SmpEmulator + SimHand (SIH) -> socket pair -> SmpHand: a MOVE_POS reaches the simulated
//     channel in the cycle it is written, the channel ramps at the SIH's 1.5708 rad/s (full range
//     in 1 s, drivers/sim/README.md), and the streamed states report it at the 10 ms grid where
//     a 100 Hz loop reads the hand, within binary32 degrees;
//   - the clocks: driver timeouts are not tripped by running faster than real time; set-up
//     pumping on the wall clock; pump() after stop() is harmless; URI rewriting.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <thread>

#include "drivers/rdt/rdt_emulator.hpp"
#include "drivers/rdt/rdt_ft_sensor.hpp"
#include "drivers/sim/sim_ft_sensor.hpp"
#include "drivers/sim/sim_hand.hpp"
#include "drivers/sim/world.hpp"
#include "drivers/smp/smp_emulator.hpp"
#include "drivers/smp/smp_hand.hpp"
#include "hil/devices/emulation.hpp"
#include "tests/support/emulation_rig.hpp"

namespace hil::devices {
namespace {

using test::FtRig;
using test::HandRig;

using controllers::HandCommand;
using controllers::HandState;
using controllers::TimeNs;
using controllers::WrenchSample;
using sim::Vector3d;
using sim::Vector7d;

constexpr double kHandMass = 1.0;           // [kg] fixtures/urdf/panda_ft_hand.urdf hand_base
const Vector3d kHandCom_S(0.0, 0.0, 0.06);  // [m] its COM in the sensor frame S
constexpr double kG = 9.81;                 // [m/s^2]
// HEX-E scaling: 10000 counts/N, 100000 counts/Nm; rounding to a count errs by half a count.
constexpr double kForceQuantum = 0.5 / 10000.0;    // [N]
constexpr double kTorqueQuantum = 0.5 / 100000.0;  // [Nm]
// SIH channels: full range 1.5708 rad in 1 s (drivers/sim/README.md, "Hands").
constexpr double kSihSpeed = 1.5708;  // [rad/s]

TEST(EmulatedFt, DriverReadsTheSimulatedSampleOfTheSameCycleWithinQuantisation) {
  // Default noise (0.05 N, 0.002 Nm): every sample differs, so a sample one cycle late or
  // early could not pass. A push that changes every 50 ms moves the wrench through the 15 Hz
  // low-pass as well.
  FtRig rig(sim::SimFtSensorConfig{}, sim::pandaReadyPose());
  const sim::BodyId hand = rig.world.body("hand_base");
  std::uint32_t last_driver_seq = 0;
  std::uint32_t last_sim_seq = 0;
  int compared = 0;
  int new_samples = 0;
  for (int k = 0; k < 2000; ++k) {
    const TimeNs t = rig.world.time();
    WrenchSample from_wire;
    WrenchSample truth;
    const bool wire_ok = rig.driver->read(t, from_wire).ok();
    const bool sim_ok = rig.sensor->read(t, truth).ok();
    // The simulated sensor has no sample before its first 500 Hz instant (t = 2 ms); the
    // emulator flags those records (kStatusNoSample), so the driver does not report one either.
    ASSERT_EQ(wire_ok, sim_ok) << "cycle " << k;
    ASSERT_EQ(sim_ok, k >= 2) << "cycle " << k;
    if (sim_ok) {
      for (std::size_t i = 0; i < 6; ++i) {
        const double quantum = i < 3 ? kForceQuantum : kTorqueQuantum;
        ASSERT_NEAR(from_wire.S_F[i], truth.S_F[i], quantum * (1.0 + 1e-9))
            << "cycle " << k << " axis " << i;
      }
      // A new record exactly when the simulated sensor took a new sample.
      const bool new_on_wire = from_wire.sequence != last_driver_seq;
      const bool new_in_sim = truth.sequence != last_sim_seq;
      ASSERT_EQ(new_on_wire, new_in_sim) << "cycle " << k;
      new_samples += new_in_sim ? 1 : 0;
      ++compared;
    }
    last_driver_seq = from_wire.sequence;
    last_sim_seq = truth.sequence;
    const double f = (k / 50) % 2 == 0 ? 0.0 : 15.0;  // [N] on and off every 50 ms
    rig.world.applyExternalForce(hand, Vector3d(0.0, f, 0.0), rig.world.pose(hand).translation());
    rig.step();
  }
  EXPECT_EQ(compared, 1998);
  EXPECT_EQ(new_samples, 999);  // 500 Hz over 1998 ms, the first one at 2 ms included
  const drivers::RdtCounters& c = rig.driver->counters();
  EXPECT_EQ(c.lost, 0u);
  EXPECT_EQ(c.malformed, 0u);
  EXPECT_EQ(c.restarts, 0u);  // 2 s of simulation in well under 100 ms of wall time per record
  EXPECT_EQ(rig.emulator->stats().skipped, rig.skipped_at_start);  // none in lockstep
}

TEST(EmulatedFt, HangingHandWeighsOneKilogramOnTheWire) {
  sim::SimFtSensorConfig quiet;
  quiet.force_noise_std = 0.0;
  quiet.torque_noise_std = 0.0;
  const Vector7d tilted = (Vector7d() << 0.4, 0.2, -0.3, -1.6, 1.3, 1.2, 0.7).finished();
  FtRig rig(quiet, tilted);
  for (int k = 0; k < 600; ++k) rig.step();
  WrenchSample s;
  ASSERT_TRUE(rig.driver->read(rig.world.time(), s).ok());
  // Statics: the hand pulls on the sensor with its weight m g; the moment about S is c x m g.
  const Eigen::Matrix3d R_SW = rig.X_WS().linear().transpose();
  const Vector3d f_expected = R_SW * Vector3d(0, 0, -kHandMass * kG);
  const Vector3d m_expected = kHandCom_S.cross(f_expected);
  const Vector3d f(s.S_F[0], s.S_F[1], s.S_F[2]);
  const Vector3d m(s.S_F[3], s.S_F[4], s.S_F[5]);
  // The simulated statics are within 2 % (sim_ft_sensor_test); the wire adds half a count.
  EXPECT_LT((f - f_expected).norm(), 0.02 * f_expected.norm() + kForceQuantum);
  EXPECT_LT((m - m_expected).norm(), 0.02 * kHandMass * kG * kHandCom_S.norm() + kTorqueQuantum);
  // The values on the wire are whole counts.
  for (std::size_t i = 0; i < 6; ++i) {
    const double counts = s.S_F[i] * (i < 3 ? 10000.0 : 100000.0);
    EXPECT_NEAR(counts, std::round(counts), 1e-6) << i;
  }
}

TEST(EmulatedFt, AStoppedEmulatorIsSeenByTheStationsClockAndPumpingItIsHarmless) {
  FtRig rig(sim::SimFtSensorConfig{}, sim::pandaReadyPose());
  for (int k = 0; k < 100; ++k) rig.step();
  WrenchSample s;
  ASSERT_TRUE(rig.driver->read(rig.world.time(), s).ok());
  const std::uint32_t seq = s.sequence;
  rig.emulator->stop();
  for (int k = 0; k < 20; ++k) rig.step();  // pump() on a stopped emulator: nothing, no crash
  (void)rig.driver->read(rig.world.time(), s);
  // No new record: the stations' freshness check (sequence unchanged for 10 ms of simulated
  // time) drops the sensor long before the driver's wall-clock timeout would.
  EXPECT_EQ(s.sequence, seq);
}

// --- SMP -------------------------------------------------------------------------------------

TEST(EmulatedSmp, MovePosReachesTheSimulatedChannelInTheSameCycle) {
  HandRig rig;
  HandState state;
  ASSERT_TRUE(rig.driver->read(rig.world.time(), state).ok());
  EXPECT_TRUE(state.homed);  // the modules start referenced: the simulated hand homes at once
  for (std::size_t i = 0; i < 5; ++i) EXPECT_NEAR(state.position[i], 0.0, 1e-6) << i;

  // 0.5 rad on every channel at t = 0 (written as a 1 kHz loop would, every cycle).
  HandCommand cmd;
  for (std::size_t i = 0; i < 5; ++i) cmd.position_d[i] = 0.5;
  HandState truth;
  for (int k = 0; k < 500; ++k) {
    const TimeNs t = rig.world.time();
    ASSERT_TRUE(rig.driver->write(t, cmd).ok()) << k;
    rig.step();
    ASSERT_TRUE(rig.hand->read(rig.world.time(), truth).ok());
    // Written in cycle k, the target is in the simulated hand before step k: after k + 1
    // steps the channel has ramped (k + 1) ms at 1.5708 rad/s, up to the target (28.6479 deg
    // in binary32 on the wire: 3e-8 rad). One step late would be 1.6e-3 rad off.
    const double expected = std::min(0.5, kSihSpeed * 1e-3 * (k + 1));
    for (std::size_t i = 0; i < 5; ++i) {
      ASSERT_NEAR(truth.position[i], expected, 1e-7) << "step " << k << " channel " << i;
    }
  }
}

TEST(EmulatedSmp, StreamedStatesReportTheSimulatedHandOnTheTenMillisecondGrid) {
  HandRig rig;
  HandCommand cmd;
  for (std::size_t i = 0; i < 5; ++i) cmd.position_d[i] = 1.2;
  HandState from_wire;
  HandState truth;
  int checked = 0;
  for (int k = 0; k <= 1000; ++k) {
    const TimeNs t = rig.world.time();
    ASSERT_TRUE(rig.driver->read(t, from_wire).ok()) << k;
    ASSERT_TRUE(rig.hand->read(t, truth).ok());
    if (k % 10 == 0) {
      // A 10 ms stream on the caller's grid: at every multiple of 10 ms the state on the wire is
      // the simulated hand's of this very cycle, in binary32 degrees (relative 6e-8: at most
      // 1e-7 rad over the 1.5708 rad range) and amps.
      for (std::size_t i = 0; i < 5; ++i) {
        ASSERT_NEAR(from_wire.position[i], truth.position[i], 2e-7) << "t " << k << " ms, " << i;
        ASSERT_NEAR(from_wire.current[i], truth.current[i], 1e-6) << "t " << k << " ms, " << i;
      }
      ++checked;
    }
    if (k < 1000) {
      ASSERT_TRUE(rig.driver->write(t, cmd).ok());
      rig.step();
    }
  }
  EXPECT_EQ(checked, 101);
  // 1.2 rad at 1.5708 rad/s: reached after 764 ms, so the last states are at the target.
  EXPECT_NEAR(from_wire.position[2], 1.2, 2e-7);
  EXPECT_EQ(rig.driver->counters().restarts, 0u);
  EXPECT_EQ(rig.emulator->stats().send_blocked, 0u);
}

TEST(EmulatedSmp, AStoppedEmulatorClosesTheBus) {
  HandRig rig;
  for (int k = 0; k < 50; ++k) rig.step();
  rig.emulator->stop();
  rig.step();
  HandState s;
  const drivers::Status st = rig.driver->read(rig.world.time(), s);
  EXPECT_EQ(st.code, drivers::StatusCode::kDisconnected);
  EXPECT_STREQ(st.reason, "CAN transport closed");
}

// --- the clock and the URIs --------------------------------------------------------------------

TEST(EmulatorSet, RunClockStartsOnAWholeSecondAfterTheSetUpClock) {
  EmulatorSet set;
  const auto t0 = std::chrono::steady_clock::now();
  set.runWhilePumping([] { std::this_thread::sleep_for(std::chrono::milliseconds(20)); });
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(waited, 0.02);
  set.startRun();
  // At least 20 ms of set-up, less than the 1 s it is rounded up to: the run starts at 1 s,
  // where every grid of a period that divides 1 s meets t_sim = 0.
  EXPECT_EQ(set.emulatorTime(0), 1'000'000'000);
  EXPECT_EQ(set.emulatorTime(7'000'000), 1'007'000'000);
}

TEST(EmulatorSet, RethrowsWhatTheDriverThrew) {
  EmulatorSet set;
  EXPECT_THROW(set.runWhilePumping([] { throw drivers::ConfigurationError("no record"); }),
               drivers::ConfigurationError);
}

TEST(EmulatedFt, APumpedEmulatorRefusesAPortInUse) {
  drivers::rdt::RdtEmulatorConfig first;
  first.pumped = true;
  drivers::rdt::RdtEmulator holder(first);
  drivers::rdt::RdtEmulatorConfig second;
  second.pumped = true;
  second.port = holder.port();
  EXPECT_THROW(drivers::rdt::RdtEmulator{second}, std::runtime_error);
  // A threaded emulator on the port (SO_REUSEADDR) does not let a pumped one share it either.
  drivers::rdt::RdtEmulatorConfig threaded;
  drivers::rdt::RdtEmulator other(threaded);
  second.port = other.port();
  EXPECT_THROW(drivers::rdt::RdtEmulator{second}, std::runtime_error);
}

TEST(EmulatorUri, LoopbackIsLiteralOtherHostsAreRedirected) {
  EXPECT_TRUE(isLiteralLoopback("127.0.0.1"));
  EXPECT_FALSE(isLiteralLoopback("localhost"));  // may resolve to ::1 first
  EXPECT_FALSE(isLiteralLoopback("192.168.1.1"));
  EXPECT_EQ(withLoopbackAuthority("hexe://192.168.1.1", 40001), "hexe://127.0.0.1:40001");
  EXPECT_EQ(withLoopbackAuthority("netft://sensor.lab:49152/?rate=1000&filter=15", 40002),
            "netft://127.0.0.1:40002/?rate=1000&filter=15");
  EXPECT_EQ(withLoopbackAuthority("hexe://[fe80::1]:49152?timeout_ms=50", 40003),
            "hexe://127.0.0.1:40003?timeout_ms=50");
}

}  // namespace
}  // namespace hil::devices
