// SimFtSensor against statics and dynamics worked out independently of Bullet: the fixture's
// 1 kg box hand (COM 0.06 m along the sensor's z) hanging in several orientations, held by the
// brakes and by a torque-controlled SimArm, moving (m (g - a_c) with a_c from finite differences
// of the KDL model's forward kinematics), pushed at a known point, and pressed onto a table (the
// wrench the arm's own joint torques put on the hand).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include "controllers/arm_model.hpp"
#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/sim_ft_sensor.hpp"

namespace hil::sim {
namespace {

using controllers::WrenchSample;
using drivers::StatusCode;

const std::string kPandaFtHand = std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/panda_ft_hand.urdf";
constexpr double kHandMass = 1.0;           // [kg] fixtures/urdf/panda_ft_hand.urdf
const Vector3d kHandCom_S(0.0, 0.0, 0.06);  // [m] hand_base COM; hand_base = sensor frame
constexpr double kG = 9.81;                 // [m/s^2]
// The box hand's inertia about its COM, along S's axes [kg m^2] (the fixture's hand_base).
const Eigen::Matrix3d kHandInertia_S =
    Vector3d(0.001875, 0.001333333333, 0.000808333333).asDiagonal();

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
      pandaReadyPose(),                                                // sensor z pointing down
      (Vector7d() << 0.0, -0.3, 0.0, -2.2, 0.0, 0.4, 0.0).finished(),  // tilted
      (Vector7d() << 0.4, 0.2, -0.3, -1.6, 1.3, 1.2, 0.7).finished(),  // sideways
      (Vector7d() << 0.0, 0.0, 0.0, -0.5, 0.0, 3.5, 0.0).finished(),   // sensor z up-ish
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
  const Vector6d F1 =
      rig.settleAndAverage(400, 200, [&] { rig.world.applyExternalForce(hand, f_W, p_W); });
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

// --- a torque-controlled arm ------------------------------------------------------------------

using controllers::ArmCommand;
using controllers::ArmState;

Vector7d toVector(const std::array<double, 7>& a) { return Eigen::Map<const Vector7d>(a.data()); }

/// Joint PD with gains that stay stable on the fixture's light distal links, rate-limited on the
/// controller side below FCI's 1000 Nm/s (as libfranka's limitRate would).
struct RateLimitedPd {
  Vector7d K{(Vector7d() << 600, 600, 600, 600, 100, 100, 20).finished()};  // [Nm/rad]
  Vector7d D{(Vector7d() << 50, 50, 50, 50, 8, 8, 1).finished()};           // [Nm s/rad]
  Vector7d last{Vector7d::Zero()};
  Vector7d operator()(const ArmState& s, const Vector7d& q_d, const Vector7d& dq_d,
                      const Vector7d& tau_ff) {
    const Vector7d tau =
        K.cwiseProduct(q_d - toVector(s.q)) + D.cwiseProduct(dq_d - toVector(s.dq)) + tau_ff;
    last += (tau - last).cwiseMax(-0.9).cwiseMin(0.9);  // 900 Nm/s
    return last;
  }
};

/// A SimArm under torque control (gravity added by the device, as FCI does) with the sensor on
/// its wrist; noiseless unless asked, so the checks need no averaging beyond the sensor's own.
class TorqueRig {
 public:
  explicit TorqueRig(const Vector7d& q0, WorldDescription d = singleArm(),
                     SimFtSensorConfig cfg = noiseless())
      : world_(std::move(d)),
        arm_(world_, "sim/arm", tolerant()),
        sensor_(world_, "sim/ft", cfg),
        model_(controllers::ArmModel::fromFile(kPandaFtHand, "panda_link0", "hand_base")),
        sensor_model_(
            controllers::ArmModel::fromFile(kPandaFtHand, "panda_link0", "ft_sensor_frame")),
        data_(model_.makeData()),
        sensor_data_(sensor_model_.makeData()),
        q_d_(q0) {
    arm_id_ = world_.arm("panda_link0");
    world_.setArmState(arm_id_, q0);
    arm_.configure();
    arm_.activate();
    sensor_.configure();
    sensor_.activate();
    EXPECT_TRUE(arm_.read(world_.time(), state_).ok());
  }
  /// Pushes and presses of 20-30 N are the point here, not reflexes.
  static SimArmConfig tolerant() {
    SimArmConfig c;
    c.thresholds.lower_torque.fill(200.0);
    c.thresholds.upper_torque.fill(200.0);
    c.thresholds.lower_force.fill(200.0);
    c.thresholds.upper_force.fill(200.0);
    return c;
  }
  static SimFtSensorConfig noiseless() {
    SimFtSensorConfig c;
    c.force_noise_std = 0.0;
    c.torque_noise_std = 0.0;
    return c;
  }

  /// One 1 ms cycle: read, PD towards q_d (+ feed-forward), write, step. `before_step` runs
  /// between write and step (pushes).
  void cycle(const Vector7d& tau_ff = Vector7d::Zero(),
             const std::function<void()>& before_step = {}) {
    ArmCommand cmd;
    Eigen::Map<Vector7d>(cmd.tau_J.data()) = pd_(state_, q_d_, dq_d_, tau_ff);
    const drivers::Status st = arm_.write(world_.time(), cmd);
    EXPECT_TRUE(st.ok()) << st.reason;
    if (before_step) before_step();
    world_.step();
    EXPECT_TRUE(arm_.read(world_.time(), state_).ok());
  }
  /// The newest sample (filtered, biased) in S.
  Vector6d sample() {
    controllers::WrenchSample s;
    EXPECT_TRUE(sensor_.read(world_.time(), s).ok());
    return Eigen::Map<const Vector6d>(s.S_F.data());
  }
  /// Mean of the samples over the next `ms` cycles.
  Vector6d average(int ms, const Vector7d& tau_ff = Vector7d::Zero(),
                   const std::function<void()>& before_step = {}) {
    Vector6d sum = Vector6d::Zero();
    int n = 0;
    for (int i = 0; i < ms; ++i) {
      cycle(tau_ff, before_step);
      if (world_.time() % 2'000'000 == 0) {
        sum += sample();
        ++n;
      }
    }
    return sum / n;
  }

  Isometry3d X_WS() const { return world_.pose(world_.body("ft_sensor_frame")); }
  /// Hand COM in W from the KDL model's forward kinematics (independent of Bullet).
  Vector3d comFromModel(const Vector7d& q) {
    return world_.armInfo(arm_id_).X_WO * (model_.pose(data_, q, model_.tipFrame()) * kHandCom_S);
  }
  Eigen::Matrix3d handRotationFromModel(const Vector7d& q) {
    return world_.armInfo(arm_id_).X_WO.linear() *
           model_.pose(data_, q, model_.tipFrame()).linear();
  }
  /// The wrench [f; m about S] in W that the hand must exert on the sensor if the arm is at rest
  /// and its joint torques are tau_g + tau_d: the hand's weight as a wrench at S minus what
  /// tau_d pushes out through S, (J_S^T)^+ tau_d (J_S from the KDL model).
  Vector6d staticWrenchFromJointTorques_W() {
    const Vector7d q = toVector(state_.q);
    controllers::Jacobian O_J_S;
    sensor_model_.zeroJacobian(sensor_data_, q, sensor_model_.tipFrame(), O_J_S);
    const Eigen::Matrix3d R_WO = world_.armInfo(arm_id_).X_WO.linear();
    const Vector6d O_F_tau =
        (O_J_S * O_J_S.transpose()).ldlt().solve(O_J_S * toVector(state_.tau_J_d));
    const Isometry3d X = X_WS();
    const Vector3d f_g(0, 0, -kHandMass * kG);
    Vector6d W_F;
    W_F.head<3>() = f_g - R_WO * O_F_tau.head<3>();
    W_F.tail<3>() = (X.linear() * kHandCom_S).cross(f_g) - R_WO * O_F_tau.tail<3>();
    return W_F;
  }
  /// The translational Jacobian's transpose at a point fixed to the hand, applied to f_W:
  /// the joint torque that pushes with f_W at that point.
  Vector7d cartesianForceTorque(const Vector3d& f_W, const Vector3d& p_S) {
    const Vector7d q = toVector(state_.q);
    controllers::Jacobian O_J_S;
    sensor_model_.zeroJacobian(sensor_data_, q, sensor_model_.tipFrame(), O_J_S);
    const Isometry3d& X_WO = world_.armInfo(arm_id_).X_WO;
    const Vector3d r_O = X_WO.linear().transpose() * (X_WS().linear() * p_S);
    controllers::Jacobian O_J_P = O_J_S;
    for (int i = 0; i < kArmJoints; ++i) {
      O_J_P.col(i).head<3>() += O_J_S.col(i).tail<3>().cross(r_O);
    }
    return O_J_P.topRows<3>().transpose() * (X_WO.linear().transpose() * f_W);
  }

  World& world() { return world_; }
  SimFtSensor& sensor() { return sensor_; }
  const ArmState& state() const { return state_; }
  ArmId armId() const { return arm_id_; }
  void setTarget(const Vector7d& q_d, const Vector7d& dq_d) {
    q_d_ = q_d;
    dq_d_ = dq_d;
  }

 private:
  World world_;
  SimArm arm_;
  SimFtSensor sensor_;
  controllers::ArmModel model_, sensor_model_;
  controllers::ArmData data_, sensor_data_;
  ArmId arm_id_;
  ArmState state_;
  RateLimitedPd pd_;
  Vector7d q_d_, dq_d_{Vector7d::Zero()};
};

// Poses away from q2 ~ 0: there axes 1 and 3 nearly align, and their counter-rotation has so
// little inertia that kd = 50 Nm s/rad over a 1 ms cycle is beyond the discrete PD's stability
// bound (kd dt / I > 2). The arm then limit-cycles at ~0.02 rad/s against the rate limit (the
// sensor duly reads the hand's inertial force, ~0.4 N), which is the controller's doing.
const Vector7d kHoldPoses[] = {
    pandaReadyPose(),                                                  // sensor z down
    (Vector7d() << 0.0, -0.3, 0.0, -2.2, 0.0, 0.4, 0.0).finished(),    // tilted
    (Vector7d() << 0.4, 0.6, -0.3, -1.6, 1.3, 1.2, 0.7).finished(),    // sideways
    (Vector7d() << 0.0, 0.6, 0.0, -0.7, 0.0, 3.6, 0.0).finished(),     // sensor z up-ish
    (Vector7d() << -1.0, 0.4, -0.5, -1.2, -0.8, 2.5, 1.0).finished(),  // elsewhere
};

TEST(SimFtSensor, ReadsTheHandsWeightUnderTorqueControlInEveryPose) {
  // The case Bullet's joint feedback gets wrong (17.8-21.6 N for this 1 kg hand): joint torques
  // applied by a torque-controlled arm holding still.
  for (const Vector7d& q : kHoldPoses) {
    TorqueRig rig(q);
    for (int i = 0; i < 400; ++i) rig.cycle();
    const Vector6d F = rig.average(400);
    const Eigen::Matrix3d R_SW = rig.X_WS().linear().transpose();
    const Vector3d f_expected = R_SW * Vector3d(0, 0, -kHandMass * kG);
    const Vector3d m_expected = kHandCom_S.cross(f_expected);
    EXPECT_LT((F.head<3>() - f_expected).norm(), 0.02 * kHandMass * kG) << q.transpose();
    EXPECT_NEAR(F.head<3>().norm(), kHandMass * kG, 0.02 * kHandMass * kG) << q.transpose();
    EXPECT_LT((F.tail<3>() - m_expected).norm(), 0.02 * kHandMass * kG * kHandCom_S.norm())
        << q.transpose();
  }
}

/// Moves joint `joint` as q0 + A (1 - cos(W t)) under the PD and compares every sample's
/// unfiltered wrench with Newton-Euler of the hand from the model's forward kinematics:
/// a_c and alpha by finite differences of the COM position and hand orientation, so the
/// comparison knows nothing of Bullet's velocities or of the sensor's code.
struct MotionResult {
  double worst_force_error{0.0};   ///< max |F - m (g - a_c)| [N]
  double worst_moment_error{0.0};  ///< [Nm]
  double peak_inertial{0.0};       ///< max |m a_c| [N]: how much the motion shows
};
MotionResult compareWhileMoving(int joint, double amplitude, double omega, int ms) {
  const Vector7d q0 = pandaReadyPose();
  TorqueRig rig(q0);
  for (int i = 0; i < 200; ++i) rig.cycle();
  std::vector<Vector3d> c;         // COM after every step
  std::vector<Eigen::Matrix3d> R;  // hand orientation after every step
  std::vector<Vector6d> F_W;       // the sensor's true wrench in W, NaN off-sample
  for (int k = 0; k < ms; ++k) {
    const double t = (k + 1) * kStepS;  // the PD targets the state at the end of the step
    Vector7d q_d = q0, dq_d = Vector7d::Zero();
    q_d[joint] += amplitude * (1.0 - std::cos(omega * t));
    dq_d[joint] = amplitude * omega * std::sin(omega * t);
    rig.setTarget(q_d, dq_d);
    rig.cycle();
    const Vector7d q = toVector(rig.state().q);
    c.push_back(rig.comFromModel(q));
    R.push_back(rig.handRotationFromModel(q));
    Vector6d F = Vector6d::Constant(std::nan(""));
    if (rig.world().time() % 2'000'000 == 0) {
      const Eigen::Matrix3d R_WS = rig.X_WS().linear();
      F.head<3>() = R_WS * rig.sensor().trueWrench_S().head<3>();
      F.tail<3>() = R_WS * rig.sensor().trueWrench_S().tail<3>();
    }
    F_W.push_back(F);
  }
  const auto omegaBetween = [&](std::size_t a, std::size_t b) {  // over the step a -> b, in W
    const Eigen::AngleAxisd d(R[b] * R[a].transpose());
    return Vector3d(d.axis() * d.angle() / kStepS);
  };
  MotionResult r;
  const Vector3d g(0, 0, -kG);
  for (std::size_t k = 3; k < F_W.size(); ++k) {
    if (std::isnan(F_W[k][0])) continue;
    // The sample at step k covers the step k-1 -> k; Bullet's semi-implicit Euler makes its
    // acceleration the central second difference about k-1.
    const Vector3d a = (c[k] - 2.0 * c[k - 1] + c[k - 2]) / (kStepS * kStepS);
    const Vector3d w0 = omegaBetween(k - 2, k - 1), w1 = omegaBetween(k - 1, k);
    const Vector3d alpha = (w1 - w0) / kStepS;
    const Eigen::Matrix3d I_W = R[k - 1] * kHandInertia_S * R[k - 1].transpose();
    const Vector3d f = kHandMass * (g - a);
    // Moment about S: the COM is 0.06 m along S's z.
    const Vector3d r_c = R[k - 1] * kHandCom_S;
    const Vector3d m = r_c.cross(f) - I_W * alpha - w0.cross(I_W * w0);
    r.worst_force_error = std::max(r.worst_force_error, (F_W[k].head<3>() - f).norm());
    r.worst_moment_error = std::max(r.worst_moment_error, (F_W[k].tail<3>() - m).norm());
    r.peak_inertial = std::max(r.peak_inertial, kHandMass * a.norm());
  }
  return r;
}

TEST(SimFtSensor, ReadsWeightMinusInertialForceWhileTheArmMovesSlowly) {
  // Joint 1 swinging at up to 0.3 rad/s (the brief's slow motion): within 2 % of m g.
  const MotionResult r = compareWhileMoving(0, 0.3, 1.0, 3000);
  EXPECT_LT(r.worst_force_error, 0.02 * kHandMass * kG);
  EXPECT_LT(r.worst_moment_error, 0.02 * kHandMass * kG * kHandCom_S.norm());
  RecordProperty("worst_force_error_N", std::to_string(r.worst_force_error));
  RecordProperty("peak_inertial_N", std::to_string(r.peak_inertial));
}

TEST(SimFtSensor, ReadsTheInertialForceOfAFastMotion) {
  // The elbow at up to 1.2 rad/s, 4.8 rad/s^2: the hand's inertial force is a sizeable part of
  // the reading, and the reading must follow it sample by sample.
  const MotionResult r = compareWhileMoving(3, 0.3, 4.0, 1500);
  EXPECT_GT(r.peak_inertial, 0.1 * kHandMass * kG);  // the motion really shows
  EXPECT_LT(r.worst_force_error, 0.05 * r.peak_inertial);
  EXPECT_LT(r.worst_moment_error, 0.05 * r.peak_inertial * kHandCom_S.norm() + 2e-3);
  RecordProperty("worst_force_error_N", std::to_string(r.worst_force_error));
  RecordProperty("peak_inertial_N", std::to_string(r.peak_inertial));
}

TEST(SimFtSensor, ReadsAKnownPushUnderTorqueControl) {
  for (const Vector7d& q : {kHoldPoses[0], kHoldPoses[2]}) {
    TorqueRig rig(q);
    const BodyId hand = rig.world().body("hand_base");
    for (int i = 0; i < 300; ++i) rig.cycle();
    const Vector6d F0 = rig.average(200);
    const Vector3d f_W(0.0, 20.0, 10.0);
    const Vector3d p_W = rig.world().pose(rig.world().body("hand_frame")).translation();
    const auto push = [&] { rig.world().applyExternalForce(hand, f_W, p_W); };
    for (int i = 0; i < 600; ++i) rig.cycle(Vector7d::Zero(), push);  // the PD takes it up
    const Vector6d F1 = rig.average(200, Vector7d::Zero(), push);
    const Isometry3d X_SW = rig.X_WS().inverse();
    const Vector3d f_S = X_SW.linear() * f_W;
    const Vector3d m_S = (X_SW * p_W).cross(f_S);
    const Vector6d dF = F1 - F0;
    EXPECT_LT((dF.head<3>() - f_S).norm(), 0.05 * f_S.norm()) << q.transpose();
    EXPECT_LT((dF.tail<3>() - m_S).norm(), 0.05 * m_S.norm()) << q.transpose();
  }
}

/// The ready pose (hand pointing straight down) above a static table whose top touches the
/// hand's bottom face.
WorldDescription handOnTable(const Vector7d& q) {
  World probe(singleArm());
  probe.setArmState(probe.arm("panda_link0"), q);
  const Isometry3d X_WS = probe.pose(probe.body("ft_sensor_frame"));
  const Vector3d bottom = X_WS * Vector3d(0, 0, 0.12);  // the box hand is 0.12 m long along z
  WorldDescription d = singleArm();
  ObjectDescription table;
  table.name = "table";
  table.shape = ShapeKind::kBox;
  table.size = Vector3d(0.3, 0.3, 0.04);
  table.X_WB.translation() = bottom - Vector3d(0, 0, 0.02);
  d.objects.push_back(table);
  return d;
}

TEST(SimFtSensor, ReadsTheSupportForceWhenPressingOnATable) {
  const Vector7d q = pandaReadyPose();
  TorqueRig rig(q, handOnTable(q));
  for (int i = 0; i < 300; ++i) rig.cycle();
  const Vector6d F_rest = rig.average(200);
  // Press down with 30 N at the hand's bottom centre, through the arm's joint torques J^T f.
  const Vector3d f_press(0, 0, -30.0);
  const Vector3d p_S(0, 0, 0.12);
  for (int i = 0; i < 600; ++i) rig.cycle(rig.cartesianForceTorque(f_press, p_S));
  const Vector6d F = rig.average(400, rig.cartesianForceTorque(f_press, p_S));
  const Eigen::Matrix3d R_WS = rig.X_WS().linear();
  Vector6d F_W;
  F_W.head<3>() = R_WS * F.head<3>();
  F_W.tail<3>() = R_WS * F.tail<3>();
  // The table holds the pressing force: the hand pulls on the sensor with its weight minus the
  // support, i.e. the reading moves by the commanded force (upwards in W).
  const Vector3d weight(0, 0, -kHandMass * kG);
  EXPECT_LT((F_W.head<3>() - (weight - f_press)).norm(), 0.05 * f_press.norm());
  EXPECT_LT(((F - F_rest).head<3>() - R_WS.transpose() * -f_press).norm(), 0.05 * f_press.norm());
  // And it is what the arm's own joint torques say the hand does to the wrist (statics through
  // the KDL Jacobian at S), moment included.
  const Vector6d F_tau = rig.staticWrenchFromJointTorques_W();
  EXPECT_LT((F_W.head<3>() - F_tau.head<3>()).norm(), 0.05 * f_press.norm());
  EXPECT_LT((F_W.tail<3>() - F_tau.tail<3>()).norm(), 0.05 * f_press.norm() * 0.12);
  // The contact the world found is the table's: upwards on the hand, the size of the press.
  World::SensorWrenchTerms t;
  rig.world().sensorWrenchTerms(rig.armId(), t);
  ASSERT_TRUE(t.valid);
  EXPECT_GT(t.contact_rows, 0);
  EXPECT_NEAR(t.f_contact_W.z(), -f_press.z(), 0.05 * f_press.norm());
  // Cross-check of the solver rows the world sums against what Bullet writes back to the
  // manifold points (normal and both friction impulses; sign by which body is the hand).
  btMultiBodyDynamicsWorld& bw = rig.world().bulletWorld();
  const btCollisionObject* hand_collider = bw.getMultiBody(0)->getLink(kArmJoints).m_collider;
  Vector3d f_manifold = Vector3d::Zero();
  int points = 0;
  btDispatcher& dispatcher = *bw.getDispatcher();
  for (int i = 0; i < dispatcher.getNumManifolds(); ++i) {
    const btPersistentManifold& m = *dispatcher.getManifoldByIndexInternal(i);
    const double sign = m.getBody0() == hand_collider   ? 1.0
                        : m.getBody1() == hand_collider ? -1.0
                                                        : 0.0;
    for (int j = 0; sign != 0.0 && j < m.getNumContacts(); ++j) {
      const btManifoldPoint& cp = m.getContactPoint(j);
      const btVector3 impulse = cp.m_normalWorldOnB * cp.m_appliedImpulse +
                                cp.m_lateralFrictionDir1 * cp.m_appliedImpulseLateral1 +
                                cp.m_lateralFrictionDir2 * cp.m_appliedImpulseLateral2;
      f_manifold += sign * Vector3d(impulse.x(), impulse.y(), impulse.z()) / kStepS;
      ++points;
    }
  }
  EXPECT_GT(points, 0);
  EXPECT_LT((f_manifold - t.f_contact_W).norm(), 1e-6 * f_press.norm());
}

TEST(SimFtSensor, ReadingsRepeatBitForBit) {
  const auto run = [] {
    const Vector7d q = pandaReadyPose();
    TorqueRig rig(q, handOnTable(q), SimFtSensorConfig{});
    std::vector<Vector6d> out;
    for (int i = 0; i < 400; ++i) {
      rig.cycle(i > 100 ? rig.cartesianForceTorque({0, 0, -20.0}, {0, 0, 0.12}) : Vector7d::Zero());
      if (i % 2 == 1) out.push_back(rig.sample());
    }
    return out;
  };
  EXPECT_EQ(run(), run());
}

}  // namespace
}  // namespace hil::sim
