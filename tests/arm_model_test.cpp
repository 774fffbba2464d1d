// ArmModel against numbers worked out without it: the Craig DH table (reference/libfranka.md
// section 5), finite differences of its own forward kinematics (itself checked against the DH
// table), energies summed link by link straight from the URDF's <inertial> tags, KDL's
// recursive Newton-Euler as a second dynamics algorithm, and rotations written out by hand.
#include <cmath>
#include <fstream>
#include <functional>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/jntarray.hpp>

#include "controllers/arm_model.hpp"
#include "controllers/urdf_to_kdl.hpp"

namespace hil::controllers {
namespace {

using std::numbers::pi;

std::string fixturePath(const std::string& name) {
  return std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/" + name;
}

std::string readText(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Panda joint limits, libfranka docs (reference/libfranka.md section 5).
const Vector7d kQMin =
    (Vector7d() << -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973).finished();
const Vector7d kQMax =
    (Vector7d() << 2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973).finished();
const Vector7d kDqMax = (Vector7d() << 2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61).finished();
const Vector7d kTauMax = (Vector7d() << 87, 87, 87, 87, 12, 12, 12).finished();

Vector7d randomQ(std::mt19937& rng) {
  Vector7d q;
  for (int i = 0; i < kArmDof; ++i) {
    q(i) = std::uniform_real_distribution<double>(kQMin(i), kQMax(i))(rng);
  }
  return q;
}

Vector7d randomDq(std::mt19937& rng) {
  Vector7d dq;
  for (int i = 0; i < kArmDof; ++i) dq(i) = std::uniform_real_distribution<double>(-1.5, 1.5)(rng);
  return dq;
}

// --- Craig DH -----------------------------------------------------------------------------------

struct DhRow {
  double a;      // [m]
  double d;      // [m]
  double alpha;  // [rad]
};
// Joints 1-7, then the flange (theta = 0).
constexpr DhRow kPandaDh[8] = {
    {0.0, 0.333, 0.0},         {0.0, 0.0, -pi / 2}, {0.0, 0.316, pi / 2}, {0.0825, 0.0, pi / 2},
    {-0.0825, 0.384, -pi / 2}, {0.0, 0.0, pi / 2},  {0.088, 0.0, pi / 2}, {0.0, 0.107, 0.0}};

// T_i = RotX(alpha) TransX(a) TransZ(d) RotZ(theta).
Isometry3d craig(const DhRow& row, double theta) {
  Isometry3d T = Isometry3d::Identity();
  T.rotate(Eigen::AngleAxisd(row.alpha, Vector3d::UnitX()));
  T.translate(Vector3d(row.a, 0.0, row.d));
  T.rotate(Eigen::AngleAxisd(theta, Vector3d::UnitZ()));
  return T;
}

// Pose of DH frame `n` (1..7 joint frames = panda_link1..7, 8 = flange) in link0.
Isometry3d dhPose(const Vector7d& q, int n) {
  Isometry3d T = Isometry3d::Identity();
  for (int i = 0; i < n; ++i) T = T * craig(kPandaDh[i], i < kArmDof ? q(i) : 0.0);
  return T;
}

Vector3d logRotation(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

double rotationDistance(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return logRotation(A * B.transpose()).norm();
}

// --- finite differences of FK -----------------------------------------------------------------

constexpr double kFdStep = 1e-6;

Jacobian fdZeroJacobian(ArmModel& model, const Vector7d& q, FrameId frame) {
  Jacobian J;
  for (int k = 0; k < kArmDof; ++k) {
    Vector7d q_p = q;
    Vector7d q_m = q;
    q_p(k) += kFdStep;
    q_m(k) -= kFdStep;
    const Isometry3d X_p = model.pose(q_p, frame);
    const Isometry3d X_m = model.pose(q_m, frame);
    J.col(k).head<3>() = (X_p.translation() - X_m.translation()) / (2 * kFdStep);
    // R(q + h) = exp([w 2h]) R(q - h) for w expressed in O.
    J.col(k).tail<3>() = logRotation(X_p.linear() * X_m.linear().transpose()) / (2 * kFdStep);
  }
  return J;
}

Jacobian fdBodyJacobian(ArmModel& model, const Vector7d& q, FrameId frame) {
  const Eigen::Matrix3d R_OF = model.pose(q, frame).linear();
  Jacobian J;
  for (int k = 0; k < kArmDof; ++k) {
    Vector7d q_p = q;
    Vector7d q_m = q;
    q_p(k) += kFdStep;
    q_m(k) -= kFdStep;
    const Isometry3d X_p = model.pose(q_p, frame);
    const Isometry3d X_m = model.pose(q_m, frame);
    J.col(k).head<3>() = R_OF.transpose() * (X_p.translation() - X_m.translation()) / (2 * kFdStep);
    // R(q + h) = R(q - h) exp([w_F 2h]) for w_F expressed in F.
    J.col(k).tail<3>() = logRotation(X_m.linear().transpose() * X_p.linear()) / (2 * kFdStep);
  }
  return J;
}

// --- every massive body of the URDF, as it hangs off the model's chain --------------------------
// Walks urdfdom's tree directly (not urdf_to_kdl): each body is a link with an <inertial>, rigidly
// attached (all joints off the chain at zero) to chain frame `frame`.

Isometry3d toIsometry(const urdf::Pose& pose) {
  Isometry3d X = Isometry3d::Identity();
  X.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .toRotationMatrix();
  X.translation() = Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

struct Body {
  std::string link;
  FrameId frame;        // chain frame A it rides on
  Isometry3d X_AI;      // its <inertial> frame I (origin at the COM) in A
  double m{0};          // [kg]
  Eigen::Matrix3d I_I;  // about the COM, in I's axes [kg m^2], as the URDF writes it
};

void collectBodies(const urdf::Link& link, const Isometry3d& X_AL, FrameId frame,
                   const std::string& skip_child, std::vector<Body>& out) {
  if (link.inertial) {
    const urdf::Inertial& in = *link.inertial;
    Body body{link.name, frame, X_AL * toIsometry(in.origin), in.mass, Eigen::Matrix3d()};
    body.I_I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    out.push_back(body);
  }
  for (const auto& joint : link.child_joints) {
    if (joint->child_link_name == skip_child) continue;
    for (const auto& child : link.child_links) {
      if (child->name != joint->child_link_name) continue;
      collectBodies(*child, X_AL * toIsometry(joint->parent_to_joint_origin_transform), frame,
                    std::string(), out);
    }
  }
}

std::vector<Body> bodiesOnChain(const urdf::ModelInterface& urdf, const ArmModel& model) {
  std::vector<Body> out;
  // The base link (frame 0) is fixed to O and contributes nothing to the arm's dynamics.
  for (int f = 1; f < model.chainLength(); ++f) {
    const FrameId frame{f};
    const std::string next =
        f + 1 < model.chainLength() ? model.linkName(FrameId{f + 1}) : std::string();
    collectBodies(*urdf.getLink(model.linkName(frame)), Isometry3d::Identity(), frame, next, out);
  }
  return out;
}

Isometry3d bodyPose(ArmModel& model, const Vector7d& q, const Body& body) {
  return model.pose(q, body.frame) * body.X_AI;
}

// V(q) = -sum m g_O^T p_C [J].
double potentialEnergy(ArmModel& model, const std::vector<Body>& bodies, const Vector7d& q) {
  double V = 0.0;
  for (const Body& b : bodies) {
    V -= b.m * model.gravity_O().dot(bodyPose(model, q, b).translation());
  }
  return V;
}

// T = sum 1/2 m v_C^2 + 1/2 w_I^T I_I w_I, velocities by central differences along dq [J].
double kineticEnergy(ArmModel& model, const std::vector<Body>& bodies, const Vector7d& q,
                     const Vector7d& dq) {
  const double h = kFdStep;
  double T = 0.0;
  for (const Body& b : bodies) {
    const Isometry3d X_p = bodyPose(model, q + h * dq, b);
    const Isometry3d X_m = bodyPose(model, q - h * dq, b);
    const Vector3d v_C = (X_p.translation() - X_m.translation()) / (2 * h);
    const Vector3d w_I = logRotation(X_m.linear().transpose() * X_p.linear()) / (2 * h);
    T += 0.5 * b.m * v_C.squaredNorm() + 0.5 * w_I.dot(b.I_I * w_I);
  }
  return T;
}

// --- the models ---------------------------------------------------------------------------------

ArmModel panda() {
  return ArmModel::fromFile(fixturePath("panda.urdf"), "panda_link0", "panda_link8");
}
ArmModel pandaFtHand() {
  return ArmModel::fromFile(fixturePath("panda_ft_hand.urdf"), "panda_link0", "hand_frame");
}

// panda_ft_hand.urdf plus side branches: a two-link finger (revolute, continuous) off the hand
// and a camera fixed to link 4, with rotated inertial frames, so that folding is exercised.
std::string pandaWithBranchesXml() {
  std::string xml = readText(fixturePath("panda_ft_hand.urdf"));
  const std::string branches = R"(
  <link name="finger">
    <inertial>
      <origin xyz="0.01 0.02 0.03" rpy="0.3 -0.2 0.5"/>
      <mass value="0.2"/>
      <inertia ixx="4e-4" ixy="1e-5" ixz="-2e-5" iyy="3e-4" iyz="3e-5" izz="2e-4"/>
    </inertial>
  </link>
  <joint name="finger_joint" type="revolute">
    <parent link="hand_base"/>
    <child link="finger"/>
    <origin xyz="0.03 0.01 0.08" rpy="0 0.4 0.2"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="1" velocity="1" effort="1"/>
  </joint>
  <link name="finger_tip">
    <inertial>
      <origin xyz="0 0 0.02" rpy="1.0 0 -0.7"/>
      <mass value="0.05"/>
      <inertia ixx="2e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="5e-6"/>
    </inertial>
  </link>
  <joint name="finger_tip_joint" type="continuous">
    <parent link="finger"/>
    <child link="finger_tip"/>
    <origin xyz="0 0 0.05" rpy="0.1 0 0"/>
    <axis xyz="1 0 0"/>
  </joint>
  <link name="elbow_camera">
    <inertial>
      <origin xyz="0.02 -0.01 0.04" rpy="0 0.6 0"/>
      <mass value="0.4"/>
      <inertia ixx="6e-4" ixy="0" ixz="0" iyy="4e-4" iyz="0" izz="3e-4"/>
    </inertial>
  </link>
  <joint name="elbow_camera_mount" type="fixed">
    <parent link="panda_link4"/>
    <child link="elbow_camera"/>
    <origin xyz="-0.05 0.08 0.06" rpy="0.5 0 1.0"/>
  </joint>
</robot>)";
  xml.replace(xml.rfind("</robot>"), std::string("</robot>").size(), branches);
  return xml;
}

// Removes the <inertial> block of `link` from URDF text.
std::string withoutInertial(std::string xml, const std::string& link) {
  const std::size_t link_at = xml.find("<link name=\"" + link + "\"");
  const std::size_t begin = xml.find("<inertial>", link_at);
  const std::size_t end = xml.find("</inertial>", begin) + std::string("</inertial>").size();
  EXPECT_LT(begin, xml.find("</link>", link_at)) << link << " has no <inertial>";
  xml.erase(begin, end - begin);
  return xml;
}

// ================================================================================================
// Kinematics

TEST(ArmModelKinematics, FlangeAndLinksMatchTheDhTable) {
  ArmModel model = panda();
  std::mt19937 rng(20240611);
  for (int trial = 0; trial < 100; ++trial) {
    const Vector7d q = randomQ(rng);
    for (int n = 1; n <= 8; ++n) {
      const std::string link = "panda_link" + std::to_string(n);
      const Isometry3d X_expected = dhPose(q, n);
      const Isometry3d X_OF = model.pose(q, model.frame(link));
      EXPECT_LT((X_OF.translation() - X_expected.translation()).norm(), 1e-9)
          << link << " trial " << trial;
      EXPECT_LT((X_OF.linear() - X_expected.linear()).cwiseAbs().maxCoeff(), 1e-9)
          << link << " trial " << trial;
    }
  }
}

TEST(ArmModelKinematics, BaseFrameIsIdentityAndFramesAreNamed) {
  ArmModel model = pandaFtHand();
  EXPECT_EQ(model.frame("panda_link0"), FrameId{0});
  // panda_link0..8, ft_sensor_link, ft_sensor_frame, hand_base, hand_frame.
  EXPECT_EQ(model.chainLength(), 13);
  EXPECT_EQ(model.tipFrame(), model.frame("hand_frame"));
  EXPECT_EQ(model.linkName(model.frame("ft_sensor_frame")), "ft_sensor_frame");
  const Vector7d q = Vector7d::Constant(0.3);
  EXPECT_TRUE(model.pose(q, FrameId{0}).isApprox(Isometry3d::Identity(), 1e-15));
}

TEST(ArmModelKinematics, FixedFramesBeyondTheFlangeFollowTheUrdfOrigins) {
  ArmModel model = pandaFtHand();
  std::mt19937 rng(7);
  // From panda_ft_hand.urdf: ft_sensor_frame is 0.05 m above the flange; hand_frame is
  // (-0.02, 0, 0.06) from hand_base (= ft_sensor_frame), rotated -pi/2 about y.
  Isometry3d X_F_ft = Isometry3d::Identity();
  X_F_ft.translation() = Vector3d(0, 0, 0.05);
  Isometry3d X_ft_hand = Isometry3d::Identity();
  X_ft_hand.translation() = Vector3d(-0.02, 0, 0.06);
  X_ft_hand.linear() << 0, 0, -1,  // RotY(-pi/2), written out
      0, 1, 0,                     //
      1, 0, 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Vector7d q = randomQ(rng);
    const Isometry3d X_expected = dhPose(q, 8) * X_F_ft * X_ft_hand;
    const Isometry3d X_OH = model.pose(q, model.frame("hand_frame"));
    EXPECT_LT((X_OH.translation() - X_expected.translation()).norm(), 1e-9);
    EXPECT_LT(rotationDistance(X_OH.linear(), X_expected.linear()), 1e-9);
  }
}

TEST(ArmModelKinematics, JacobiansMatchFiniteDifferencesOfFk) {
  ArmModel model = pandaFtHand();
  std::mt19937 rng(42);
  for (const char* link :
       {"panda_link3", "panda_link6", "panda_link8", "ft_sensor_frame", "hand_frame"}) {
    const FrameId frame = model.frame(link);
    for (int trial = 0; trial < 10; ++trial) {
      const Vector7d q = randomQ(rng);
      Jacobian O_J_F;
      Jacobian F_J_F;
      model.zeroJacobian(q, frame, O_J_F);
      model.bodyJacobian(q, frame, F_J_F);
      EXPECT_LT((O_J_F - fdZeroJacobian(model, q, frame)).cwiseAbs().maxCoeff(), 1e-7) << link;
      EXPECT_LT((F_J_F - fdBodyJacobian(model, q, frame)).cwiseAbs().maxCoeff(), 1e-7) << link;
    }
  }
  // Joints beyond the frame do not move it.
  Jacobian O_J_3;
  model.zeroJacobian(Vector7d::Constant(0.2), model.frame("panda_link3"), O_J_3);
  EXPECT_EQ(O_J_3.rightCols<4>().cwiseAbs().maxCoeff(), 0.0);
}

TEST(ArmModelKinematics, LimitsComeFromTheUrdf) {
  ArmModel model = panda();
  const JointLimits& limits = model.limits();
  EXPECT_EQ(limits.q_min, kQMin);
  EXPECT_EQ(limits.q_max, kQMax);
  EXPECT_EQ(limits.dq_max, kDqMax);
  EXPECT_EQ(limits.tau_max, kTauMax);
}

// ================================================================================================
// Dynamics

class ArmModelDynamics : public ::testing::TestWithParam<const char*> {
 protected:
  // Each parameter is a model whose every massive body bodiesOnChain() can list.
  void SetUp() override {
    const std::string which = GetParam();
    if (which == "panda") {
      xml_ = readText(fixturePath("panda.urdf"));
      tip_ = "panda_link8";
    } else if (which == "ft_hand") {
      xml_ = readText(fixturePath("panda_ft_hand.urdf"));
      tip_ = "hand_frame";
    } else if (which == "branches_to_hand_frame") {
      xml_ = pandaWithBranchesXml();
      tip_ = "hand_frame";
    } else {  // branches, with the sensor, hand and finger all beyond the tip
      xml_ = pandaWithBranchesXml();
      tip_ = "panda_link8";
    }
    urdf_ = parseUrdf(xml_, which);
  }
  ArmModel model() const { return ArmModel::fromString(xml_, GetParam(), "panda_link0", tip_); }

  std::string xml_;
  std::string tip_;
  urdf::ModelInterfaceSharedPtr urdf_;
};

INSTANTIATE_TEST_SUITE_P(Models, ArmModelDynamics,
                         ::testing::Values("panda", "ft_hand", "branches_to_hand_frame",
                                           "branches_to_flange"));

TEST_P(ArmModelDynamics, MassMatrixIsSymmetricPositiveDefinite) {
  ArmModel m = model();
  std::mt19937 rng(1);
  for (int trial = 0; trial < 50; ++trial) {
    Matrix7d M;
    m.mass(randomQ(rng), M);
    EXPECT_LT((M - M.transpose()).cwiseAbs().maxCoeff(), 1e-12);
    const Eigen::SelfAdjointEigenSolver<Matrix7d> eig(M);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  }
}

TEST_P(ArmModelDynamics, KineticEnergyMatchesTheSumOverLinks) {
  ArmModel m = model();
  const std::vector<Body> bodies = bodiesOnChain(*urdf_, m);
  std::mt19937 rng(2);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector7d q = randomQ(rng);
    const Vector7d dq = randomDq(rng);
    Matrix7d M;
    m.mass(q, M);
    const double T_model = 0.5 * dq.dot(M * dq);
    const double T_links = kineticEnergy(m, bodies, q, dq);
    EXPECT_NEAR(T_model, T_links, 1e-7 * (1.0 + T_links)) << "trial " << trial;
  }
}

TEST_P(ArmModelDynamics, GravityIsTheGradientOfThePotential) {
  ArmModel m = model();
  const std::vector<Body> bodies = bodiesOnChain(*urdf_, m);
  std::mt19937 rng(3);
  for (const Vector3d& g_O : {Vector3d(0, 0, -9.81), Vector3d(2.0, -3.0, -8.9)}) {
    m.setGravity_O(g_O);
    EXPECT_EQ(m.gravity_O(), g_O);
    for (int trial = 0; trial < 20; ++trial) {
      const Vector7d q = randomQ(rng);
      Vector7d tau_g;
      m.gravity(q, tau_g);
      Vector7d dV;
      for (int k = 0; k < kArmDof; ++k) {
        Vector7d q_p = q;
        Vector7d q_m = q;
        q_p(k) += kFdStep;
        q_m(k) -= kFdStep;
        dV(k) = (potentialEnergy(m, bodies, q_p) - potentialEnergy(m, bodies, q_m)) / (2 * kFdStep);
      }
      EXPECT_LT((tau_g - dV).cwiseAbs().maxCoeff(), 1e-6) << "trial " << trial;
    }
  }
}

TEST_P(ArmModelDynamics, CoriolisMatchesChristoffelSymbolsOfTheMassMatrix) {
  ArmModel m = model();
  std::mt19937 rng(4);
  for (int trial = 0; trial < 10; ++trial) {
    const Vector7d q = randomQ(rng);
    const Vector7d dq = randomDq(rng);
    Matrix7d dM[kArmDof];  // dM[k] = dM/dq_k
    for (int k = 0; k < kArmDof; ++k) {
      Vector7d q_p = q;
      Vector7d q_m = q;
      q_p(k) += kFdStep;
      q_m(k) -= kFdStep;
      Matrix7d M_p;
      Matrix7d M_m;
      m.mass(q_p, M_p);
      m.mass(q_m, M_m);
      dM[k] = (M_p - M_m) / (2 * kFdStep);
    }
    // c_i = sum_jk (dM_ij/dq_k - 1/2 dM_jk/dq_i) dq_j dq_k.
    Vector7d c_expected = Vector7d::Zero();
    for (int i = 0; i < kArmDof; ++i) {
      for (int j = 0; j < kArmDof; ++j) {
        for (int k = 0; k < kArmDof; ++k) {
          c_expected(i) += (dM[k](i, j) - 0.5 * dM[i](j, k)) * dq(j) * dq(k);
        }
      }
    }
    Vector7d c;
    m.coriolis(q, dq, c);
    EXPECT_LT((c - c_expected).cwiseAbs().maxCoeff(), 1e-6) << "trial " << trial;
  }
}

TEST_P(ArmModelDynamics, CoriolisAndGravityMatchKdlNewtonEuler) {
  ArmModel m = model();
  const UrdfChain chain = urdfToKdlChain(*urdf_, GetParam(), "panda_link0", tip_);
  const Vector3d& g_O = m.gravity_O();
  KDL::ChainIdSolver_RNE rne(chain.chain, KDL::Vector(g_O.x(), g_O.y(), g_O.z()));
  const KDL::Wrenches no_wrench(chain.chain.getNrOfSegments(), KDL::Wrench::Zero());
  KDL::JntArray q_kdl(kArmDof);
  KDL::JntArray dq_kdl(kArmDof);
  KDL::JntArray zero(kArmDof);
  KDL::JntArray tau_moving(kArmDof);
  KDL::JntArray tau_rest(kArmDof);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector7d q = randomQ(rng);
    const Vector7d dq = randomDq(rng);
    q_kdl.data = q;
    dq_kdl.data = dq;
    ASSERT_EQ(rne.CartToJnt(q_kdl, dq_kdl, zero, no_wrench, tau_moving), 0);
    ASSERT_EQ(rne.CartToJnt(q_kdl, zero, zero, no_wrench, tau_rest), 0);
    Vector7d c;
    Vector7d tau_g;
    m.coriolis(q, dq, c);
    m.gravity(q, tau_g);
    EXPECT_LT((c - (tau_moving.data - tau_rest.data)).cwiseAbs().maxCoeff(), 1e-10);
    EXPECT_LT((tau_g - tau_rest.data).cwiseAbs().maxCoeff(), 1e-10);
  }
}

TEST(ArmModelFolding, SubtreeBeyondTheTipIsFolded) {
  // The same arm, cut at the flange or at the hand frame: the hand's mass rides on link 7 in
  // both, so the dynamics agree.
  ArmModel to_flange =
      ArmModel::fromFile(fixturePath("panda_ft_hand.urdf"), "panda_link0", "panda_link8");
  ArmModel to_hand = pandaFtHand();
  std::mt19937 rng(6);
  for (int trial = 0; trial < 10; ++trial) {
    const Vector7d q = randomQ(rng);
    const Vector7d dq = randomDq(rng);
    Matrix7d M_a;
    Matrix7d M_b;
    Vector7d g_a;
    Vector7d g_b;
    Vector7d c_a;
    Vector7d c_b;
    to_flange.mass(q, M_a);
    to_hand.mass(q, M_b);
    to_flange.gravity(q, g_a);
    to_hand.gravity(q, g_b);
    to_flange.coriolis(q, dq, c_a);
    to_hand.coriolis(q, dq, c_b);
    EXPECT_LT((M_a - M_b).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((g_a - g_b).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((c_a - c_b).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(ArmModelFolding, FixedJointsBeforeTheFirstMovingOneChangeOnlyTheBaseFrame) {
  // Base `world` instead of right_panda_link0: two fixed joints (world -> torso -> link0) lead
  // the chain. Joint-space dynamics do not depend on where O is; poses move by X_world_link0,
  // which avatar.urdf states as the torso mount (the world -> torso joint is identity).
  const std::string path = fixturePath("avatar.urdf");
  ArmModel from_world = ArmModel::fromFile(path, "world", "right_hand_frame");
  ArmModel from_link0 = ArmModel::fromFile(path, "right_panda_link0", "right_hand_frame");
  urdf::Pose mount;
  mount.position = urdf::Vector3(0.0, -0.13161354054, 1.2665);
  mount.rotation.setFromRPY(3.14159265359, 1.047197551197, 1.570796326795);
  const Isometry3d X_W_O = toIsometry(mount);
  EXPECT_LT((from_world.gravity_O() - Vector3d(0, 0, -9.81)).norm(), 1e-12);

  std::mt19937 rng(11);
  for (int trial = 0; trial < 10; ++trial) {
    const Vector7d q = randomQ(rng);
    const Vector7d dq = randomDq(rng);
    Matrix7d M_w;
    Matrix7d M_o;
    Vector7d c_w;
    Vector7d c_o;
    Vector7d g_w;
    Vector7d g_o;
    from_world.mass(q, M_w);
    from_link0.mass(q, M_o);
    from_world.coriolis(q, dq, c_w);
    from_link0.coriolis(q, dq, c_o);
    from_world.gravity(q, g_w);
    from_link0.gravity(q, g_o);
    EXPECT_LT((M_w - M_o).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((c_w - c_o).cwiseAbs().maxCoeff(), 1e-11);
    EXPECT_LT((g_w - g_o).cwiseAbs().maxCoeff(), 1e-9);
    const Isometry3d X_W_H = from_world.pose(q, from_world.tipFrame());
    const Isometry3d X_expected = X_W_O * from_link0.pose(q, from_link0.tipFrame());
    EXPECT_LT((X_W_H.matrix() - X_expected.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(UrdfToKdl, InertiaIsRotatedFromTheInertialFrameIntoTheLinkFrame) {
  // Worked by hand: diag(1, 2, 3) about the COM in a frame turned +pi/2 about z is diag(2, 1, 3)
  // in the link frame; the COM at (0.1, 0, 0) with 2 kg adds m (|c|^2 1 - c c^T) =
  // diag(0, 0.02, 0.02) about the link origin.
  urdf::Inertial inertial;
  inertial.mass = 2.0;
  inertial.origin.position = urdf::Vector3(0.1, 0.0, 0.0);
  inertial.origin.rotation.setFromRPY(0.0, 0.0, pi / 2);
  inertial.ixx = 1.0;
  inertial.iyy = 2.0;
  inertial.izz = 3.0;
  const KDL::RigidBodyInertia I = toKdlInertia(inertial);
  EXPECT_DOUBLE_EQ(I.getMass(), 2.0);
  EXPECT_NEAR((I.getCOG() - KDL::Vector(0.1, 0, 0)).Norm(), 0.0, 1e-15);
  const KDL::RotationalInertia I_o = I.getRotationalInertia();
  const double expected[9] = {2.0, 0, 0, 0, 1.02, 0, 0, 0, 3.02};
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(I_o.data[i], expected[i], 1e-12) << "entry " << i;
}

// ================================================================================================
// A mounted arm: the avatar's right Panda hangs from the torso.

TEST(ArmModelMounted, GravityInOFollowsTheMountRotation) {
  ArmModel right =
      ArmModel::fromFile(fixturePath("avatar.urdf"), "right_panda_link0", "right_hand_frame");
  ArmModel left =
      ArmModel::fromFile(fixturePath("avatar.urdf"), "left_panda_link0", "left_hand_frame");
  // avatar.urdf: world -> torso is identity; torso -> right_panda_link0 has rpy (r, p, y) =
  // (pi, pi/3, pi/2), left (-pi, pi/3, -pi/2). R_WO = Rz(y) Ry(p) Rx(r), and g_O = R_WO^T g_W
  // with g_W = (0, 0, -9.81) is -9.81 times the third row of R_WO, which Rz does not change:
  // row 3 of Ry(p) Rx(r) = (-sin p, cos p sin r, cos p cos r).
  const auto g_O_for = [](double r, double p) {
    return Vector3d(9.81 * std::sin(p), -9.81 * std::cos(p) * std::sin(r),
                    -9.81 * std::cos(p) * std::cos(r));
  };
  // = (8.4957, 0, 4.905): the base's z axis points half down, so gravity has +z in O.
  EXPECT_LT((right.gravity_O() - g_O_for(3.14159265359, 1.047197551197)).norm(), 1e-9);
  EXPECT_LT((left.gravity_O() - g_O_for(-3.14159265359, 1.047197551197)).norm(), 1e-9);
  EXPECT_NEAR(right.gravity_O().norm(), 9.81, 1e-12);
}

TEST(ArmModelMounted, FoldedHandMassShowsInGravityTorques) {
  const std::string xml = readText(fixturePath("avatar.urdf"));
  ArmModel with_hand =
      ArmModel::fromString(xml, "avatar.urdf", "right_panda_link0", "right_hand_frame");
  const std::string bare_xml =
      withoutInertial(withoutInertial(xml, "right_ft_sensor_link"), "right_hand_base");
  ArmModel without_hand = ArmModel::fromString(bare_xml, "avatar_without_hand.urdf",
                                               "right_panda_link0", "right_hand_frame");

  // The sensor and hand as one point mass in the flange frame F, from the URDF directly.
  const urdf::ModelInterfaceSharedPtr urdf = parseUrdf(xml, "avatar.urdf");
  const FrameId flange = with_hand.frame("right_panda_link8");
  std::vector<Body> load;
  collectBodies(*urdf->getLink("right_panda_link8"), Isometry3d::Identity(), flange, std::string(),
                load);
  ASSERT_EQ(load.size(), 2u);  // right_ft_sensor_link, right_hand_base
  double m_load = 0.0;
  Vector3d mc_F = Vector3d::Zero();
  for (const Body& b : load) {
    m_load += b.m;
    mc_F += b.m * b.X_AI.translation();
  }
  const Vector3d F_p_C = mc_F / m_load;
  EXPECT_GT(m_load, 1.0);

  std::mt19937 rng(8);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector7d q = randomQ(rng);
    Vector7d tau_with;
    Vector7d tau_without;
    with_hand.gravity(q, tau_with);
    without_hand.gravity(q, tau_without);
    // J_C: the flange Jacobian moved to the load's COM, v_C = v_F + w x (p_C - p_F).
    const Isometry3d X_OF = with_hand.pose(q, flange);
    Jacobian O_J_F;
    with_hand.zeroJacobian(q, flange, O_J_F);
    const Vector3d r = X_OF.linear() * F_p_C;
    Eigen::Matrix<double, 3, kArmDof> J_C = O_J_F.topRows<3>();
    for (int k = 0; k < kArmDof; ++k) J_C.col(k) += O_J_F.col(k).tail<3>().cross(r);
    // Holding the load's weight m g_O at its COM takes tau = -J_C^T m g_O.
    const Vector7d expected = -J_C.transpose() * (m_load * with_hand.gravity_O());
    EXPECT_LT((tau_with - tau_without - expected).cwiseAbs().maxCoeff(), 1e-10);
  }
}

// ================================================================================================
// Inverse kinematics

TEST(ArmModelIk, StepsConvergeToAReachablePose) {
  ArmModel model = pandaFtHand();
  const FrameId tip = model.tipFrame();
  std::mt19937 rng(9);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector7d q_target = randomQ(rng);
    const Isometry3d X_OF_d = model.pose(q_target, tip);
    Vector7d q = q_target;
    for (int i = 0; i < kArmDof; ++i) {
      q(i) += std::uniform_real_distribution<double>(-0.3, 0.3)(rng);
    }
    for (int step = 0; step < 50; ++step) q += model.ikStep(q, X_OF_d, tip, 1e-2);
    const Isometry3d X_OF = model.pose(q, tip);
    EXPECT_LT((X_OF.translation() - X_OF_d.translation()).norm(), 1e-6) << "trial " << trial;
    EXPECT_LT(rotationDistance(X_OF.linear(), X_OF_d.linear()), 1e-6) << "trial " << trial;
  }
}

TEST(ArmModelIk, OneStepReducesTheError) {
  ArmModel model = panda();
  const FrameId tip = model.tipFrame();
  std::mt19937 rng(10);
  const auto error = [&](const Vector7d& q, const Isometry3d& X_d) {
    const Isometry3d X = model.pose(q, tip);
    Vector6d e;
    e << X_d.translation() - X.translation(), logRotation(X_d.linear() * X.linear().transpose());
    return e.norm();
  };
  for (int trial = 0; trial < 20; ++trial) {
    const Vector7d q_target = randomQ(rng);
    const Isometry3d X_OF_d = model.pose(q_target, tip);
    const Vector7d q = q_target + 0.1 * randomDq(rng);
    const Vector7d dq = model.ikStep(q, X_OF_d, tip, 1e-2);
    EXPECT_LT(error(q + dq, X_OF_d), 0.5 * error(q, X_OF_d)) << "trial " << trial;
  }
  // At the target the step is zero.
  const Vector7d q0 = randomQ(rng);
  EXPECT_LT(model.ikStep(q0, model.pose(q0, tip), tip, 1e-2).norm(), 1e-12);
}

// ================================================================================================
// Bad input: one clear ModelError naming the file and the link, never a crash.

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ModelError& e) {
    return e.what();
  } catch (...) {
    return "a different exception";
  }
  return "no exception";
}

::testing::AssertionResult Contains(const std::string& message, const std::string& part) {
  if (message.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << message << "\" lacks \"" << part << "\"";
}

TEST(ArmModelErrors, MissingFile) {
  const std::string message = errorOf(
      [] { (void)ArmModel::fromFile("fixtures/urdf/no_such.urdf", "panda_link0", "panda_link8"); });
  EXPECT_TRUE(Contains(message, "fixtures/urdf/no_such.urdf: URDF file not found"));
}

TEST(ArmModelErrors, MalformedXml) {
  const std::string message = errorOf(
      [] { (void)ArmModel::fromString("<robot name=\"x\"><link name=", "broken.urdf", "a", "b"); });
  EXPECT_TRUE(Contains(message, "broken.urdf: malformed URDF"));
  EXPECT_TRUE(Contains(errorOf([] { (void)ArmModel::fromString("", "empty.urdf", "a", "b"); }),
                       "empty.urdf: malformed URDF"));
  // Well-formed XML that is not a valid URDF: a joint naming a link that does not exist.
  EXPECT_TRUE(Contains(errorOf([] {
                         (void)ArmModel::fromString(
                             R"(<robot name="r"><link name="a"/><joint name="j" type="fixed">)"
                             R"(<parent link="a"/><child link="ghost"/></joint></robot>)",
                             "ghost.urdf", "a", "ghost");
                       }),
                       "ghost.urdf: malformed URDF"));
}

TEST(ArmModelErrors, MissingLinkNamesFileAndLink) {
  const std::string path = fixturePath("panda.urdf");
  EXPECT_TRUE(Contains(errorOf([&] { (void)ArmModel::fromFile(path, "panda_link0", "foo"); }),
                       path + ": link 'foo' not found"));
  EXPECT_TRUE(Contains(errorOf([&] { (void)ArmModel::fromFile(path, "bar", "panda_link8"); }),
                       path + ": link 'bar' not found"));
}

TEST(ArmModelErrors, WrongNumberOfJoints) {
  const std::string path = fixturePath("panda.urdf");
  EXPECT_TRUE(
      Contains(errorOf([&] { (void)ArmModel::fromFile(path, "panda_link0", "panda_link5"); }),
               "has 5 moving joints; an arm model needs 7"));
  EXPECT_TRUE(
      Contains(errorOf([&] { (void)ArmModel::fromFile(path, "panda_link0", "panda_link0"); }),
               "has 0 moving joints"));
}

TEST(ArmModelErrors, TipNotBelowBase) {
  const std::string path = fixturePath("avatar.urdf");
  EXPECT_TRUE(Contains(
      errorOf([&] { (void)ArmModel::fromFile(path, "right_panda_link0", "left_hand_frame"); }),
      "link 'left_hand_frame' is not below link 'right_panda_link0'"));
}

TEST(ArmModelErrors, MovingJointBetweenRootAndBase) {
  std::string xml = readText(fixturePath("panda.urdf"));
  xml.replace(xml.rfind("</robot>"), 8, R"(
  <link name="rail"/>
  <joint name="rail_joint" type="prismatic">
    <parent link="rail"/>
    <child link="panda_link0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1" velocity="1" effort="100"/>
  </joint>
</robot>)");
  EXPECT_TRUE(Contains(
      errorOf([&] { (void)ArmModel::fromString(xml, "rail.urdf", "panda_link0", "panda_link8"); }),
      "rail.urdf: joint 'rail_joint' between the root link 'rail' and the base "
      "link 'panda_link0' is prismatic; it must be fixed"));
}

TEST(ArmModelErrors, UnsupportedJointOnTheChain) {
  std::string xml = readText(fixturePath("panda.urdf"));
  const std::string fixed = "name=\"panda_joint8\" type=\"fixed\"";
  xml.replace(xml.find(fixed), fixed.size(), "name=\"panda_joint8\" type=\"floating\"");
  EXPECT_TRUE(Contains(errorOf([&] {
                         (void)ArmModel::fromString(xml, "floating.urdf", "panda_link0",
                                                    "panda_link8");
                       }),
                       "floating.urdf: joint 'panda_joint8' on the chain is floating"));
}

TEST(ArmModelErrors, FrameQueries) {
  ArmModel model = panda();
  EXPECT_TRUE(Contains(errorOf([&] { (void)model.frame("hand_frame"); }),
                       "panda.urdf: link 'hand_frame' is not on the chain"));
  EXPECT_TRUE(Contains(errorOf([&] { (void)model.linkName(FrameId{9}); }),
                       "frame index 9 is not on the chain"));
  // On the real-time path a bad FrameId cannot throw: it poisons the output with NaN.
  const Vector7d q = Vector7d::Zero();
  EXPECT_TRUE(model.pose(q, FrameId{-1}).matrix().hasNaN());
  Jacobian J;
  model.zeroJacobian(q, FrameId{9}, J);
  EXPECT_TRUE(J.hasNaN());
  model.bodyJacobian(q, FrameId{9}, J);
  EXPECT_TRUE(J.hasNaN());
  EXPECT_TRUE(model.ikStep(q, Isometry3d::Identity(), FrameId{9}, 0.1).hasNaN());
}

TEST(ArmModel, MovesWithItsWorkspace) {
  ArmModel a = panda();
  const Vector7d q = Vector7d::Constant(0.1);
  const Isometry3d X = a.pose(q, a.tipFrame());
  ArmModel b = std::move(a);
  EXPECT_TRUE(b.pose(q, b.tipFrame()).isApprox(X, 1e-15));
  ArmModel c = pandaFtHand();
  c = std::move(b);
  EXPECT_EQ(c.chainLength(), 9);
  EXPECT_TRUE(c.pose(q, c.tipFrame()).isApprox(X, 1e-15));
}

}  // namespace
}  // namespace hil::controllers
