#include "hil/devices/emulation.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <thread>

#include "drivers/monotonic_clock.hpp"
#include "drivers/smp/smp_hand.hpp"

namespace hil::devices {

using drivers::smp::kDegPerRad;
using drivers::smp::ModuleDrive;
using drivers::smp::ModuleMeasure;

// --- F/T -------------------------------------------------------------------------------------

drivers::rdt::RdtSample SimFtSampleSource::operator()(TimeNs /*t_emulator*/) const noexcept {
  controllers::WrenchSample sample;
  if (!sensor_->read(world_->time(), sample).ok()) return {{}, drivers::rdt::kStatusNoSample};
  return {sample.S_F, 0};
}

// --- SMP modules -----------------------------------------------------------------------------

void SimHandModulePhysics::command(std::span<const ModuleDrive> drive) {
  controllers::HandCommand c;
  // Channels beyond the drive (none for the SIH's 5 modules) keep their measured position.
  for (std::size_t i = 0; i < hand_->channelCount(); ++i) {
    c.position_d[i] = measured_[i].position_deg / kDegPerRad;
  }
  for (std::size_t i = 0; i < drive.size() && i < hand_->channelCount(); ++i) {
    const double max = hand_->channel(i).position_max;
    c.position_d[i] = std::clamp(drive[i].target_deg / kDegPerRad, 0.0, max);
  }
  (void)hand_->write(world_->time(), c);  // refused only while inactive: nothing to drive then
}

void SimHandModulePhysics::step(std::span<const ModuleDrive> drive) {
  command(drive);
  controllers::HandState state;
  const TimeNs t = world_->time();
  if (!hand_->read(t, state).ok()) return;  // keep the last measurement
  const double dt = t_measured_ >= 0 ? static_cast<double>(t - t_measured_) * 1e-9 : 0.0;
  for (std::size_t i = 0; i < state.channel_count && i < measured_.size(); ++i) {
    ModuleMeasure& m = measured_[i];
    const double position_deg = state.position[i] * kDegPerRad;
    if (dt > 0.0) m.velocity_deg_s = (position_deg - m.position_deg) / dt;  // same instant: kept
    m.position_deg = position_deg;
    m.current_A = state.current[i];
  }
  t_measured_ = t;
}

void SimHandModulePhysics::measure(std::span<ModuleMeasure> out) const {
  for (std::size_t i = 0; i < out.size() && i < measured_.size(); ++i) out[i] = measured_[i];
}

// --- SVH channels ----------------------------------------------------------------------------

namespace {

namespace svh = drivers::svh;

/// Ticks from the hard stop to the open soft limit (u0).
double openOffsetTicks(const svh::HomeSettings& home) {
  return static_cast<double>(home.direction > 0 ? -home.max_offset : home.min_offset);
}

/// |ticks2rad| [rad/tick].
double radPerTick(const svh::HomeSettings& home) { return std::fabs(svh::ticksToRadFactor(home)); }

/// Larger than any channel's travel [ticks]: a set-up step goes all the way.
constexpr double kSetupStepTicks = 1e9;

}  // namespace

SimHandChannelPhysics::SimHandChannelPhysics(sim::SimHand& hand, const sim::World& world)
    : hand_(&hand), world_(&world), t_setup_(world.time()) {
  controllers::HandState state;
  (void)hand_->read(world_->time(), state);  // a hand that reports nothing starts at 0
  for (std::size_t i = 0; i < svh::kChannels; ++i) {
    const svh::HomeSettings& home = svh::kChannelSpecs[i].home;
    q_[i] = std::max(0.0, state.position[i]);
    u_low_[i] = openOffsetTicks(home);
    // The encoder reads 0 at power-on: 0 = h - direction (u0 + q / k).
    hard_stop_[i] = home.direction * (u_low_[i] + q_[i] / radPerTick(home));
    command_.position_d[i] = q_[i];
  }
}

void SimHandChannelPhysics::step(const svh::ChannelDrive& drive) {
  if (setup_ && world_->time() != t_setup_) setup_ = false;  // the world moves: the run began
  controllers::HandState state;
  const bool fresh = !setup_ && hand_->read(world_->time(), state).ok();
  for (std::size_t i = 0; i < svh::kChannels; ++i) {
    const svh::HomeSettings& home = svh::kChannelSpecs[i].home;
    const double d = home.direction;
    const double u0 = openOffsetTicks(home);
    const double k = radPerTick(home);
    const double limit = static_cast<double>(drive.current_limit_mA[i]);
    if (fresh) q_[i] = std::max(0.0, state.position[i]);
    const double hand_mA = fresh ? -d * state.current[i] * 1000.0 : 0.0;
    if (!drive.enabled[i]) {
      command_.position_d[i] = q_[i];  // the motor is off: the channel stays where it is
      current_[i] = 0.0;
      continue;
    }
    const double target = static_cast<double>(drive.target_ticks[i]);
    const double u_target = d * (hard_stop_[i] - target);
    const double position = hard_stop_[i] - d * (u_low_[i] + q_[i] / k);
    const double cap = svh::SimpleChannelPhysics::kFreeCurrentFraction * limit;
    const double free_mA = std::clamp(
        svh::SimpleChannelPhysics::kCurrentPerErrorTick * limit * (target - position), -cap, cap);
    // In set-up a channel reaches its target in one step (header): the state set-up ends in
    // then depends on the driver's last targets only, not on how many steps the wall clock ran.
    const double max_step =
        setup_ ? kSetupStepTicks : std::max(0.0, static_cast<double>(drive.dwmx[i]));
    const double q_step = max_step * k;  // [rad]
    if (u_target >= u0) {
      if (u_low_[i] < u0) {  // back up to the open soft limit first
        u_low_[i] = std::min(u0, u_low_[i] + max_step);
        command_.position_d[i] = 0.0;
        current_[i] = free_mA;
      } else {
        command_.position_d[i] =
            std::clamp((u_target - u0) * k, 0.0, hand_->channel(i).position_max);
        if (setup_) q_[i] += std::clamp(command_.position_d[i] - q_[i], -q_step, q_step);
        current_[i] = setup_ ? free_mA : hand_mA;
      }
    } else if (q_[i] > 0.0) {  // open the simulated hand to its 0 first
      command_.position_d[i] = 0.0;
      if (setup_) q_[i] = std::max(0.0, q_[i] - q_step);
      current_[i] = setup_ ? free_mA : hand_mA;
    } else {
      command_.position_d[i] = 0.0;
      const double goal = std::max(u_target, 0.0);
      u_low_[i] += std::clamp(goal - u_low_[i], -max_step, max_step);
      const bool blocked = u_target < 0.0 && u_low_[i] <= 0.0;
      current_[i] = blocked ? (target > position ? limit : -limit) : free_mA;
    }
    if (setup_ && std::fabs(current_[i]) < limit) {  // free motion: the error left after the step
      const double after = hard_stop_[i] - d * (u_low_[i] + q_[i] / k);
      current_[i] = std::clamp(
          svh::SimpleChannelPhysics::kCurrentPerErrorTick * limit * (target - after), -cap, cap);
    }
  }
  if (!setup_) (void)hand_->write(world_->time(), command_);  // refused only while inactive
}

void SimHandChannelPhysics::command(const svh::ChannelDrive& drive) {
  // Also in set-up: the world does not step then, so only the last set point before its first
  // step moves the SimHand, and that is the run's first command (cycle 0 writes before it).
  for (std::size_t i = 0; i < svh::kChannels; ++i) {
    const svh::HomeSettings& home = svh::kChannelSpecs[i].home;
    const double u_target =
        home.direction * (hard_stop_[i] - static_cast<double>(drive.target_ticks[i]));
    const double u0 = openOffsetTicks(home);
    // Only a channel in its soft range takes the SimHand's set point (step() has the rest).
    if (!drive.enabled[i] || u_target < u0 || u_low_[i] < u0) continue;
    command_.position_d[i] =
        std::clamp((u_target - u0) * radPerTick(home), 0.0, hand_->channel(i).position_max);
  }
  (void)hand_->write(world_->time(), command_);  // refused only while inactive
}

void SimHandChannelPhysics::measure(std::array<std::int32_t, svh::kChannels>& position_ticks,
                                    std::array<std::int16_t, svh::kChannels>& current_mA) const {
  for (std::size_t i = 0; i < svh::kChannels; ++i) {
    const double k = radPerTick(svh::kChannelSpecs[i].home);
    const double d = svh::kChannelSpecs[i].home.direction;
    position_ticks[i] =
        static_cast<std::int32_t>(std::lround(hard_stop_[i] - d * (u_low_[i] + q_[i] / k)));
    current_mA[i] =
        static_cast<std::int16_t>(std::lround(std::clamp(current_[i], -32767.0, 32767.0)));
  }
}

// --- the set ---------------------------------------------------------------------------------

void EmulatorSet::runWhilePumping(const std::function<void()>& work) {
  std::atomic<bool> done{false};
  std::exception_ptr error;
  std::thread worker([&] {
    try {
      work();
    } catch (...) {
      error = std::current_exception();
    }
    done.store(true, std::memory_order_release);
  });
  TimeNs t_wall = drivers::monotonicNs();
  while (!done.load(std::memory_order_acquire)) {
    const TimeNs t = drivers::monotonicNs();
    setup_clock_ += t - t_wall;  // the world stands still; the wire's clock runs on
    t_wall = t;
    pumpAt(setup_clock_);
    drivers::sleepNs(100'000);
  }
  worker.join();
  if (error) std::rethrow_exception(error);
}

void EmulatorSet::startRun() noexcept {
  constexpr TimeNs kSecond = controllers::kNsPerSecond;
  offset_ = (setup_clock_ / kSecond + 1) * kSecond;
}

void EmulatorSet::pump(TimeNs t_sim) noexcept { pumpAt(offset_ + t_sim); }

void EmulatorSet::pumpCommands(TimeNs t_sim) noexcept {
  for (drivers::smp::SmpEmulator* e : smp_) e->pump(offset_ + t_sim);
  for (drivers::svh::SvhEmulator* e : svh_) e->pump(offset_ + t_sim);
  for (PumpedDevice* d : pumped_) d->pumpCommands();
}

void EmulatorSet::pumpAt(TimeNs t_emulator) noexcept {
  for (drivers::rdt::RdtEmulator* e : rdt_) e->pump(t_emulator);
  for (drivers::smp::SmpEmulator* e : smp_) e->pump(t_emulator);
  for (drivers::svh::SvhEmulator* e : svh_) e->pump(t_emulator);
  for (PumpedDevice* d : pumped_) d->pump();
}

// --- URIs ------------------------------------------------------------------------------------

bool isLiteralLoopback(const std::string& host) noexcept { return host == "127.0.0.1"; }

std::string withLoopbackAuthority(const std::string& uri, std::uint16_t port) {
  const std::size_t scheme_end = uri.find("://");
  const std::size_t start = scheme_end == std::string::npos ? 0 : scheme_end + 3;
  const std::size_t end = uri.find_first_of("/?", start);
  const std::string rest = end == std::string::npos ? std::string() : uri.substr(end);
  return uri.substr(0, start) + "127.0.0.1:" + std::to_string(port) + rest;
}

}  // namespace hil::devices
