// `hil calibrate-ft` on a self-clocked arm: the command (hil/cli/calibrate_command.hpp) with
// `--arm fci://...` drives the real FCI driver (drivers/fci) over the libfranka stand-in, whose
// robot is a simulated Panda served by a SimArmPort, and `--ft hexe://...` the real RDT driver
// against the standalone RDT emulator (hil/devices/standalone.hpp) of the same world, over
// loopback UDP. A thread here plays the robot's side: it steps that world at 1 kHz against
// wall-clock deadlines, as `hil emulate` does. The procedure runs inside the driver's own
// loop's callback (calibration::runCalibrationSelfClocked).
//
// What is checked, against figures fixed before the run: the file holds the sensor bias the
// emulator was given and the mass and centre of mass of what panda_ft_hand.urdf has beyond the
// sensor (hand_base: 1 kg at 0.06 m on the sensor's z axis), within the noise's bounds below;
// the procedure took about the wall time it says (it really ran on the device's clock); and
// the command's refusals for real devices name what is wrong and move nothing.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>

#include <unistd.h>

#include "drivers/fci/franka_api.hpp"
#include "drivers/monotonic_clock.hpp"
#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/world.hpp"
#include "hil/calibration/calibration_file.hpp"
#include "hil/cli/calibrate_command.hpp"
#include "hil/devices/registry.hpp"
#include "hil/devices/sim_arm_port.hpp"
#include "hil/devices/standalone.hpp"
#include "tests/support/franka_shim/sim_robot.hpp"

namespace hil {
namespace {

const std::string kRoot = HIL_SOURCE_DIR;
const char* kRobotAddress = "127.0.0.9";

devices::DeviceInstance fciOverTheStandIn(const devices::DeviceContext& c) {
  devices::DeviceInstance d;
  auto driver =
      std::make_unique<drivers::fci::FciArm>(c.name, drivers::fci::FciArmConfig{c.uri, {}});
  d.arm = driver.get();
  d.driver = std::move(driver);
  return d;
}

devices::DeviceInstance noEmulator(const devices::DeviceContext& c) {
  throw devices::DeviceError(c.what + ": not in this test");
}

/// The robot's side: a world with the Panda and its wrist sensor behind the RDT emulator, and
/// the arm behind the stand-in, stepped at 1 kHz on the wall clock by its own thread.
class RobotSide {
 public:
  explicit RobotSide(const std::array<double, 6>& bias) {
    devices::StandaloneOptions o;
    o.urdf_path = kRoot + "/fixtures/urdf/panda_ft_hand.urdf";
    o.ft_bias = bias;
    o.seed = 5;
    host_ = std::make_unique<devices::StandaloneEmulators>(o);
    host_->serve("hexe://127.0.0.1:0");
    const std::string line = host_->devices().front()->endpoint();  // "hexe: 127.0.0.1:PORT"
    ft_uri_ = "hexe://" + line.substr(line.find(' ') + 1);
    sim::SimArmConfig arm;
    arm.base_link = host_->armBaseLink();
    twin_ = std::make_unique<sim::SimArm>(host_->world(), "robot", arm);
    twin_->configure();
    twin_->activate();
    port_ = std::make_unique<devices::SimArmPort>(*twin_);
    robot_ = std::make_unique<franka_shim::SimRobot>(*port_, *twin_);
    robot_->registerAt(kRobotAddress);
    thread_ = std::thread([this] {
      drivers::TimeNs deadline = drivers::monotonicNs();
      while (!stop_.load(std::memory_order_relaxed)) {
        deadline += 1'000'000;
        drivers::sleepUntilNs(deadline);
        port_->pumpCommands(host_->world().time());
        host_->step();
        port_->pump(host_->world().time());
      }
    });
  }
  ~RobotSide() {
    stop_.store(true);
    thread_.join();
  }
  [[nodiscard]] const std::string& ftUri() const { return ft_uri_; }

 private:
  std::unique_ptr<devices::StandaloneEmulators> host_;
  std::unique_ptr<sim::SimArm> twin_;
  std::unique_ptr<devices::SimArmPort> port_;
  std::unique_ptr<franka_shim::SimRobot> robot_;
  std::string ft_uri_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

cli::CalibrateFtOptions quickProcedure(const std::string& out) {
  cli::CalibrateFtOptions o;
  o.urdf_path = kRoot + "/fixtures/urdf/panda_ft_hand.urdf";
  o.arm = std::string("fci://") + kRobotAddress;
  o.sensor_name = "bench/wrist";
  o.out = out;
  o.timeout_s = 60.0;
  // Six of the default poses, spread over the set (the wrist's z axis down, sideways, forward
  // and up, and turned about itself), at a brisker pace than the default: enough to determine
  // bias, mass and centre of mass, in about 12 s.
  const std::vector<controllers::Vector7d> all = calibration::defaultCalibrationPoses();
  for (const std::size_t i : {2U, 6U, 8U, 11U, 13U, 17U}) o.routine.poses.push_back(all[i]);
  o.routine.max_joint_speed = 2.0;
  o.routine.min_move_time = 0.8;
  o.routine.settle_time = 0.3;
  return o;
}

TEST(CalibrateFtSelfClocked, AnFciArmAndItsWristSensorGiveTheBiasAndTheHand) {
  devices::ScopedFactoryOverride fci("fci", fciOverTheStandIn, noEmulator);
  const std::array<double, 6> bias{1.0, -2.0, 0.5, 0.1, 0.0, -0.05};
  RobotSide robot(bias);
  const std::string file =
      ::testing::TempDir() + "hil_cal_fci_" + std::to_string(::getpid()) + ".yaml";
  cli::CalibrateFtOptions o = quickProcedure(file);
  o.ft = robot.ftUri();
  std::ostringstream out, err;
  const drivers::TimeNs t0 = drivers::monotonicNs();
  ASSERT_EQ(cli::calibrateFtCommand(o, out, err), 0) << err.str();
  const double wall_s = static_cast<double>(drivers::monotonicNs() - t0) * 1e-9;

  std::cout << out.str();
  const calibration::CalibrationFile cal = calibration::readCalibrationFile(file);
  EXPECT_EQ(cal.sensor, "bench/wrist");
  EXPECT_EQ(cal.poses, 6);
  // Noise 0.05 N / 0.002 Nm per sample (SimFtSensor's defaults), 100 samples a pose: the pose
  // means carry 0.005 N / 0.0002 Nm; a six-pose fit spreads that over ten parameters, and the
  // arm's sway while sampling adds its part, so bounds of 0.05 N, 0.005 Nm, 2 % of the mass and
  // 5 mm are ten times what the noise alone gives and a tenth of what any real error (a wrong
  // frame, a missed gravity term) would.
  const controllers::FtCalibration& r = cal.result.calibration;
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(r.force_bias[k], bias[static_cast<std::size_t>(k)], 0.05) << "force " << k;
    EXPECT_NEAR(r.torque_bias[k], bias[static_cast<std::size_t>(k) + 3], 0.005) << "torque " << k;
  }
  EXPECT_NEAR(r.mass, 1.0, 0.02);
  EXPECT_NEAR(r.com_S.x(), 0.0, 0.005);
  EXPECT_NEAR(r.com_S.y(), 0.0, 0.005);
  EXPECT_NEAR(r.com_S.z(), 0.06, 0.005);
  // The arm's time the command reports is the wall time the procedure took (the stand-in's
  // robot is paced by the world's 1 kHz steps): within the set-up the wall time also holds.
  double arm_s = 0.0;
  const std::string text = out.str();
  ASSERT_EQ(
      std::sscanf(text.substr(text.rfind("# 6 poses in ")).c_str(), "# 6 poses in %lf", &arm_s), 1)
      << text;
  EXPECT_GT(arm_s, 5.0);
  EXPECT_LT(arm_s, wall_s);
  EXPECT_GT(arm_s, wall_s - 3.0);
  std::filesystem::remove(file);
}

TEST(CalibrateFtSelfClocked, RealDevicesNeedEachOtherAndWhatTheyNameMustExist) {
  devices::ScopedFactoryOverride fci("fci", fciOverTheStandIn, noEmulator);
  const std::string file = ::testing::TempDir() + "hil_cal_refused.yaml";
  cli::CalibrateFtOptions o = quickProcedure(file);
  const auto refused = [&o](const std::string& want) {
    std::ostringstream out, err;
    EXPECT_EQ(cli::calibrateFtCommand(o, out, err), 2) << err.str();
    EXPECT_NE(err.str().find(want), std::string::npos) << err.str();
  };
  o.ft = "sim";
  refused("needs the real sensor on its wrist");
  o.arm = "sim";
  o.ft = "hexe://127.0.0.1:1";
  refused("needs the real arm it is mounted on");
  o.arm = "hexe://127.0.0.1:1";
  refused("unknown arm URI");
  o.arm = std::string("fci://") + kRobotAddress;
  o.ft = "svh://";
  refused("unknown F/T sensor URI");
  o.ft = "hexe://127.0.0.1:99999";
  refused("port");
  o.ft = "hexe://127.0.0.1:1";
  o.urdf_path = kRoot + "/fixtures/urdf/none.urdf";
  refused("none.urdf");
  // Nobody at the robot's address: the driver's connect fails, named, nothing written.
  o.urdf_path = kRoot + "/fixtures/urdf/panda_ft_hand.urdf";
  refused(kRobotAddress);
  EXPECT_FALSE(std::filesystem::exists(file));
}

}  // namespace
}  // namespace hil
