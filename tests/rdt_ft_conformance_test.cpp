// The F/T conformance suite for RdtFtSensor against RdtEmulator on loopback, in wall time.
#include <memory>
#include <string>

#include "drivers/monotonic_clock.hpp"
#include "drivers/rdt/rdt_emulator.hpp"
#include "drivers/rdt/rdt_ft_sensor.hpp"
#include "tests/ft_conformance.hpp"

namespace hil::test {
namespace {

using drivers::rdt::RdtEmulator;
using drivers::rdt::RdtEmulatorConfig;

/// An emulated HEX-E at 500 Hz with 0.05 N / 0.002 Nm noise, and the driver pointed at it.
class RdtRig final : public FtRig {
 public:
  RdtRig() {
    config_.force_noise_std = 0.05;    // [N]
    config_.torque_noise_std = 0.002;  // [Nm]
    config_.seed = 7;
    emulator_ = std::make_unique<RdtEmulator>(config_);
    config_.port = emulator_->port();  // a reconnect comes back on the same port
    drivers::RdtFtSensorConfig c;
    c.uri = "hexe://127.0.0.1:" + std::to_string(config_.port);
    sensor_ = std::make_unique<drivers::RdtFtSensor>("rdt/ft", c);
  }
  ~RdtRig() override { sensor_.reset(); }  // stop the stream before the emulator goes

  drivers::FtSensor& sensor() override { return *sensor_; }
  controllers::TimeNs now() override { return drivers::monotonicNs(); }
  void advance(controllers::TimeNs dt) override { drivers::sleepNs(dt); }
  Wrench apply(const Wrench& S_F) override {
    config_.S_F_constant = S_F;
    if (emulator_) emulator_->setWrench(S_F);
    return S_F;
  }
  // Mean of 20 samples: sigma / sqrt(20) = 0.011 N, 0.00045 Nm; ~5 sigma, plus the 1e-4 N /
  // 1e-5 Nm quantisation of the HEX-E counts.
  Wrench tolerance() const override { return {0.06, 0.06, 0.06, 0.003, 0.003, 0.003}; }
  // No sensor-side filter is set; 10 ms lets records queued before apply() drain.
  controllers::TimeNs settleTime() const override { return 10 * kMs; }
  void disconnect() override { emulator_.reset(); }
  void reconnect() override { emulator_ = std::make_unique<RdtEmulator>(config_); }

 private:
  RdtEmulatorConfig config_;
  std::unique_ptr<RdtEmulator> emulator_;
  std::unique_ptr<drivers::RdtFtSensor> sensor_;
};

struct RdtRigFactory {
  static std::unique_ptr<FtRig> make() { return std::make_unique<RdtRig>(); }
};

using Factories = ::testing::Types<RdtRigFactory>;
INSTANTIATE_TYPED_TEST_SUITE_P(Rdt, FtConformance, Factories);

}  // namespace
}  // namespace hil::test
