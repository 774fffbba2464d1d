// SimFtSensor against statics worked out by hand: the fixture's 1 kg box hand (COM 0.06 m along
// the sensor's z) hanging in several orientations, and a known push at a known point.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "drivers/sim/sim_ft_sensor.hpp"

namespace hil::sim {
namespace {

using controllers::WrenchSample;
using drivers::StatusCode;

const std::string kPandaFtHand = std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/panda_ft_hand.urdf";
constexpr double kHandMass = 1.0;                 // [kg] fixtures/urdf/panda_ft_hand.urdf
const Vector3d kHandCom_S(0.0, 0.0, 0.06);        // [m] hand_base COM; hand_base = sensor frame
constexpr double kG = 9.81;                       // [m/s^2]

WorldDescription singleArm() {
  WorldDescription d;
  AssemblyDescription a;
  a.urdf_path = kPandaFtHand;
  d.assemblies.push_back(a);
  return d;
}

/// The arm without a device: its brakes hold it in whatever pose we set.
struct Rig {
  explicit Rig(SimFtSensorConfig cfg = {}) : world(singleArm()), sensor(world, "sim/ft", cfg) {
    sensor.configure();
    sensor.activate();
  }
  /// Runs `ms` steps, returns the mean of the samples taken in the last `average_ms`.
  Vector6d settleAndAverage(int ms, int average_ms, const std::function<void()>& each = {}) {
    Vector6d sum = Vector6d::Zero();
    int n = 0;
    std::uint32_t last_seq = 0;
    for (int i = 0; i < ms; ++i) {
      if (each) each();
      world.step();
      WrenchSample s;
      if (sensor.read(world.time(), s).ok() && i >= ms - average_ms && s.sequence != last_seq) {
        sum += Eigen::Map<const Vector6d>(s.S_F.data());
        ++n;
        last_seq = s.sequence;
      }
    }
    return sum / n;
  }
  Isometry3d X_WS() const { return world.pose(world.body("ft_sensor_frame")); }

  World world;
  SimFtSensor sensor;
};

TEST(SimFtSensor, ReadsTheHandsWeightInSeveralOrientations) {
  const Vector7d configs[] = {
      pandaReadyPose(),  // sensor z pointing down
      (Vector7d() << 0.0, -0.3, 0.0, -2.2, 0.0, 0.4, 0.0).finished(),   // tilted
      (Vector7d() << 0.4, 0.2, -0.3, -1.6, 1.3, 1.2, 0.7).finished(),   // sideways
      (Vector7d() << 0.0, 0.0, 0.0, -0.5, 0.0, 3.5, 0.0).finished(),    // sensor z up-ish
  };
  for (const Vector7d& q : configs) {
    Rig rig;
    rig.world.setArmState(rig.world.arm("panda_link0"), q);
    const Vector6d F = rig.settleAndAverage(600, 400);
    // Statics: the hand pulls on the sensor with its weight m g; the moment about S is
    // c x m g with the COM c in S.
    const Eigen::Matrix3d R_SW = rig.X_WS().linear().transpose();
    const Vector3d f_expected = R_SW * Vector3d(0, 0, -kHandMass * kG);
    const Vector3d m_expected = kHandCom_S.cross(f_expected);
    EXPECT_LT((F.head<3>() - f_expected).norm(), 0.02 * f_expected.norm()) << q.transpose();
    EXPECT_LT((F.tail<3>() - m_expected).norm(), 0.02 * kHandMass * kG * kHandCom_S.norm())
        << q.transpose();
  }
}

TEST(SimFtSensor, ReadsAKnownPush) {
  Rig rig;
  const BodyId hand = rig.world.body("hand_base");
  const Vector6d F0 = rig.settleAndAverage(300, 200);
  // 20 N sideways and 10 N up, at the hand frame's origin (0.06 m along S z, -0.02 m along x).
  const Vector3d f_W(0.0, 20.0, 10.0);
  const Vector3d p_W = rig.world.pose(rig.world.body("hand_frame")).translation();
  const Vector6d F1 = rig.settleAndAverage(
      400, 200, [&] { rig.world.applyExternalForce(hand, f_W, p_W); });
  const Isometry3d X_SW = rig.X_WS().inverse();
  // The push reaches the sensor through the hand: force R_SW f, moment r x f about S.
  const Vector3d f_S = X_SW.linear() * f_W;
  const Vector3d m_S = (X_SW * p_W).cross(f_S);
  const Vector6d dF = F1 - F0;
  EXPECT_LT((dF.head<3>() - f_S).norm(), 0.05 * f_S.norm());
  EXPECT_LT((dF.tail<3>() - m_S).norm(), 0.05 * m_S.norm());
}

TEST(SimFtSensor, SamplesAt500HzWithBiasAndSeededNoise) {
  SimFtSensorConfig cfg;
  cfg.bias = {1.0, -2.0, 3.0, 0.1, -0.2, 0.3};
  cfg.seed = 42;
  Rig a(cfg), b(cfg);
  cfg.seed = 43;
  Rig c(cfg);
  WrenchSample sa, sb, sc;
  std::uint32_t seq = 0;
  std::vector<double> fx;
  for (int i = 1; i <= 1000; ++i) {
    a.world.step();
    b.world.step();
    c.world.step();
    if (i == 1) {  // the first sample comes at 2 ms
      EXPECT_EQ(a.sensor.read(a.world.time(), sa).code, StatusCode::kDisconnected);
      continue;
    }
    ASSERT_TRUE(a.sensor.read(a.world.time(), sa).ok());
    ASSERT_TRUE(b.sensor.read(b.world.time(), sb).ok());
    ASSERT_TRUE(c.sensor.read(c.world.time(), sc).ok());
    if (i % 2 == 0) {  // a new sample every 2 ms, stamped with its own time
      EXPECT_EQ(sa.sequence, seq + 1);
      EXPECT_EQ(sa.time, static_cast<TimeNs>(i) * kStepNs);
      seq = sa.sequence;
      fx.push_back(sa.S_F[0]);
    } else {
      EXPECT_EQ(sa.sequence, seq);
    }
    EXPECT_EQ(sa.S_F, sb.S_F);  // same seed, same noise
  }
  EXPECT_NE(sa.S_F, sc.S_F);
  // Bias shows in the mean; the noise's spread is the configured 0.05 N.
  double mean = 0.0, var = 0.0;
  for (double v : fx) mean += v;
  mean /= static_cast<double>(fx.size());
  for (double v : fx) var += (v - mean) * (v - mean);
  var /= static_cast<double>(fx.size() - 1);
  const Vector3d f_true = a.sensor.trueWrench_S().head<3>();
  EXPECT_NEAR(mean, f_true.x() + 1.0, 0.01);
  EXPECT_NEAR(std::sqrt(var), 0.05, 0.01);
}

TEST(SimFtSensor, LowPassRespondsLikeA15HzFirstOrderFilter) {
  SimFtSensorConfig cfg;
  cfg.force_noise_std = 0.0;
  cfg.torque_noise_std = 0.0;
  Rig rig(cfg);
  const BodyId hand = rig.world.body("hand_base");
  const Vector3d p_W = rig.world.pose(hand).translation();
  const Vector6d F0 = rig.settleAndAverage(200, 2);
  const Vector3d f_W(0.0, 0.0, 30.0);
  // After one time constant tau = 1 / (2 pi 15 Hz) = 10.6 ms, a first-order filter has covered
  // 1 - 1/e = 63 % of a step (the 500 Hz discretisation and 1 ms push onset shift it a little).
  WrenchSample s;
  for (int i = 0; i < 11; ++i) {
    rig.world.applyExternalForce(hand, f_W, p_W);
    rig.world.step();
  }
  ASSERT_TRUE(rig.sensor.read(rig.world.time(), s).ok());
  const Vector3d f_S = rig.X_WS().linear().transpose() * f_W;
  const double covered =
      (Eigen::Map<const Vector6d>(s.S_F.data()) - F0).head<3>().dot(f_S) / f_S.squaredNorm();
  EXPECT_NEAR(covered, 1.0 - std::exp(-1.0), 0.08);
}

TEST(SimFtSensor, StreamDropoutIsReportedAsDisconnected) {
  Rig rig;
  WrenchSample s;
  rig.world.step();
  rig.world.step();
  ASSERT_TRUE(rig.sensor.read(rig.world.time(), s).ok());
  rig.sensor.setStreaming(false);
  for (int i = 0; i < 9; ++i) rig.world.step();
  EXPECT_TRUE(rig.sensor.read(rig.world.time(), s).ok());  // within the 10 ms timeout
  for (int i = 0; i < 2; ++i) rig.world.step();
  EXPECT_EQ(rig.sensor.read(rig.world.time(), s).code, StatusCode::kDisconnected);
  rig.sensor.setStreaming(true);
  rig.world.step();
  rig.world.step();
  EXPECT_TRUE(rig.sensor.read(rig.world.time(), s).ok());
}

}  // namespace
}  // namespace hil::sim
