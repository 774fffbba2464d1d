// Wire emulators backed by the simulated devices, in lockstep with the world: what
// `hil run --emulate` puts behind a scenario's real-device URIs, so that the real driver runs
// over its real wire (UDP on loopback, a SOCK_SEQPACKET socket pair carrying can_frames) while
// the data it reads come from the Bullet world, exactly as the simulated device reports them.
//
//   hexe:// / netft://  RdtEmulator (pumped) whose SampleSource is a SimFtSensor of the world
//                       (SimFtSampleSource): the wrench the world computes in the sensor frame S,
//                       with the simulated sensor's 500 Hz sampling, 15 Hz low-pass, noise and
//                       bias, put on the wire as counts (the URI's counts per unit).
//   smp+can://          SmpEmulator (pumped) whose ModulePhysics is a SimHand (SIH) of the world
//                       (SimHandModulePhysics): module i is channel i; MOVE_POS targets become
//                       the SimHand's channel targets, its positions and currents the modules'
//                       states.
//
// Time. The emulators run without threads and are pumped from the engine's loop: once before
// the first cycle (pump), then around every physics step: before it (pumpCommands: what the
// cycle wrote reaches the simulated device before the step uses it, as a simulated device's
// write() does) and after it (pump: the records and states of the new instant go out, and the
// drivers read them in the next cycle, as a simulated device's read() would return them). So the
// emulated devices add no delay in simulated time; what differs from `sim` is the wire's
// quantisation (RDT counts; SMP binary32 degrees and amps and the driver's 0.005 deg deadband).
//
// Set-up. A real driver's configure()/activate() block on its wire (RDT waits for the first
// record, SMP for replies and fresh streamed states), so they run in a worker thread while the
// calling thread pumps the emulators (runWhilePumping). The world does not step during set-up;
// the emulators' clock does, on the wall clock (so an SMP stream keeps delivering while the
// driver waits for a fresh state). The run's emulator clock is then `offset + t_sim`, with the
// offset the set-up clock rounded up to a whole second, so every period that divides 1 s (RDT
// 1..1000 Hz divisors, SMP stream periods) has its grid on the simulation's milliseconds.
//
// Wall-clock timeouts. The drivers' own timeouts (RDT and SMP: 100 ms without data ->
// kDisconnected) run on the wall clock whatever `now` they are given (drivers/rdt/README.md,
// drivers/smp/README.md), and they are left so: the point of --emulate is the real driver,
// unchanged. In lockstep the wire delivers a record every 2 ms and a state every 10 ms of
// *simulated* time, so running faster than real time (the engine runs 2-10x) only shortens the
// wall-clock gaps, and no timeout trips while the process runs at more than 1/50 (RDT) or 1/10
// (SMP) of real time. A process stopped for 100 ms (a debugger, a machine so loaded that it is
// descheduled that long) does see one, as it would with a real device: the RDT driver then
// reports kDisconnected for that cycle and asks for the stream again; SmpHand's write() judges
// staleness without reading, so a stall of 10 simulated ms taking 100 ms of wall time costs one
// stream request, which the emulator answers with the same state (the data are unchanged). Both
// count `restarts` (the run's wire_* figures). Measured on a 0.6 s emulated run: none at 1x real
// time; 7 SMP requests at --realtime=0.1, 59 (one per hand period) at 0.05 and 0.02; no RDT
// restart down to 0.02; the same verdicts throughout. The stations judge freshness themselves on
// simulated time (F/T sequence numbers, stations.hpp), so a broken wire is seen within their
// simulated timeouts whatever the wall clock does.
//
// SmpHand's wall-clock command rate limit (5 ms per module) would throttle a run 10x faster than
// real time to a tenth of its command rate in simulated time; under --emulate the engine sets it
// to 0 and relies on the avatar station's 100 Hz hand period, which keeps the bus budget of
// drivers/smp/README.md in simulated time.
//
// Thread use: pump() and every source/physics call run in the engine's thread only; the worker
// thread of runWhilePumping touches only the driver (its socket).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "drivers/rdt/rdt_emulator.hpp"
#include "drivers/sim/sim_ft_sensor.hpp"
#include "drivers/sim/sim_hand.hpp"
#include "drivers/sim/world.hpp"
#include "drivers/smp/smp_emulator.hpp"
#include "drivers/svh/svh_emulator.hpp"

namespace hil::devices {

using controllers::TimeNs;

/// The newest sample of a SimFtSensor as an RDT sample: its S_F [N, Nm] with status 0, or
/// kStatusNoSample (and zeros) while the sensor reports anything but Ok (before its first
/// sample, when inactive). Read at the world's time. Real-time: noexcept, no allocation.
class SimFtSampleSource {
 public:
  SimFtSampleSource(sim::SimFtSensor& sensor, const sim::World& world) noexcept
      : sensor_(&sensor), world_(&world) {}
  [[nodiscard]] drivers::rdt::RdtSample operator()(TimeNs t_emulator) const noexcept;

 private:
  sim::SimFtSensor* sensor_;
  const sim::World* world_;
};

/// SMP module mechanics from a SimHand: module i drives channel i. A drive's target [deg from
/// the open stop] becomes the channel target [rad] (clamped to the channel's range: the SimHand
/// refuses a command outside it, a module's soft limits would too), written at once
/// (command()) and again each tick; each tick reads the hand's published state: position
/// [deg], current [A], velocity [deg/s] from the change since the previous tick. The SimHand's
/// own set-point limiter and current model replace the drive's speed and current limit. The
/// modules must start referenced (the SimHand homes at configure: 0 = open); a reference run
/// would never see the stop current. Real-time: noexcept, no allocation.
class SimHandModulePhysics final : public drivers::smp::ModulePhysics {
 public:
  SimHandModulePhysics(sim::SimHand& hand, const sim::World& world) noexcept
      : hand_(&hand), world_(&world) {}
  void step(std::span<const drivers::smp::ModuleDrive> drive) override;
  void measure(std::span<drivers::smp::ModuleMeasure> out) const override;
  void command(std::span<const drivers::smp::ModuleDrive> drive) override;

 private:
  sim::SimHand* hand_;
  const sim::World* world_;
  std::array<drivers::smp::ModuleMeasure, controllers::kMaxHandChannels> measured_{};
  TimeNs t_measured_{-1};  // world time of measured_ [ns]; -1: none yet
};

/// A simulated device served to a client on another thread (hil/devices/sim_arm_port.hpp),
/// pumped like the wire emulators: pumpCommands before each physics step, pump after it and
/// during set-up. Real-time: both noexcept, no allocation.
class PumpedDevice {
 public:
  virtual ~PumpedDevice() = default;
  virtual void pumpCommands() noexcept = 0;
  virtual void pump() noexcept = 0;
};

/// SVH channel mechanics from a SimHand (kind SVH: the SVH driver's nine channels, in its
/// order), for the pumped SvhEmulator of `hil emulate svh://` (standalone.hpp) and of
/// `hil run --emulate` (registry.cpp).
///
/// Encoder. Channel i's travel, in ticks u from its hard stop (u >= 0), is the hard stop itself,
/// then u0 ticks to the open soft limit (u0 = -max_offset for homing direction +1, min_offset
/// for -1: svh_protocol.hpp's home settings), then the soft range, which is the SimHand's
/// 0..range: q = (u - u0) k with k = range / (max_offset - min_offset) [rad/tick]. The encoder
/// reads h - direction u, with h chosen so that it reads 0 where the channel is at power-on
/// (the SimHand's start: its idle position), as an incremental encoder does.
/// Dynamics. Targets in the soft range go to the SimHand (clamped to its range; its set-point
/// limiter, speeds, currents and contacts apply), and its positions and currents come back
/// (A -> mA; the sign that of the motion in ticks: -direction x the SimHand's). The u0 ticks
/// below the open soft limit, which the SimHand does not have, are modelled as
/// SimpleChannelPhysics models a channel: a target there first opens the SimHand to 0, then
/// moves at dwmx ticks per step, free-motion current 0.3 x limit x error / 5000 ticks capped at
/// 0.3 x limit, and pressing into the hard stop the limit: what homing looks for. A disabled
/// channel holds, current 0.
/// Set-up. While the world's time stays where it was at construction (`hil run --emulate`
/// configures the drivers before the world moves), the soft range is modelled here too, and
/// every target is reached in one step (currents as above, from the error after the step):
/// the SimHand is neither read nor commanded. Homing opens each channel, finds the hard stop
/// and drives it to its idle position, which is where the SimHand starts, so the model ends
/// where the SimHand is, whatever the wall clock did during set-up (the run's recording must
/// not depend on it); from the first step of a moving world on, the SimHand is the channel.
/// Emulator thread (pump) only; the hand must be active.
class SimHandChannelPhysics final : public drivers::svh::ChannelPhysics {
 public:
  /// Reads the hand's start positions (at the world's time) for the encoder's zero.
  SimHandChannelPhysics(sim::SimHand& hand, const sim::World& world);
  void step(const drivers::svh::ChannelDrive& drive) override;
  /// Targets in the soft range reach the SimHand before the world's next step, as a simulated
  /// hand's write() does (the wire then adds no delay in simulated time to the command).
  void command(const drivers::svh::ChannelDrive& drive) override;
  void measure(std::array<std::int32_t, drivers::svh::kChannels>& position_ticks,
               std::array<std::int16_t, drivers::svh::kChannels>& current_mA) const override;

 private:
  using Channels = std::array<double, drivers::svh::kChannels>;
  sim::SimHand* hand_;
  const sim::World* world_;
  Channels hard_stop_{};  // h: the encoder at the hard stop [ticks]
  Channels u_low_{};      // [ticks from the hard stop] 0..u0, u0 while the SimHand is in range
  Channels q_{};          // the SimHand's position [rad]
  Channels current_{};    // [mA], in the encoder's sense
  controllers::HandCommand command_;
  TimeNs t_setup_;    // [ns] the world's time at construction
  bool setup_{true};  // the world has not moved since construction
};

/// An emulator as a bench owns it: pumped through the EmulatorSet it was added to, and
/// faultable by the tests' emulator faults (RunOptions::emulator_faults). Off the loop.
class EmulatorHandle {
 public:
  virtual ~EmulatorHandle() = default;
  /// Stops answering and streaming, as a device that hangs does; the socket stays open.
  virtual void setSilent(bool silent) = 0;
  /// Closes the emulator's end, as a device that is unplugged.
  virtual void stop() = 0;
};

template <typename Emulator>
class OwnedEmulator final : public EmulatorHandle {
 public:
  explicit OwnedEmulator(std::unique_ptr<Emulator> emulator) : emulator_(std::move(emulator)) {}
  [[nodiscard]] Emulator& get() noexcept { return *emulator_; }
  void setSilent(bool silent) override { emulator_->setSilent(silent); }
  void stop() override { emulator_->stop(); }

 private:
  std::unique_ptr<Emulator> emulator_;
};

/// The emulators of one bench and their clock (see the file comment).
class EmulatorSet {
 public:
  void add(drivers::rdt::RdtEmulator& emulator) { rdt_.push_back(&emulator); }
  void add(drivers::smp::SmpEmulator& emulator) { smp_.push_back(&emulator); }
  void add(drivers::svh::SvhEmulator& emulator) { svh_.push_back(&emulator); }
  void add(PumpedDevice& device) { pumped_.push_back(&device); }
  [[nodiscard]] bool empty() const noexcept {
    return rdt_.empty() && smp_.empty() && svh_.empty() && pumped_.empty();
  }

  /// Off the loop. Runs `work` (a driver's configure and activate) in a worker thread while this
  /// thread pumps every emulator on the set-up clock (the wall clock, every 100 us); returns
  /// when `work` does and rethrows what it threw.
  void runWhilePumping(const std::function<void()>& work);

  /// From here on the emulators' clock is `offset + t_sim` (call once, before the first cycle).
  void startRun() noexcept;
  /// Real-time. Pumps every emulator at simulated time `t_sim` [ns] (after startRun()): after
  /// each physics step, and once before the first cycle.
  void pump(TimeNs t_sim) noexcept;
  /// Real-time. Before a physics step at `t_sim`: pumps the emulators whose simulated device
  /// takes commands (SMP, SVH), so what the cycle wrote reaches it before the step. An RDT sensor
  /// takes none the step could use; its requests are answered by the pump after the step.
  void pumpCommands(TimeNs t_sim) noexcept;
  /// The emulators' clock at simulated time `t_sim` [ns].
  [[nodiscard]] TimeNs emulatorTime(TimeNs t_sim) const noexcept { return offset_ + t_sim; }

 private:
  void pumpAt(TimeNs t_emulator) noexcept;

  std::vector<drivers::rdt::RdtEmulator*> rdt_;
  std::vector<drivers::smp::SmpEmulator*> smp_;
  std::vector<drivers::svh::SvhEmulator*> svh_;
  std::vector<PumpedDevice*> pumped_;
  TimeNs setup_clock_{0};  // [ns] wall time spent pumping during set-up
  TimeNs offset_{0};       // [ns] emulator time at t_sim = 0
};

/// Whether the host part of an hexe:// or netft:// URI is taken literally by --emulate: only
/// "127.0.0.1" (the emulator binds IPv4 loopback; a name such as localhost may resolve to ::1
/// first). Any other host is replaced by 127.0.0.1 and a free port.
[[nodiscard]] bool isLiteralLoopback(const std::string& host) noexcept;

/// `uri` with its authority (host[:port]) replaced by 127.0.0.1:port, scheme and query kept.
[[nodiscard]] std::string withLoopbackAuthority(const std::string& uri, std::uint16_t port);

}  // namespace hil::devices
