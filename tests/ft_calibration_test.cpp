// F/T calibration against synthetic sensors whose parameters we chose: the estimate must
// recover them, the residuals must match the noise we added, and degenerate pose sets must be
// refused with a message that says what to do.
#include "controllers/ft_calibration.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace hil::controllers {
namespace {

constexpr double kG = 9.81;

// A sensor with known bias and load, read in a pose with gravity g_S, plus Gaussian noise.
struct SyntheticSensor {
  Vector3d force_bias{3.2, -1.5, 7.0};      // N: typical HEX-E offsets after mounting
  Vector3d torque_bias{0.11, -0.07, 0.02};  // Nm
  double mass = 1.37;                       // kg: SVH 1.3 kg + adapter
  Vector3d com_S{0.004, -0.006, 0.085};     // m: hand's COM ahead of the sensor face

  Vector6d read(const Vector3d& g_S, std::mt19937_64& rng, double sigma_F, double sigma_T) const {
    std::normal_distribution<double> nf(0.0, sigma_F), nt(0.0, sigma_T);
    const Vector3d weight = mass * g_S;
    Vector6d F;
    // Written out component by component (not with the code's cross product) as the check.
    F << force_bias.x() + weight.x() + nf(rng), force_bias.y() + weight.y() + nf(rng),
        force_bias.z() + weight.z() + nf(rng),
        torque_bias.x() + (com_S.y() * weight.z() - com_S.z() * weight.y()) + nt(rng),
        torque_bias.y() + (com_S.z() * weight.x() - com_S.x() * weight.z()) + nt(rng),
        torque_bias.z() + (com_S.x() * weight.y() - com_S.y() * weight.x()) + nt(rng);
    return F;
  }
};

std::vector<Vector3d> randomGravityDirections(int n, std::mt19937_64& rng) {
  std::normal_distribution<double> nd;
  std::vector<Vector3d> g;
  for (int i = 0; i < n; ++i) g.push_back(Vector3d(nd(rng), nd(rng), nd(rng)).normalized() * kG);
  return g;
}

TEST(FtCalibration, RecoversBiasMassAndComExactlyWithoutNoise) {
  std::mt19937_64 rng(1);
  const SyntheticSensor sensor;
  std::vector<FtCalibrationSample> samples;
  for (const Vector3d& g : randomGravityDirections(20, rng)) {
    samples.push_back({g, sensor.read(g, rng, 0.0, 0.0)});
  }
  const FtCalibrationResult r = calibrateFt(samples);
  EXPECT_NEAR((r.calibration.force_bias - sensor.force_bias).norm(), 0.0, 1e-10);
  EXPECT_NEAR((r.calibration.torque_bias - sensor.torque_bias).norm(), 0.0, 1e-10);
  EXPECT_NEAR(r.calibration.mass, sensor.mass, 1e-10);
  EXPECT_NEAR((r.calibration.com_S - sensor.com_S).norm(), 0.0, 1e-10);
  EXPECT_LT(r.rms_force_residual, 1e-10);
  EXPECT_LT(r.rms_torque_residual, 1e-10);
}

TEST(FtCalibration, TwentyNoisyPosesAsInThePaper) {
  // 100-sample means of a sensor with 0.1 N / 0.005 Nm noise have 0.01 N / 0.0005 Nm noise.
  const double sigma_F = 0.01, sigma_T = 0.0005;
  std::mt19937_64 rng(7);
  const SyntheticSensor sensor;
  std::vector<FtCalibrationSample> samples;
  for (const Vector3d& g : randomGravityDirections(20, rng)) {
    samples.push_back({g, sensor.read(g, rng, sigma_F, sigma_T)});
  }
  const FtCalibrationResult r = calibrateFt(samples);
  // Mass from 60 force equations with sigma 0.01 N over |g| = 9.81: std ~ 0.01/(9.81 sqrt(20/3))
  // ~ 4e-4 kg; allow 5 sigma.
  EXPECT_NEAR(r.calibration.mass, sensor.mass, 2e-3);
  EXPECT_NEAR((r.calibration.force_bias - sensor.force_bias).norm(), 0.0, 0.02);
  EXPECT_NEAR((r.calibration.com_S - sensor.com_S).norm(), 0.0, 1e-3);  // 1 mm
  // Least-squares residual RMS = sigma sqrt((m - p) / m) with m = 60 rows per block and p = 4
  // (force) or 6 (torque) parameters: about 0.966 sigma and 0.949 sigma.
  EXPECT_NEAR(r.rms_force_residual, sigma_F * std::sqrt(56.0 / 60.0), 0.35 * sigma_F);
  EXPECT_NEAR(r.rms_torque_residual, sigma_T * std::sqrt(54.0 / 60.0), 0.35 * sigma_T);
  // Compensation leaves only the noise.
  const Vector3d g(0, 0, -kG);
  const Vector6d residual = r.calibration.compensate(sensor.read(g, rng, 0, 0), g);
  EXPECT_LT(residual.head<3>().norm(), 0.05);
  EXPECT_LT(residual.tail<3>().norm(), 0.005);
}

TEST(FtCalibration, ThreeDistinctDirectionsSufficeTwoDoNot) {
  std::mt19937_64 rng(3);
  const SyntheticSensor sensor;
  const Vector3d down(0, 0, -kG), side(kG, 0, 0), front(0, kG, 0);
  std::vector<FtCalibrationSample> two{{down, sensor.read(down, rng, 0, 0)},
                                       {side, sensor.read(side, rng, 0, 0)},
                                       {down, sensor.read(down, rng, 0, 0)}};
  EXPECT_THROW((void)calibrateFt(two), FtCalibrationError);
  std::vector<FtCalibrationSample> three = two;
  three.push_back({front, sensor.read(front, rng, 0, 0)});
  const FtCalibrationResult r = calibrateFt(three);
  EXPECT_NEAR(r.calibration.mass, sensor.mass, 1e-9);
  EXPECT_NEAR((r.calibration.com_S - sensor.com_S).norm(), 0.0, 1e-9);
}

TEST(FtCalibration, RefusesDegenerateSetsWithAClearMessage) {
  std::mt19937_64 rng(5);
  const SyntheticSensor sensor;
  std::vector<FtCalibrationSample> same;
  for (int i = 0; i < 20; ++i) {
    // All within 0.1 degree of straight down: the paper's 20 poses, but never tilted.
    const Vector3d g =
        Eigen::AngleAxisd(0.0017 * i / 20.0, Vector3d::UnitX()) * Vector3d(0, 0, -kG);
    same.push_back({g, sensor.read(g, rng, 0.01, 0.0005)});
  }
  try {
    (void)calibrateFt(same);
    FAIL() << "a set that never tilts the sensor must be refused";
  } catch (const FtCalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("three clearly different directions"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW((void)calibrateFt(std::vector<FtCalibrationSample>(2)), FtCalibrationError);
  std::vector<FtCalibrationSample> zero(5, {Vector3d::Zero(), Vector6d::Zero()});
  EXPECT_THROW((void)calibrateFt(zero), FtCalibrationError);
  std::vector<FtCalibrationSample> nan = same;
  nan[4].F_S(2) = std::nan("");
  EXPECT_THROW((void)calibrateFt(nan), FtCalibrationError);
}

}  // namespace
}  // namespace hil::controllers
