// SimFtSensor: the wrist F/T sensor (OnRobot HEX-E) between flange and hand, in the Bullet world.
//
// Measurement: the wrench the hand (everything beyond `*_ft_sensor_frame`, a separate fixed link
// of the arm's multibody) exerts on the sensor: its weight, its inertial forces, every contact
// on the hand and every push on it, expressed in S with the moment about S's origin. The world
// computes it by Newton-Euler of the hand over the physics step (World::sensorWrench_W): gravity,
// the contact solver's impulses on the hand, the external forces applied to it, minus m a_c and
// I alpha + omega x I omega from Bullet's link velocities before and after the step. Bullet's own
// joint reaction (btMultiBodyJointFeedback) is not used: in Debian's Bullet 3.24 it is wrong when
// joint torques are applied and while the arm moves (bullet3 #2966, #4451; fixed upstream by
// #4583), so a torque-controlled arm holding still read 15-22 N for a 1 kg hand.
//
// Then, as the sensor does it: sampled at 500 Hz (every 2nd physics step), a first-order 15 Hz
// low-pass on the sensor side, seeded Gaussian noise, and a constant bias. The weight of the
// hand is *not* removed (the F/T calibration's job).
//
// The World must outlive the sensor.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "drivers/ft_sensor.hpp"
#include "drivers/sim/rng.hpp"
#include "drivers/sim/world.hpp"

namespace hil::sim {

struct SimFtSensorConfig {
  std::string arm_base_link{"panda_link0"};  ///< the arm whose wrist carries the sensor
  TimeNs period{2'000'000};                  ///< sampling period [ns] (500 Hz)
  double cutoff_hz{15.0};                    ///< the sensor-side low-pass [Hz]
  double force_noise_std{0.05};              ///< [N], per axis, white, after the filter
  double torque_noise_std{0.002};            ///< [Nm]
  std::array<double, 6> bias{};              ///< constant offset [N, N, N, Nm, Nm, Nm]
  std::uint64_t seed{1};                     ///< noise seed (sim::Rng: same on every platform)
  TimeNs timeout{10'000'000};                ///< read() reports kDisconnected after this [ns]
};

class SimFtSensor final : public drivers::FtSensor, private StepHook {
 public:
  SimFtSensor(World& world, std::string name, SimFtSensorConfig config);
  ~SimFtSensor() override;

  /// Fault injection, real-time: stop (false) or resume the sample stream.
  void setStreaming(bool on) noexcept { streaming_ = on; }
  /// The noiseless, unfiltered, unbiased wrench at the last sampling instant, in S [N, Nm].
  [[nodiscard]] const Vector6d& trueWrench_S() const noexcept { return S_F_true_; }

 protected:
  void onConfigure() override;
  void onActivate() override {}
  void onShutdown() noexcept override;
  [[nodiscard]] drivers::Status doRead(TimeNs now, controllers::WrenchSample& sample) override;

 private:
  void beforeStep(TimeNs t_end) noexcept override;
  void afterStep(TimeNs t_end) noexcept override;

  World& world_;
  SimFtSensorConfig config_;
  ArmId arm_;
  BodyId sensor_frame_;
  bool hooked_{false};
  bool streaming_{true};
  bool have_sample_{false};
  double alpha_{1.0};
  Vector6d S_F_true_{Vector6d::Zero()};
  Vector6d S_F_filtered_{Vector6d::Zero()};
  controllers::WrenchSample sample_;
  Rng rng_;
};

}  // namespace hil::sim
