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

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>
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

// Both Jacobians of `frame` at q from central differences of the model's FK: O_J_F from
// positions and R(q + h) = exp([w 2h]) R(q - h) (w in O), F_J_F from the same poses with
// R(q + h) = R(q - h) exp([w_F 2h]) (w_F in F).
void fdJacobians(const ArmModel& model, ArmData& data, const Vector7d& q, FrameId frame,
                 Jacobian& O_J_F, Jacobian& F_J_F) {
  const Eigen::Matrix3d R_OF = model.pose(data, q, frame).linear();
  for (int k = 0; k < kArmDof; ++k) {
    Vector7d q_p = q;
    Vector7d q_m = q;
    q_p(k) += kFdStep;
    q_m(k) -= kFdStep;
    const Isometry3d X_p = model.pose(data, q_p, frame);
    const Isometry3d X_m = model.pose(data, q_m, frame);
    const Vector3d dp = (X_p.translation() - X_m.translation()) / (2 * kFdStep);
    O_J_F.col(k).head<3>() = dp;
    O_J_F.col(k).tail<3>() = logRotation(X_p.linear() * X_m.linear().transpose()) / (2 * kFdStep);
    F_J_F.col(k).head<3>() = R_OF.transpose() * dp;
    F_J_F.col(k).tail<3>() = logRotation(X_m.linear().transpose() * X_p.linear()) / (2 * kFdStep);
  }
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

Isometry3d bodyPose(const ArmModel& model, ArmData& data, const Vector7d& q, const Body& body) {
  return model.pose(data, q, body.frame) * body.X_AI;
}

// V(q) = -sum m g_O^T p_C [J].
double potentialEnergy(const ArmModel& model, ArmData& data, const std::vector<Body>& bodies,
                       const Vector7d& q) {
  double V = 0.0;
  for (const Body& b : bodies) {
    V -= b.m * model.gravity_O().dot(bodyPose(model, data, q, b).translation());
  }
  return V;
}

// T = sum 1/2 m v_C^2 + 1/2 w_I^T I_I w_I, velocities by central differences along dq [J].
double kineticEnergy(const ArmModel& model, ArmData& data, const std::vector<Body>& bodies,
                     const Vector7d& q, const Vector7d& dq) {
  const double h = kFdStep;
  double T = 0.0;
  for (const Body& b : bodies) {
    const Isometry3d X_p = bodyPose(model, data, q + h * dq, b);
    const Isometry3d X_m = bodyPose(model, data, q - h * dq, b);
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

// A URDF <link> with its <inertial>: `origin` the attributes of <origin> (xyz, rpy), `inertia`
// those of <inertia>.
std::string inertialLink(const std::string& name, const std::string& origin, double mass,
                         const std::string& inertia) {
  return "  <link name=\"" + name + "\">\n    <inertial>\n      <origin " + origin +
         "/>\n      <mass value=\"" + std::to_string(mass) + "\"/>\n      <inertia " + inertia +
         "/>\n    </inertial>\n  </link>\n";
}

// A URDF <joint>; `rest` is what follows <origin> (axis, limit), if anything.
std::string joint(const std::string& name, const std::string& type, const std::string& parent,
                  const std::string& child, const std::string& origin,
                  const std::string& rest = "") {
  return "  <joint name=\"" + name + "\" type=\"" + type + "\">\n    <parent link=\"" + parent +
         "\"/>\n    <child link=\"" + child + "\"/>\n    <origin " + origin + "/>\n" + rest +
         "  </joint>\n";
}

// panda_ft_hand.urdf plus side branches: a two-link finger (revolute, continuous) off the hand
// and a camera fixed to link 4, with rotated inertial frames, so that folding is exercised.
std::string pandaWithBranchesXml() {
  std::string xml = readText(fixturePath("panda_ft_hand.urdf"));
  const std::string branches =
      inertialLink("finger", R"(xyz="0.01 0.02 0.03" rpy="0.3 -0.2 0.5")", 0.2,
                   R"(ixx="4e-4" ixy="1e-5" ixz="-2e-5" iyy="3e-4" iyz="3e-5" izz="2e-4")") +
      joint("finger_joint", "revolute", "hand_base", "finger",
            R"(xyz="0.03 0.01 0.08" rpy="0 0.4 0.2")",
            "    <axis xyz=\"0 1 0\"/>\n"
            "    <limit lower=\"0\" upper=\"1\" velocity=\"1\" effort=\"1\"/>\n") +
      inertialLink("finger_tip", R"(xyz="0 0 0.02" rpy="1.0 0 -0.7")", 0.05,
                   R"(ixx="2e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="5e-6")") +
      joint("finger_tip_joint", "continuous", "finger", "finger_tip",
            R"(xyz="0 0 0.05" rpy="0.1 0 0")", "    <axis xyz=\"1 0 0\"/>\n") +
      inertialLink("elbow_camera", R"(xyz="0.02 -0.01 0.04" rpy="0 0.6 0")", 0.4,
                   R"(ixx="6e-4" ixy="0" ixz="0" iyy="4e-4" iyz="0" izz="3e-4")") +
      joint("elbow_camera_mount", "fixed", "panda_link4", "elbow_camera",
            R"(xyz="-0.05 0.08 0.06" rpy="0.5 0 1.0")") +
      "</robot>";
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
  const ArmModel model = panda();
  ArmData data = model.makeData();
  std::mt19937 rng(20240611);
  for (int trial = 0; trial < 100; ++trial) {
    const Vector7d q = randomQ(rng);
    for (int n = 1; n <= 8; ++n) {
      const std::string link = "panda_link" + std::to_string(n);
      const Isometry3d X_expected = dhPose(q, n);
      const Isometry3d X_OF = model.pose(data, q, model.frame(link));
      EXPECT_LT((X_OF.translation() - X_expected.translation()).norm(), 1e-9)
          << link << " trial " << trial;
      EXPECT_LT((X_OF.linear() - X_expected.linear()).cwiseAbs().maxCoeff(), 1e-9)
          << link << " trial " << trial;
    }
  }
}

TEST(ArmModelKinematics, BaseFrameIsIdentityAndFramesAreNamed) {
  const ArmModel model = pandaFtHand();
  ArmData data = model.makeData();
  EXPECT_EQ(model.frame("panda_link0"), FrameId{0});
  // panda_link0..8, ft_sensor_link, ft_sensor_frame, hand_base, hand_frame.
  EXPECT_EQ(model.chainLength(), 13);
  EXPECT_EQ(model.tipFrame(), model.frame("hand_frame"));
  EXPECT_EQ(model.linkName(model.frame("ft_sensor_frame")), "ft_sensor_frame");
  const Vector7d q = Vector7d::Constant(0.3);
  EXPECT_TRUE(model.pose(data, q, FrameId{0}).isApprox(Isometry3d::Identity(), 1e-15));
}

TEST(ArmModelKinematics, FixedFramesBeyondTheFlangeFollowTheUrdfOrigins) {
  const ArmModel model = pandaFtHand();
  ArmData data = model.makeData();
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
    const Isometry3d X_OH = model.pose(data, q, model.frame("hand_frame"));
    EXPECT_LT((X_OH.translation() - X_expected.translation()).norm(), 1e-9);
    EXPECT_LT(rotationDistance(X_OH.linear(), X_expected.linear()), 1e-9);
  }
}

TEST(ArmModelKinematics, JacobiansMatchFiniteDifferencesOfFk) {
  const ArmModel model = pandaFtHand();
  ArmData data = model.makeData();
  std::mt19937 rng(42);
  for (const char* link :
       {"panda_link3", "panda_link6", "panda_link8", "ft_sensor_frame", "hand_frame"}) {
    const FrameId frame = model.frame(link);
    for (int trial = 0; trial < 10; ++trial) {
      const Vector7d q = randomQ(rng);
      Jacobian O_J_F;
      Jacobian F_J_F;
      model.zeroJacobian(data, q, frame, O_J_F);
      model.bodyJacobian(data, q, frame, F_J_F);
      Jacobian O_J_F_fd;
      Jacobian F_J_F_fd;
      fdJacobians(model, data, q, frame, O_J_F_fd, F_J_F_fd);
      EXPECT_LT((O_J_F - O_J_F_fd).cwiseAbs().maxCoeff(), 1e-7) << link;
      EXPECT_LT((F_J_F - F_J_F_fd).cwiseAbs().maxCoeff(), 1e-7) << link;
    }
  }
  // Joints beyond the frame do not move it.
  Jacobian O_J_3;
  model.zeroJacobian(data, Vector7d::Constant(0.2), model.frame("panda_link3"), O_J_3);
  EXPECT_EQ(O_J_3.rightCols<4>().cwiseAbs().maxCoeff(), 0.0);
}

TEST(ArmModelKinematics, LimitsComeFromTheUrdf) {
  const ArmModel model = panda();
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
  ArmModel model(const ArmModelOptions& options = {}) const {
    return ArmModel::fromString(xml_, GetParam(), "panda_link0", tip_, options);
  }

  std::string xml_;
  std::string tip_;
  urdf::ModelInterfaceSharedPtr urdf_;
};

INSTANTIATE_TEST_SUITE_P(Models, ArmModelDynamics,
                         ::testing::Values("panda", "ft_hand", "branches_to_hand_frame",
                                           "branches_to_flange"));

TEST_P(ArmModelDynamics, MassMatrixIsSymmetricPositiveDefinite) {
  const ArmModel m = model();
  ArmData data = m.makeData();
  std::mt19937 rng(1);
  for (int trial = 0; trial < 50; ++trial) {
    Matrix7d M;
    m.mass(data, randomQ(rng), M);
    EXPECT_LT((M - M.transpose()).cwiseAbs().maxCoeff(), 1e-12);
    const Eigen::SelfAdjointEigenSolver<Matrix7d> eig(M);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  }
}

TEST_P(ArmModelDynamics, KineticEnergyMatchesTheSumOverLinks) {
  const ArmModel m = model();
  ArmData data = m.makeData();
  const std::vector<Body> bodies = bodiesOnChain(*urdf_, m);
  std::mt19937 rng(2);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector7d q = randomQ(rng);
    const Vector7d dq = randomDq(rng);
    Matrix7d M;
    m.mass(data, q, M);
    const double T_model = 0.5 * dq.dot(M * dq);
    const double T_links = kineticEnergy(m, data, bodies, q, dq);
    EXPECT_NEAR(T_model, T_links, 1e-7 * (1.0 + T_links)) << "trial " << trial;
  }
}

TEST_P(ArmModelDynamics, GravityIsTheGradientOfThePotential) {
  std::mt19937 rng(3);
  for (const Vector3d& g_O : {Vector3d(0, 0, -9.81), Vector3d(2.0, -3.0, -8.9)}) {
    const ArmModel m = model({g_O});
    ArmData data = m.makeData();
    const std::vector<Body> bodies = bodiesOnChain(*urdf_, m);
    EXPECT_EQ(m.gravity_O(), g_O);
    for (int trial = 0; trial < 20; ++trial) {
      const Vector7d q = randomQ(rng);
      Vector7d tau_g;
      m.gravity(data, q, tau_g);
      Vector7d dV;
      for (int k = 0; k < kArmDof; ++k) {
        Vector7d q_p = q;
        Vector7d q_m = q;
        q_p(k) += kFdStep;
        q_m(k) -= kFdStep;
        dV(k) = (potentialEnergy(m, data, bodies, q_p) - potentialEnergy(m, data, bodies, q_m)) /
                (2 * kFdStep);
      }
      EXPECT_LT((tau_g - dV).cwiseAbs().maxCoeff(), 1e-6) << "trial " << trial;
    }
  }
}

TEST_P(ArmModelDynamics, CoriolisMatchesChristoffelSymbolsOfTheMassMatrix) {
  const ArmModel m = model();
  ArmData data = m.makeData();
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
      m.mass(data, q_p, M_p);
      m.mass(data, q_m, M_m);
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
    m.coriolis(data, q, dq, c);
    EXPECT_LT((c - c_expected).cwiseAbs().maxCoeff(), 1e-6) << "trial " << trial;
  }
}

TEST_P(ArmModelDynamics, CoriolisAndGravityMatchKdlNewtonEuler) {
  const ArmModel m = model();
  ArmData data = m.makeData();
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
    m.coriolis(data, q, dq, c);
    m.gravity(data, q, tau_g);
    EXPECT_LT((c - (tau_moving.data - tau_rest.data)).cwiseAbs().maxCoeff(), 1e-10);
    EXPECT_LT((tau_g - tau_rest.data).cwiseAbs().maxCoeff(), 1e-10);
  }
}

// Largest entry of M_a - M_b, c_a - c_b and g_a - g_b of two models of one arm at (q, dq).
struct DynamicsGap {
  double M{0.0};  // [kg m^2]
  double c{0.0};  // [Nm]
  double g{0.0};  // [Nm]
};
DynamicsGap dynamicsGap(const ArmModel& a, ArmData& data_a, const ArmModel& b, ArmData& data_b,
                        const Vector7d& q, const Vector7d& dq) {
  Matrix7d M_a;
  Matrix7d M_b;
  Vector7d c_a;
  Vector7d c_b;
  Vector7d g_a;
  Vector7d g_b;
  a.mass(data_a, q, M_a);
  b.mass(data_b, q, M_b);
  a.coriolis(data_a, q, dq, c_a);
  b.coriolis(data_b, q, dq, c_b);
  a.gravity(data_a, q, g_a);
  b.gravity(data_b, q, g_b);
  return {(M_a - M_b).cwiseAbs().maxCoeff(), (c_a - c_b).cwiseAbs().maxCoeff(),
          (g_a - g_b).cwiseAbs().maxCoeff()};
}

TEST(ArmModelFolding, SubtreeBeyondTheTipIsFolded) {
  // The same arm, cut at the flange or at the hand frame: the hand's mass rides on link 7 in
  // both, so the dynamics agree.
  const ArmModel to_flange =
      ArmModel::fromFile(fixturePath("panda_ft_hand.urdf"), "panda_link0", "panda_link8");
  const ArmModel to_hand = pandaFtHand();
  ArmData flange_data = to_flange.makeData();
  ArmData hand_data = to_hand.makeData();
  std::mt19937 rng(6);
  for (int trial = 0; trial < 10; ++trial) {
    const Vector7d q = randomQ(rng);
    const DynamicsGap gap =
        dynamicsGap(to_flange, flange_data, to_hand, hand_data, q, randomDq(rng));
    EXPECT_LT(gap.M, 1e-12);
    EXPECT_LT(gap.g, 1e-12);
    EXPECT_LT(gap.c, 1e-12);
  }
}

TEST(ArmModelFolding, FixedJointsBeforeTheFirstMovingOneChangeOnlyTheBaseFrame) {
  // Base `world` instead of right_panda_link0: two fixed joints (world -> torso -> link0) lead
  // the chain. Joint-space dynamics do not depend on where O is; poses move by X_world_link0,
  // which avatar.urdf states as the torso mount (the world -> torso joint is identity).
  const std::string path = fixturePath("avatar.urdf");
  const ArmModel from_world = ArmModel::fromFile(path, "world", "right_hand_frame");
  const ArmModel from_link0 = ArmModel::fromFile(path, "right_panda_link0", "right_hand_frame");
  ArmData world_data = from_world.makeData();
  ArmData link0_data = from_link0.makeData();
  urdf::Pose mount;
  mount.position = urdf::Vector3(0.0, -0.13161354054, 1.2665);
  mount.rotation.setFromRPY(3.14159265359, 1.047197551197, 1.570796326795);
  const Isometry3d X_W_O = toIsometry(mount);
  EXPECT_LT((from_world.gravity_O() - Vector3d(0, 0, -9.81)).norm(), 1e-12);

  std::mt19937 rng(11);
  for (int trial = 0; trial < 10; ++trial) {
    const Vector7d q = randomQ(rng);
    const DynamicsGap gap =
        dynamicsGap(from_world, world_data, from_link0, link0_data, q, randomDq(rng));
    EXPECT_LT(gap.M, 1e-12);
    EXPECT_LT(gap.c, 1e-11);
    EXPECT_LT(gap.g, 1e-9);
    const Isometry3d X_W_H = from_world.pose(world_data, q, from_world.tipFrame());
    const Isometry3d X_expected = X_W_O * from_link0.pose(link0_data, q, from_link0.tipFrame());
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
  const ArmModel right =
      ArmModel::fromFile(fixturePath("avatar.urdf"), "right_panda_link0", "right_hand_frame");
  const ArmModel left =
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
  const ArmModel with_hand =
      ArmModel::fromString(xml, "avatar.urdf", "right_panda_link0", "right_hand_frame");
  ArmData with_data = with_hand.makeData();
  const std::string bare_xml =
      withoutInertial(withoutInertial(xml, "right_ft_sensor_link"), "right_hand_base");
  const ArmModel without_hand = ArmModel::fromString(bare_xml, "avatar_without_hand.urdf",
                                                     "right_panda_link0", "right_hand_frame");
  ArmData without_data = without_hand.makeData();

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
    with_hand.gravity(with_data, q, tau_with);
    without_hand.gravity(without_data, q, tau_without);
    // J_C: the flange Jacobian moved to the load's COM, v_C = v_F + w x (p_C - p_F).
    const Isometry3d X_OF = with_hand.pose(with_data, q, flange);
    Jacobian O_J_F;
    with_hand.zeroJacobian(with_data, q, flange, O_J_F);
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
  const ArmModel model = pandaFtHand();
  ArmData data = model.makeData();
  const FrameId tip = model.tipFrame();
  std::mt19937 rng(9);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector7d q_target = randomQ(rng);
    const Isometry3d X_OF_d = model.pose(data, q_target, tip);
    Vector7d q = q_target;
    for (int i = 0; i < kArmDof; ++i) {
      q(i) += std::uniform_real_distribution<double>(-0.3, 0.3)(rng);
    }
    for (int step = 0; step < 50; ++step) q += model.ikStep(data, q, X_OF_d, tip, 1e-2);
    const Isometry3d X_OF = model.pose(data, q, tip);
    EXPECT_LT((X_OF.translation() - X_OF_d.translation()).norm(), 1e-6) << "trial " << trial;
    EXPECT_LT(rotationDistance(X_OF.linear(), X_OF_d.linear()), 1e-6) << "trial " << trial;
  }
}

TEST(ArmModelIk, OneStepReducesTheError) {
  const ArmModel model = panda();
  ArmData data = model.makeData();
  const FrameId tip = model.tipFrame();
  std::mt19937 rng(10);
  const auto error = [&](const Vector7d& q, const Isometry3d& X_d) {
    const Isometry3d X = model.pose(data, q, tip);
    Vector6d e;
    e << X_d.translation() - X.translation(), logRotation(X_d.linear() * X.linear().transpose());
    return e.norm();
  };
  for (int trial = 0; trial < 20; ++trial) {
    const Vector7d q_target = randomQ(rng);
    const Isometry3d X_OF_d = model.pose(data, q_target, tip);
    const Vector7d q = q_target + 0.1 * randomDq(rng);
    const Vector7d dq = model.ikStep(data, q, X_OF_d, tip, 1e-2);
    EXPECT_LT(error(q + dq, X_OF_d), 0.5 * error(q, X_OF_d)) << "trial " << trial;
  }
  // At the target the step is zero.
  const Vector7d q0 = randomQ(rng);
  EXPECT_LT(model.ikStep(data, q0, model.pose(data, q0, tip), tip, 1e-2).norm(), 1e-12);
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
  const ArmModel model = panda();
  ArmData data = model.makeData();
  EXPECT_TRUE(Contains(errorOf([&] { (void)model.frame("hand_frame"); }),
                       "panda.urdf: link 'hand_frame' is not on the chain"));
  EXPECT_TRUE(Contains(errorOf([&] { (void)model.linkName(FrameId{9}); }),
                       "frame index 9 is not on the chain"));
  // On the real-time path a bad FrameId cannot throw: it poisons the output with NaN.
  const Vector7d q = Vector7d::Zero();
  EXPECT_TRUE(model.pose(data, q, FrameId{-1}).matrix().hasNaN());
  Jacobian J;
  model.zeroJacobian(data, q, FrameId{9}, J);
  EXPECT_TRUE(J.hasNaN());
  model.bodyJacobian(data, q, FrameId{9}, J);
  EXPECT_TRUE(J.hasNaN());
  EXPECT_TRUE(model.ikStep(data, q, Isometry3d::Identity(), FrameId{9}, 0.1).hasNaN());
}

TEST(ArmModelErrors, DataOfAnotherModelGivesNaN) {
  // Two models of the same chain: alike, but a data belongs to the model that made it (its
  // mass-matrix solver refers to that model's chain), so the other one refuses it.
  const ArmModel model = panda();
  const ArmModel other = panda();
  ArmData other_data = other.makeData();
  const Vector7d q = Vector7d::Constant(0.2);
  const FrameId tip = model.tipFrame();
  EXPECT_TRUE(model.pose(other_data, q, tip).matrix().hasNaN());
  Jacobian J;
  model.zeroJacobian(other_data, q, tip, J);
  EXPECT_TRUE(J.hasNaN());
  model.bodyJacobian(other_data, q, tip, J);
  EXPECT_TRUE(J.hasNaN());
  Matrix7d M;
  model.mass(other_data, q, M);
  EXPECT_TRUE(M.hasNaN());
  Vector7d tau;
  model.coriolis(other_data, q, q, tau);
  EXPECT_TRUE(tau.hasNaN());
  model.gravity(other_data, q, tau);
  EXPECT_TRUE(tau.hasNaN());
  model.inverseDynamics(other_data, q, q, q, tau);
  EXPECT_TRUE(tau.hasNaN());
  EXPECT_TRUE(model.ikStep(other_data, q, Isometry3d::Identity(), tip, 0.1).hasNaN());
  // The model that made it is unaffected by the refusal.
  other.gravity(other_data, q, tau);
  EXPECT_TRUE(tau.allFinite());
}

// ================================================================================================
// Model and data

TEST(ArmModel, DataStaysValidWhenItsModelMoves) {
  ArmModel a = panda();
  ArmData data = a.makeData();
  const Vector7d q = Vector7d::Constant(0.1);
  const Isometry3d X = a.pose(data, q, a.tipFrame());
  // The description lives behind a pointer, so the data made by `a` is `b`'s after the move.
  ArmModel b = std::move(a);
  EXPECT_TRUE(b.pose(data, q, b.tipFrame()).isApprox(X, 1e-15));
  ArmData moved = std::move(data);
  EXPECT_TRUE(b.pose(moved, Vector7d::Zero(), b.tipFrame()).matrix().allFinite());
  EXPECT_TRUE(b.pose(moved, q, b.tipFrame()).isApprox(X, 1e-15));
  ArmModel c = pandaFtHand();
  c = std::move(b);
  EXPECT_EQ(c.chainLength(), 9);
  EXPECT_TRUE(c.pose(moved, q, c.tipFrame()).isApprox(X, 1e-15));
}

TEST(ArmModel, EveryDataGivesTheSameNumbers) {
  // The caches are per data and invisible in the results: a fresh data, one that has seen
  // other configurations, and one asked in another order all give the same bits.
  const ArmModel model = pandaFtHand();
  ArmData fresh = model.makeData();
  ArmData used = model.makeData();
  const Vector7d q = (Vector7d() << 0.1, -0.4, 0.2, -2.0, 0.3, 1.6, 0.5).finished();
  const Vector7d dq = Vector7d::Constant(0.3);
  Vector7d warm;
  model.gravity(used, Vector7d::Constant(0.7), warm);
  model.coriolis(used, q, dq, warm);  // trig cached at q, kinematics still at 0.7
  Vector7d g_fresh;
  Vector7d g_used;
  model.gravity(fresh, q, g_fresh);
  model.gravity(used, q, g_used);
  EXPECT_EQ(g_fresh, g_used);
  Jacobian J_fresh;
  Jacobian J_used;
  model.zeroJacobian(fresh, q, model.tipFrame(), J_fresh);
  model.zeroJacobian(used, q, model.tipFrame(), J_used);
  EXPECT_EQ(J_fresh, J_used);
}

TEST(ArmModel, OneParseServesSeveralModels) {
  // Both arms of avatar.urdf from one parse: the same models as from the file itself.
  const std::string path = fixturePath("avatar.urdf");
  const urdf::ModelInterfaceSharedPtr urdf = parseUrdfFile(path);
  for (const std::string side : {"right_", "left_"}) {
    const ArmModel from_urdf =
        ArmModel::fromUrdf(*urdf, path, side + "panda_link0", side + "hand_frame");
    const ArmModel from_file = ArmModel::fromFile(path, side + "panda_link0", side + "hand_frame");
    ArmData a = from_urdf.makeData();
    ArmData b = from_file.makeData();
    const Vector7d q = Vector7d::Constant(0.3);
    const DynamicsGap gap = dynamicsGap(from_urdf, a, from_file, b, q, -q);
    EXPECT_EQ(gap.M, 0.0) << side;
    EXPECT_EQ(gap.c, 0.0) << side;
    EXPECT_EQ(gap.g, 0.0) << side;
    EXPECT_EQ(from_urdf.pose(a, q, from_urdf.tipFrame()).matrix(),
              from_file.pose(b, q, from_file.tipFrame()).matrix());
  }
}

TEST(ArmModel, GravityGivenAtConstructionReplacesOnlyGravity) {
  const std::string path = fixturePath("panda_ft_hand.urdf");
  const Vector3d g_O(0.5, -0.2, -9.7);
  const ArmModel urdf_gravity = ArmModel::fromFile(path, "panda_link0", "hand_frame");
  const ArmModel given = ArmModel::fromFile(path, "panda_link0", "hand_frame", {g_O});
  EXPECT_LT((urdf_gravity.gravity_O() - Vector3d(0, 0, -9.81)).norm(), 1e-15);
  EXPECT_EQ(given.gravity_O(), g_O);
  ArmData a = urdf_gravity.makeData();
  ArmData b = given.makeData();
  const Vector7d q = Vector7d::Constant(0.4);
  const Vector7d dq = Vector7d::Constant(-0.2);
  const DynamicsGap gap = dynamicsGap(urdf_gravity, a, given, b, q, dq);
  EXPECT_EQ(gap.M, 0.0);
  EXPECT_EQ(gap.c, 0.0);
  EXPECT_GT(gap.g, 0.1);
  // Inverse dynamics at rest is the gravity torque, with the model's own gravity.
  Vector7d tau;
  Vector7d tau_g;
  given.inverseDynamics(b, q, Vector7d::Zero(), Vector7d::Zero(), tau);
  given.gravity(b, q, tau_g);
  EXPECT_LT((tau - tau_g).cwiseAbs().maxCoeff(), 1e-10);
}

}  // namespace
}  // namespace hil::controllers
