// Calibration in the loop: a scenario's `calibration:` file is what the engine compensates the
// wrist sensor with, and its load is what the arm's gravity compensation carries (setLoad).
// Numbers worked out by hand from the avatar URDF (fixtures/urdf/avatar.urdf): beyond
// right_ft_sensor_frame the right hand base, 1.3 kg; the palm frame H at p_SH = (-0.02, 0, 0.095)
// m, rotated -90 deg about y (R_SH = [[0,0,-1],[0,1,0],[1,0,0]]).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <fstream>
#include <string>

#include "controllers/urdf_to_kdl.hpp"
#include "hil/engine/engine.hpp"
#include "hil/engine/signal_bus.hpp"
#include "hil/scenario/parser.hpp"

namespace hil::engine {
namespace {

const std::string kRoot = HIL_SOURCE_DIR;

/// Means of the avatar's right wrench (H) and palm position over [from, to] s.
class Means final : public RunObserver {
 public:
  Means(double from, double to) : from_(from), to_(to) {}
  void onStart(const scenario::Scenario&, const sim::WorldView&, const SignalBus& bus) override {
    wrench_ = bus.find("avatar/right/ft/wrench");
    palm_ = bus.find("avatar/right/arm/palm_pose");
  }
  void onCycle(double t, const SignalBus& bus) override {
    if (t < from_ || t > to_) return;
    const auto w = bus.values(wrench_);
    const auto p = bus.values(palm_);
    for (int i = 0; i < 6; ++i) H_F[i] += w[static_cast<std::size_t>(i)];
    for (int i = 0; i < 3; ++i) palm[i] += p[static_cast<std::size_t>(i)];
    ++n;
  }
  void onEvent(const std::string&, double) override {}
  void onFinish(const ScenarioResult&) override {
    if (n == 0) return;
    H_F /= n;
    palm /= n;
  }
  Eigen::Matrix<double, 6, 1> H_F{Eigen::Matrix<double, 6, 1>::Zero()};
  Eigen::Vector3d palm{Eigen::Vector3d::Zero()};
  int n{0};

 private:
  double from_, to_;
  SignalId wrench_, palm_;
};

scenario::Scenario scenarioWith(const std::string& calibration, bool biased) {
  std::string text =
      "scenario: calibrated\nduration: 1.5\nworld: fixtures/worlds/bimanual.yaml\n" + calibration;
  if (biased) {
    text +=
        "events:\n  - {id: bias, at: 0.0, action: sensor_fault, sensor: avatar/right/ft, kind: "
        "bias, value: [1.5, -2.0, 3.0, 0.1, -0.05, 0.2]}\n";
  }
  text += "criteria:\n  - {id: calm, type: no_reflex, arm: all}\n";
  const scenario::ParseResult r =
      scenario::parseScenarioText(text, std::filesystem::path(kRoot) / "scenarios" / "cal.yaml");
  EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors.front().str());
  return *r.scenario;
}

Means run(const scenario::Scenario& s) {
  Means m(0.5, 1.5);
  RunOptions options;
  options.observer = &m;
  const ScenarioResult r = runScenario(s, options);
  EXPECT_TRUE(r.completed) << r.error;
  return m;
}

/// The bias the runs put on the simulated sensor from t = 0 (sensor_fault bias: f_S =
/// (1.5, -2, 3) N, t_S = (0.1, -0.05, 0.2) Nm, as in avatar-right-biased.yaml), as the station
/// reports it in H: f_H = R_HS f_S, t_H = R_HS (t_S - p_SH x f_S),
/// by hand: f_H = (3, -2, -1.5) N; p_SH x f_S = (0.19, 0.2025, 0.04) Nm, so
/// t_H = R_HS (-0.09, -0.2525, 0.16) = (0.16, -0.2525, 0.09) Nm.
const std::array<double, 6> kBias_H{3.0, -2.0, -1.5, 0.16, -0.2525, 0.09};

TEST(EngineCalibration, TheFilesBiasIsCompensatedAndWithoutItTheWrenchIsOffByExactlyIt) {
  // The reference is the same run with neither bias nor file: what the station reads of the
  // hand's own motion and contacts at rest (a few tenths of a newton). Same seed, same noise.
  const Means reference = run(scenarioWith("", false));
  const Means with = run(scenarioWith(
      "calibration: {avatar: {right: tests/data/scenarios/calibration/avatar-right-biased.yaml}}\n",
      true));
  const Means without = run(scenarioWith("", true));
  ASSERT_GT(with.n, 900);
  for (int i = 0; i < 3; ++i) {
    const auto f = static_cast<std::size_t>(i);
    EXPECT_NEAR(with.H_F[i] - reference.H_F[i], 0.0, 0.01) << "force " << i;
    EXPECT_NEAR(with.H_F[i + 3] - reference.H_F[i + 3], 0.0, 0.001) << "torque " << i;
    EXPECT_NEAR(without.H_F[i] - reference.H_F[i], kBias_H[f], 0.01) << "force " << i;
    EXPECT_NEAR(without.H_F[i + 3] - reference.H_F[i + 3], kBias_H[f + 3], 0.001) << "torque " << i;
  }
}

TEST(EngineCalibration, AFileOneKilogramTooHeavyShowsInTheWrenchAndLiftsTheArm) {
  // The same hand, calibrated 1 kg too heavy (2.3 kg, same centre of mass, no bias): the
  // station subtracts 9.81 N of weight that is not there, so the compensated wrench reads
  // 9.81 N upward; and the arm, told by setLoad to carry 1 kg more, lifts the palm against the
  // avatar's spring. The run with the right file is the reference for both.
  const std::string heavy = ::testing::TempDir() + "avatar-right-heavy.yaml";
  {
    std::ofstream out(heavy);
    out << "force_bias: [0, 0, 0]\ntorque_bias: [0, 0, 0]\nmass: 2.3\n"
           "com: [-0.001153846154, 0, 0.100769230769]\n";
  }
  const Means right = run(scenarioWith(
      "calibration: {avatar: {right: fixtures/calibration/avatar-right.yaml}}\n", false));
  const Means wrong = run(scenarioWith("calibration: {avatar: {right: " + heavy + "}}\n", false));
  ASSERT_GT(right.n, 900);
  // 9.81 N at rest; the palm, lifted by the extra load, is still settling against the spring
  // in the window, and the hand's inertia adds its m a (a few tenths of a newton).
  EXPECT_NEAR((wrong.H_F - right.H_F).head<3>().norm(), 9.81, 0.3);
  // The translational spring alone (800 N/m) gives 9.81 / 800 = 12.3 mm; the rotational spring
  // and the null space share the load differently (measured: 16 mm), so within a factor 2.
  const double lift = wrong.palm.z() - right.palm.z();
  EXPECT_GT(lift, 0.5 * 9.81 / 800.0) << "the extra load the arm compensates must lift the palm";
  EXPECT_LT(lift, 2.0 * 9.81 / 800.0);
}

TEST(EngineCalibration, TheShippedFixtureIsTheUrdfsLoad) {
  // fixtures/calibration/avatar-right.yaml is typed from the URDF: it must stay what the URDF
  // mounts beyond the right sensor frame (a changed hand needs a new file).
  const auto urdf = controllers::parseUrdfFile(kRoot + "/fixtures/urdf/avatar.urdf");
  const KDL::RigidBodyInertia I =
      controllers::subtreeInertia(*urdf->getLink("right_ft_sensor_frame"));
  const scenario::Scenario s = scenarioWith(
      "calibration: {avatar: {right: fixtures/calibration/avatar-right.yaml}}\n", false);
  const auto& cal = *s.stations.avatar.ft_calibration[1];
  EXPECT_NEAR(cal.mass, I.getMass(), 1e-9);
  EXPECT_NEAR(cal.com[0], I.getCOG().x(), 1e-9);
  EXPECT_NEAR(cal.com[1], I.getCOG().y(), 1e-9);
  EXPECT_NEAR(cal.com[2], I.getCOG().z(), 1e-9);
  EXPECT_EQ(cal.mass, 1.3);
}

}  // namespace
}  // namespace hil::engine
