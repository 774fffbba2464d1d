#include "controllers/arm_model.hpp"

#include <array>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>

#include "controllers/urdf_to_kdl.hpp"

namespace hil::controllers {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Standard gravity along the URDF root's -z [m/s^2].
constexpr double kStandardGravity = 9.81;

// KDL stores a rotation row-major in Rotation::data.
using RowMajorMatrix3d = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

Isometry3d toIsometry(const KDL::Frame& X) noexcept {
  Isometry3d out = Isometry3d::Identity();
  out.linear() = Eigen::Map<const RowMajorMatrix3d>(X.M.data);
  out.translation() = Eigen::Map<const Vector3d>(X.p.data);
  return out;
}

Vector7d toVector7(const std::vector<double>& v) {
  Vector7d out;
  for (int i = 0; i < kArmDof; ++i) out(i) = v[static_cast<std::size_t>(i)];
  return out;
}

Isometry3d nanPose() noexcept {
  Isometry3d X;
  X.matrix().setConstant(kNaN);
  return X;
}

}  // namespace

// Everything one arm's real-time calls need, allocated once. The KDL solvers keep a reference to
// `chain`, so an Impl never moves: it lives on the heap and ArmModel moves the pointer.
struct ArmModel::Impl {
  Impl(UrdfChain&& urdf_chain, std::string source)
      : source_name(std::move(source)),
        chain(urdf_chain.chain),
        dyn_chain(mergeFixedSegments(chain)),
        link_names(std::move(urdf_chain.link_names)),
        limits{toVector7(urdf_chain.q_min), toVector7(urdf_chain.q_max),
               toVector7(urdf_chain.dq_max), toVector7(urdf_chain.tau_max)},
        fk_solver(chain),
        jac_solver(chain),
        // Gravity zero: ChainDynParam's gravity cannot be changed after construction, and
        // setGravity_O must not allocate, so gravity() is computed below instead; Coriolis and
        // mass do not depend on it.
        dyn_param(dyn_chain, KDL::Vector::Zero()),
        q_kdl(chain.getNrOfJoints()),
        dq_kdl(chain.getNrOfJoints()),
        c_kdl(chain.getNrOfJoints()),
        J_kdl(chain.getNrOfJoints()),
        M_kdl(chain.getNrOfJoints()) {
    const KDL::Vector g_O_kdl = urdf_chain.X_RO.M.Inverse(KDL::Vector(0.0, 0.0, -kStandardGravity));
    g_O = Eigen::Map<const Vector3d>(g_O_kdl.data);

    // mergeFixedSegments leaves one segment per moving joint; gravity() relies on it.
    if (dyn_chain.getNrOfSegments() != static_cast<unsigned int>(kArmDof)) {
      throw ModelError(source_name + ": internal error: the merged chain has " +
                       std::to_string(dyn_chain.getNrOfSegments()) + " segments");
    }
    for (int j = 0; j < kArmDof; ++j) {
      prismatic[static_cast<std::size_t>(j)] =
          dyn_chain.getSegment(static_cast<unsigned int>(j)).getJoint().getType() ==
          KDL::Joint::TransAxis;
    }
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  Impl(Impl&&) = delete;
  Impl& operator=(Impl&&) = delete;
  ~Impl() = default;

  [[nodiscard]] bool valid(FrameId frame) const noexcept {
    return frame.index >= 0 && static_cast<std::size_t>(frame.index) < link_names.size();
  }
  // The KDL workspaces have kArmDof rows since construction, so these assignments copy and never
  // reallocate.
  void load(const Vector7d& q) noexcept { q_kdl.data = q; }

  std::string source_name;
  // The solvers below hold references to these two, so they come first.
  KDL::Chain chain;      // every link: poses and Jacobians of any frame
  KDL::Chain dyn_chain;  // one segment per moving joint, fixed ones folded in: M, C, g
  std::vector<std::string> link_names;
  JointLimits limits;
  Vector3d g_O{0.0, 0.0, -kStandardGravity};

  KDL::ChainFkSolverPos_recursive fk_solver;
  KDL::ChainJntToJacSolver jac_solver;
  KDL::ChainDynParam dyn_param;

  KDL::JntArray q_kdl;
  KDL::JntArray dq_kdl;
  KDL::JntArray c_kdl;
  KDL::Jacobian J_kdl;
  KDL::JntSpaceInertiaMatrix M_kdl;
  KDL::Frame X_kdl;

  // gravity(): dyn_chain's segment j carries joint j.
  std::array<bool, kArmDof> prismatic{};
  std::array<double, kArmDof> mass_j{};        // segment j's mass [kg]
  std::array<KDL::Vector, kArmDof> mc_O{};     // its mass times COM position in O [kg m]
  std::array<KDL::Vector, kArmDof> axis_O{};   // joint j's unit axis in O
  std::array<KDL::Vector, kArmDof> point_O{};  // a point on joint j's axis, in O [m]
};

ArmModel::ArmModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
// A moved-from ArmModel holds no Impl: it may only be destroyed or assigned to.
ArmModel::ArmModel(ArmModel&&) noexcept = default;
ArmModel& ArmModel::operator=(ArmModel&&) noexcept = default;
ArmModel::~ArmModel() = default;

ArmModel ArmModel::fromFile(const std::string& urdf_path, const std::string& base_link,
                            const std::string& tip_link) {
  return fromString(readUrdfFile(urdf_path), urdf_path, base_link, tip_link);
}

ArmModel ArmModel::fromString(std::string_view urdf_xml, std::string_view source_name,
                              const std::string& base_link, const std::string& tip_link) {
  const urdf::ModelInterfaceSharedPtr model = parseUrdf(urdf_xml, source_name);
  UrdfChain urdf_chain = urdfToKdlChain(*model, source_name, base_link, tip_link);
  const unsigned int dof = urdf_chain.chain.getNrOfJoints();
  if (dof != static_cast<unsigned int>(kArmDof)) {
    throw ModelError(std::string(source_name) + ": chain '" + base_link + "' -> '" + tip_link +
                     "' has " + std::to_string(dof) + " moving joints; an arm model needs " +
                     std::to_string(kArmDof));
  }
  return ArmModel(std::make_unique<Impl>(std::move(urdf_chain), std::string(source_name)));
}

// --- description ------------------------------------------------------------------------------

// Not real-time: look frames up at configuration and keep the FrameId.
FrameId ArmModel::frame(std::string_view link_name) const {
  for (std::size_t i = 0; i < impl_->link_names.size(); ++i) {
    if (impl_->link_names[i] == link_name) return FrameId{static_cast<int>(i)};
  }
  throw ModelError(impl_->source_name + ": link '" + std::string(link_name) +
                   "' is not on the chain '" + impl_->link_names.front() + "' -> '" +
                   impl_->link_names.back() + "'");
}

// Real-time, as are chainLength(), limits() and gravity_O(): plain reads.
FrameId ArmModel::tipFrame() const noexcept {
  return FrameId{static_cast<int>(impl_->link_names.size()) - 1};
}

int ArmModel::chainLength() const noexcept { return static_cast<int>(impl_->link_names.size()); }

// Not real-time (it throws, and builds the message, on a bad FrameId).
const std::string& ArmModel::linkName(FrameId frame) const {
  if (!impl_->valid(frame)) {
    throw ModelError(impl_->source_name + ": frame index " + std::to_string(frame.index) +
                     " is not on the chain (0.." + std::to_string(chainLength() - 1) + ")");
  }
  return impl_->link_names[static_cast<std::size_t>(frame.index)];
}

const JointLimits& ArmModel::limits() const noexcept { return impl_->limits; }

const Vector3d& ArmModel::gravity_O() const noexcept { return impl_->g_O; }

// Real-time (plain store).
void ArmModel::setGravity_O(const Vector3d& g_O) noexcept { impl_->g_O = g_O; }

// --- real-time --------------------------------------------------------------------------------
// A FrameId that is not on this chain cannot throw here; the outputs are NaN instead, so that the
// caller's finiteness check stops the arm rather than a plausible wrong number moving it. (KDL's
// own solvers would read a negative segment number as "the whole chain", hence the check first.)

// Real-time. KDL's FK with segmentNr = frame.index walks exactly the segments up to that link.
Isometry3d ArmModel::pose(const Vector7d& q, FrameId frame) noexcept {
  Impl& m = *impl_;
  if (!m.valid(frame)) return nanPose();
  m.load(q);
  if (m.fk_solver.JntToCart(m.q_kdl, m.X_kdl, frame.index) < 0) return nanPose();
  return toIsometry(m.X_kdl);
}

// Real-time. KDL's Jacobian has its reference point at the end frame's origin and is expressed in
// the base, which is libfranka's zero Jacobian; columns of joints beyond `frame` are zero.
void ArmModel::zeroJacobian(const Vector7d& q, FrameId frame, Jacobian& O_J_F) noexcept {
  Impl& m = *impl_;
  m.load(q);
  if (!m.valid(frame) || m.jac_solver.JntToJac(m.q_kdl, m.J_kdl, frame.index) < 0) {
    O_J_F.setConstant(kNaN);
    return;
  }
  O_J_F = m.J_kdl.data;
}

// Real-time. F_J_F = blockdiag(R_OF^T, R_OF^T) O_J_F: same reference point, axes of F.
void ArmModel::bodyJacobian(const Vector7d& q, FrameId frame, Jacobian& F_J_F) noexcept {
  Jacobian O_J_F;
  zeroJacobian(q, frame, O_J_F);
  const Isometry3d X_OF = pose(q, frame);
  const Eigen::Matrix3d R_FO = X_OF.linear().transpose();
  F_J_F.topRows<3>() = R_FO * O_J_F.topRows<3>();
  F_J_F.bottomRows<3>() = R_FO * O_J_F.bottomRows<3>();
}

// Real-time. Composite-rigid-body M(q) from KDL, folded branch inertia included.
void ArmModel::mass(const Vector7d& q, Matrix7d& M) noexcept {
  Impl& m = *impl_;
  m.load(q);
  if (m.dyn_param.JntToMass(m.q_kdl, m.M_kdl) < 0) {
    M.setConstant(kNaN);
    return;
  }
  M = m.M_kdl.data;
}

// Real-time. KDL runs RNE with zero gravity and zero acceleration, which leaves C(q, dq) dq.
void ArmModel::coriolis(const Vector7d& q, const Vector7d& dq, Vector7d& c) noexcept {
  Impl& m = *impl_;
  m.load(q);
  m.dq_kdl.data = dq;
  if (m.dyn_param.JntToCoriolis(m.q_kdl, m.dq_kdl, m.c_kdl) < 0) {
    c.setConstant(kNaN);
    return;
  }
  c = m.c_kdl.data;
}

// Real-time. tau_g = dV/dq with V = -sum_i m_i g_O^T p_Ci(q): one pass out to get each segment's
// mass moment m_i p_Ci and each joint axis in O, one pass back accumulating the subtree beyond
// each joint. Our own rather than KDL's RNE because KDL fixes gravity when a solver is built, and
// building a new one in setGravity_O would allocate.
void ArmModel::gravity(const Vector7d& q, Vector7d& tau_g) noexcept {
  Impl& m = *impl_;
  const KDL::Vector g(m.g_O.x(), m.g_O.y(), m.g_O.z());

  KDL::Frame X_OS = KDL::Frame::Identity();  // tip frame of the segment before j, in O
  for (std::size_t j = 0; j < static_cast<std::size_t>(kArmDof); ++j) {
    const KDL::Segment& segment = m.dyn_chain.getSegment(static_cast<unsigned int>(j));
    const KDL::Joint& joint = segment.getJoint();
    // The joint's axis and origin are stated in its parent's frame, the previous tip.
    m.axis_O[j] = X_OS.M * joint.JointAxis();
    m.point_O[j] = X_OS * joint.JointOrigin();
    X_OS = X_OS * segment.pose(q(static_cast<Eigen::Index>(j)));
    const KDL::RigidBodyInertia& I = segment.getInertia();
    m.mass_j[j] = I.getMass();
    m.mc_O[j] = I.getMass() * (X_OS * I.getCOG());
  }

  double mass_sub = 0.0;                     // mass beyond joint j [kg]
  KDL::Vector mc_sub = KDL::Vector::Zero();  // its mass moment in O [kg m]
  for (std::size_t j = kArmDof; j-- > 0;) {
    mass_sub += m.mass_j[j];
    mc_sub += m.mc_O[j];
    const double tau_j =
        m.prismatic[j]
            // Gravity's force along the axis, which the motor must cancel.
            ? -KDL::dot(m.axis_O[j], mass_sub * g)
            // Gravity's moment about the axis: sum_i (p_Ci - p) x m_i g = (mc_sub - M_sub p) x g.
            : -KDL::dot(m.axis_O[j], (mc_sub - mass_sub * m.point_O[j]) * g);
    tau_g(static_cast<Eigen::Index>(j)) = tau_j;
  }
}

// Real-time. Damped least squares on the zero Jacobian; all sizes fixed, so the LDLT of the 6x6
// lives on the stack.
Vector7d ArmModel::ikStep(const Vector7d& q, const Isometry3d& X_OF_d, FrameId frame,
                          double lambda) noexcept {
  if (!impl_->valid(frame)) return Vector7d::Constant(kNaN);
  const Isometry3d X_OF = pose(q, frame);
  Jacobian O_J_F;
  zeroJacobian(q, frame, O_J_F);

  Vector6d e;  // [m; rad], in O
  e.head<3>() = X_OF_d.translation() - X_OF.translation();
  const Eigen::Matrix3d R_err = X_OF_d.linear() * X_OF.linear().transpose();
  const Eigen::AngleAxisd log_R_err(R_err);  // angle in [0, pi]
  e.tail<3>() = log_R_err.angle() * log_R_err.axis();

  Matrix6d A = O_J_F * O_J_F.transpose();
  A.diagonal().array() += lambda * lambda;
  const Eigen::LDLT<Matrix6d> ldlt(A);
  return O_J_F.transpose() * ldlt.solve(e);
}

}  // namespace hil::controllers
