// Fault injection between a device and its station (scenario actions `sensor_fault` and
// `device_fault`). Each wrapper is itself a device of the same kind, forwarding to the real or
// simulated one, so the stations cannot tell a scripted fault from a real one and the same
// faults work on a real sensor on the bench.
//
//   sensor_fault  bias     reading + value            (per component)
//                 noise    reading + N(0, value^2)    (seeded: the run's seed)
//                 dropout  the last good sample again, same sequence number (nothing new)
//                 stuck    the values at the fault's start, with fresh sequence numbers
//                 nan      every component NaN
//   device_fault  disconnect  read and write report kDisconnected
//                 stall       read returns the last state again, writes are swallowed
//
// A fault holds from its start to `until` (ns); a new fault of the same family replaces it.
// Real-time: everything on the loop is noexcept and allocation-free.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>

#include "drivers/arm.hpp"
#include "drivers/ft_sensor.hpp"
#include "drivers/glove.hpp"
#include "drivers/hand.hpp"
#include "hil/runtime/rng.hpp"
#include "hil/scenario/scenario.hpp"

namespace hil::engine {

using controllers::TimeNs;

inline constexpr TimeNs kForever = std::numeric_limits<TimeNs>::max();

/// The scripted faults of one device and the arithmetic of the value faults.
class FaultState {
 public:
  using SensorKind = scenario::SensorFaultAction::Kind;
  using DeviceKind = scenario::DeviceFaultAction::Kind;

  explicit FaultState(runtime::Rng rng) noexcept : rng_(rng) {}

  void setSensorFault(SensorKind kind, std::span<const double> value, TimeNs from,
                      TimeNs until) noexcept {
    sensor_active_ = true;
    sensor_kind_ = kind;
    sensor_from_ = from;
    sensor_until_ = until;
    stuck_captured_ = false;
    value_.fill(0.0);
    for (std::size_t i = 0; i < value.size() && i < value_.size(); ++i) value_[i] = value[i];
    // A scalar in the file fills every component.
    if (value.size() == 1) value_.fill(value[0]);
  }
  void setDeviceFault(DeviceKind kind, TimeNs from, TimeNs until) noexcept {
    device_active_ = true;
    device_kind_ = kind;
    device_from_ = from;
    device_until_ = until;
  }

  [[nodiscard]] bool disconnected(TimeNs now) const noexcept {
    return deviceActive(now) && device_kind_ == DeviceKind::kDisconnect;
  }
  [[nodiscard]] bool stalled(TimeNs now) const noexcept {
    return deviceActive(now) && device_kind_ == DeviceKind::kStall;
  }
  /// The dropout fault: hand back the previous sample unchanged.
  [[nodiscard]] bool droppingOut(TimeNs now) const noexcept {
    return sensorActive(now) && sensor_kind_ == SensorKind::kDropout;
  }

  /// Applies a value fault to `values` (the sample just read) in place.
  void apply(TimeNs now, std::span<double> values) noexcept {
    if (!sensorActive(now)) return;
    switch (sensor_kind_) {
      case SensorKind::kBias:
        for (std::size_t i = 0; i < values.size(); ++i) values[i] += at(i);
        break;
      case SensorKind::kNoise:
        for (std::size_t i = 0; i < values.size(); ++i) values[i] += at(i) * rng_.normal();
        break;
      case SensorKind::kStuck:
        if (!stuck_captured_) {
          std::copy_n(values.begin(), std::min(values.size(), stuck_.size()), stuck_.begin());
          stuck_captured_ = true;
        }
        for (std::size_t i = 0; i < values.size() && i < stuck_.size(); ++i) values[i] = stuck_[i];
        break;
      case SensorKind::kNan:
        for (double& v : values) v = std::numeric_limits<double>::quiet_NaN();
        break;
      case SensorKind::kDropout: break;  // handled by the wrapper (it needs the previous sample)
    }
  }

 private:
  [[nodiscard]] bool sensorActive(TimeNs now) const noexcept {
    return sensor_active_ && now >= sensor_from_ && now < sensor_until_;
  }
  [[nodiscard]] bool deviceActive(TimeNs now) const noexcept {
    return device_active_ && now >= device_from_ && now < device_until_;
  }
  [[nodiscard]] double at(std::size_t i) const noexcept {
    return i < value_.size() ? value_[i] : 0.0;
  }

  runtime::Rng rng_;
  bool sensor_active_{false};
  SensorKind sensor_kind_{SensorKind::kBias};
  TimeNs sensor_from_{0}, sensor_until_{0};
  std::array<double, 20> value_{};
  std::array<double, 20> stuck_{};
  bool stuck_captured_{false};
  bool device_active_{false};
  DeviceKind device_kind_{DeviceKind::kDisconnect};
  TimeNs device_from_{0}, device_until_{0};
};

inline constexpr const char* kInjectedDisconnect = "fault injected: disconnected";

/// The lifecycle forwarding every wrapper shares.
template <typename Base, typename Inner>
class FaultWrapper : public Base {
 public:
  FaultWrapper(Inner& inner, FaultState& faults)
      : Base(inner.name()), inner_(inner), faults_(faults) {}

 protected:
  void onConfigure() override {
    if (inner_.lifecycle() == drivers::Lifecycle::kUnconfigured) inner_.configure();
  }
  void onActivate() override {
    if (!inner_.active()) inner_.activate();
  }
  void onDeactivate() noexcept override { inner_.deactivate(); }
  void onShutdown() noexcept override { inner_.shutdown(); }

  /// Read through the faults; `values` selects the numbers a value fault changes.
  template <typename State, typename Values>
  drivers::Status faultyRead(TimeNs now, State& state, State& last, Values values) {
    if (faults_.disconnected(now)) return drivers::Status::Disconnected(kInjectedDisconnect);
    if (faults_.stalled(now) || faults_.droppingOut(now)) {
      state = last;
      return drivers::Status::Ok();
    }
    const drivers::Status s = inner_.read(now, state);
    if (s.ok()) {
      faults_.apply(now, values(state));
      last = state;
    }
    return s;
  }
  template <typename Command>
  drivers::Status faultyWrite(TimeNs now, const Command& command) {
    if (faults_.disconnected(now)) return drivers::Status::Disconnected(kInjectedDisconnect);
    if (faults_.stalled(now)) return drivers::Status::Ok();  // swallowed
    return inner_.write(now, command);
  }

  Inner& inner_;
  FaultState& faults_;
};

class FaultyFtSensor final : public FaultWrapper<drivers::FtSensor, drivers::FtSensor> {
 public:
  using FaultWrapper::FaultWrapper;
  void setSensorBias() override { inner_.setSensorBias(); }

 protected:
  drivers::Status doRead(TimeNs now, controllers::WrenchSample& sample) override {
    return faultyRead(now, sample, last_,
                      [](controllers::WrenchSample& s) { return std::span<double>(s.S_F); });
  }

 private:
  controllers::WrenchSample last_;
};

/// Value faults act on the 7 joint torque sensors (tau_J).
class FaultyArm final : public FaultWrapper<drivers::Arm, drivers::Arm> {
 public:
  using FaultWrapper::FaultWrapper;
  drivers::Status requestAutomaticErrorRecovery() noexcept override {
    return inner_.requestAutomaticErrorRecovery();
  }
  void setCollisionBehavior(const controllers::CollisionThresholds& thresholds) override {
    inner_.setCollisionBehavior(thresholds);
  }
  void setLoad(const drivers::ArmLoad& load) override { inner_.setLoad(load); }
  [[nodiscard]] drivers::Status pressUserStop(bool pressed) noexcept override {
    return inner_.pressUserStop(pressed);
  }
  [[nodiscard]] bool userStopScriptable() const noexcept override {
    return inner_.userStopScriptable();
  }
  [[nodiscard]] drivers::Clocking clocking() const noexcept override { return inner_.clocking(); }
  // A self-clocked arm's loop runs the inner driver; its sink reads and writes through this
  // wrapper, so faults apply to what the station sees as with a bench-clocked arm.
  void runSelfClocked(drivers::CycleSink& sink) override { inner_.runSelfClocked(sink); }
  void stopSelfClocked() noexcept override { inner_.stopSelfClocked(); }

 protected:
  drivers::Status doRead(TimeNs now, controllers::ArmState& state) override {
    return faultyRead(now, state, last_,
                      [](controllers::ArmState& s) { return std::span<double>(s.tau_J); });
  }
  drivers::Status doWrite(TimeNs now, const controllers::ArmCommand& command) override {
    return faultyWrite(now, command);
  }

 private:
  controllers::ArmState last_;
};

/// Value faults act on the channel currents (what the haptic brakes listen to).
class FaultyHand final : public FaultWrapper<drivers::Hand, drivers::Hand> {
 public:
  using FaultWrapper::FaultWrapper;
  [[nodiscard]] std::size_t channelCount() const noexcept override { return inner_.channelCount(); }
  [[nodiscard]] drivers::HandChannelInfo channel(std::size_t index) const noexcept override {
    return inner_.channel(index);
  }

 protected:
  drivers::Status doRead(TimeNs now, controllers::HandState& state) override {
    const std::size_t n = inner_.channelCount();
    return faultyRead(now, state, last_, [n](controllers::HandState& s) {
      return std::span<double>(s.current.data(), n);
    });
  }
  drivers::Status doWrite(TimeNs now, const controllers::HandCommand& command) override {
    return faultyWrite(now, command);
  }

 private:
  controllers::HandState last_;
};

/// Value faults act on the 20 finger angles.
class FaultyGlove final : public FaultWrapper<drivers::Glove, drivers::Glove> {
 public:
  using FaultWrapper::FaultWrapper;

 protected:
  drivers::Status doRead(TimeNs now, controllers::GloveState& state) override {
    return faultyRead(now, state, last_,
                      [](controllers::GloveState& s) { return std::span<double>(s.angle); });
  }
  drivers::Status doWrite(TimeNs now, const controllers::GloveCommand& command) override {
    return faultyWrite(now, command);
  }

 private:
  controllers::GloveState last_;
};

}  // namespace hil::engine
