#include "hil/devices/emulation.hpp"

#include <algorithm>
#include <atomic>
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
  for (PumpedDevice* d : pumped_) d->pumpCommands();
}

void EmulatorSet::pumpAt(TimeNs t_emulator) noexcept {
  for (drivers::rdt::RdtEmulator* e : rdt_) e->pump(t_emulator);
  for (drivers::smp::SmpEmulator* e : smp_) e->pump(t_emulator);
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
