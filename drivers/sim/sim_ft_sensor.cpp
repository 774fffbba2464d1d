#include "drivers/sim/sim_ft_sensor.hpp"

#include <numbers>
#include <stdexcept>

namespace hil::sim {

using drivers::Status;

SimFtSensor::SimFtSensor(World& world, std::string name, SimFtSensorConfig config)
    : FtSensor(std::move(name)), world_(world), config_(std::move(config)), rng_(config_.seed) {
  if (config_.period <= 0 || config_.period % kStepNs != 0) {
    throw std::invalid_argument("SimFtSensor: period must be a positive multiple of 1 ms");
  }
  const double Ts = static_cast<double>(config_.period) * 1e-9;
  // First-order low-pass, discretised like libfranka's: Ts / (Ts + 1 / (2 pi fc)).
  alpha_ = Ts / (Ts + 1.0 / (2.0 * std::numbers::pi * config_.cutoff_hz));
}

SimFtSensor::~SimFtSensor() {
  if (hooked_) world_.removeStepHook(*this);
}

void SimFtSensor::onConfigure() {
  arm_ = world_.arm(config_.arm_base_link);
  const ArmInfo& info = world_.armInfo(arm_);
  if (info.ft_sensor_frame.empty()) {
    throw drivers::ConfigurationError(name() + ": arm '" + info.base_link +
                                      "' has no *ft_sensor_frame link");
  }
  sensor_frame_ = world_.body(info.scope + info.ft_sensor_frame);
  world_.addStepHook(*this);
  hooked_ = true;
}

void SimFtSensor::onShutdown() noexcept {
  if (hooked_) world_.removeStepHook(*this);
  hooked_ = false;
}

void SimFtSensor::beforeStep(TimeNs t_end) noexcept {
  if (t_end % config_.period == 0) world_.requestSensorWrench(arm_);
}

void SimFtSensor::afterStep(TimeNs t_end) noexcept {
  if (t_end % config_.period != 0) return;  // the sensor samples at its own rate
  Vector6d W_F;
  world_.sensorWrench_W(arm_, W_F);
  const Eigen::Matrix3d R_SW = world_.pose(sensor_frame_).linear().transpose();
  S_F_true_.head<3>() = R_SW * W_F.head<3>();
  S_F_true_.tail<3>() = R_SW * W_F.tail<3>();
  if (!streaming_) return;
  if (!have_sample_) {
    S_F_filtered_ = S_F_true_;  // a sensor that has been running: its filter has settled
  } else {
    S_F_filtered_ += alpha_ * (S_F_true_ - S_F_filtered_);
  }
  for (int i = 0; i < 6; ++i) {
    const double std_dev = i < 3 ? config_.force_noise_std : config_.torque_noise_std;
    const auto j = static_cast<std::size_t>(i);
    sample_.S_F[j] = S_F_filtered_[i] + config_.bias[j] + std_dev * rng_.normal();
  }
  ++sample_.sequence;
  sample_.time = t_end;
  have_sample_ = true;
}

Status SimFtSensor::doRead(TimeNs now, controllers::WrenchSample& sample) {
  if (!have_sample_) return Status::Disconnected("no sample received yet");
  if (now - sample_.time > config_.timeout) {
    sample = sample_;
    return Status::Disconnected("no sample within the sensor timeout");
  }
  sample = sample_;
  return Status::Ok();
}

}  // namespace hil::sim
