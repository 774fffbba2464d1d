#include "controllers/arm_model.hpp"

#include "controllers/pose_math.hpp"

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>
#include <kdl/rigidbodyinertia.hpp>

#include "controllers/urdf_to_kdl.hpp"

namespace hil::controllers {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Standard gravity along the URDF root's -z [m/s^2].
constexpr double kStandardGravity = 9.81;

// KDL stores a rotation row-major in Rotation::data.
using RowMajorMatrix3d = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

// 3x3 products written out: at -O2 Eigen leaves some of its small fixed-size products as calls
// into generic kernels, and the loops below do little else.
inline Vector3d mul(const Eigen::Matrix3d& R, const Vector3d& x) noexcept {
  return {R(0, 0) * x.x() + R(0, 1) * x.y() + R(0, 2) * x.z(),
          R(1, 0) * x.x() + R(1, 1) * x.y() + R(1, 2) * x.z(),
          R(2, 0) * x.x() + R(2, 1) * x.y() + R(2, 2) * x.z()};
}
inline Vector3d mulT(const Eigen::Matrix3d& R, const Vector3d& x) noexcept {  // R^T x
  return {R(0, 0) * x.x() + R(1, 0) * x.y() + R(2, 0) * x.z(),
          R(0, 1) * x.x() + R(1, 1) * x.y() + R(2, 1) * x.z(),
          R(0, 2) * x.x() + R(1, 2) * x.y() + R(2, 2) * x.z()};
}
inline void mul(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B, Eigen::Matrix3d& C) noexcept {
  for (int c = 0; c < 3; ++c) C.col(c) = mul(A, Vector3d(B.col(c)));
}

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

// A rigid transform as R, p (frame in its parent); KDL::Frame and Isometry3d carry more than the
// loops below need.
struct Pose {
  Eigen::Matrix3d R{Eigen::Matrix3d::Identity()};
  Vector3d p{Vector3d::Zero()};
  [[nodiscard]] Pose operator*(const Pose& b) const noexcept {
    Pose c;
    c.R.noalias() = R * b.R;
    c.p = p + R * b.p;
    return c;
  }
};

Pose toPose(const KDL::Frame& X) {
  Pose out;
  out.R = Eigen::Map<const RowMajorMatrix3d>(X.M.data);
  out.p = Eigen::Map<const Vector3d>(X.p.data);
  return out;
}

// A rotation taking z to the unit vector a.
Eigen::Matrix3d frameAlong(const Vector3d& a) {
  const Vector3d helper = std::abs(a.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
  const Vector3d x = (helper - helper.dot(a) * a).normalized();
  Eigen::Matrix3d Q;
  Q.col(0) = x;
  Q.col(1) = a.cross(x);
  Q.col(2) = a;
  return Q;
}

// A chain in joint-frame form. Each moving joint gets a frame J on its axis with z along it
// (revolute: z is the axis through the frame's origin; prismatic: the direction of travel), and
// its body frame B is J turned (or slid) by q about (along) z:
//   B_j = B_{j-1} K_{j-1} Rz(q_j)   (prismatic: Tz(q_j)),
// with K constant: everything between two joints (the parent's child-link offset, fixed
// segments, the next joint's origin) folded into one transform. A link frame on the chain is
// B of the last joint before it times a constant offset E. This is KDL's Segment::pose(q) =
// Joint::pose(q) * f_tip for each segment, regrouped: per joint a product with K and the two
// columns Rz changes, where KDL composes every segment, fixed ones too, with a full rotation.
struct JointChain {
  enum class Type : std::uint8_t { kRevolute, kPrismatic };
  std::array<Type, kArmDof> type{};
  std::array<Pose, kArmDof> K;  // B_{j-1} -> J_j (B_0 = the base O)
  std::array<Pose, kArmDof> C;  // B_j -> the child link frame of joint j's segment

  /// Builds it from a KDL chain with exactly kArmDof moving segments. `frame_body` and
  /// `frame_offset` (one per frame: base, then after each segment) get, for each frame, the
  /// body it rides on (0 the base, j after joint j) and its offset E in that body's frame.
  void build(const KDL::Chain& chain, std::vector<int>* frame_body,
             std::vector<Pose>* frame_offset) {
    Pose E;  // current chain frame in the current body frame
    int body = 0;
    if (frame_body) frame_body->push_back(0);
    if (frame_offset) frame_offset->push_back(E);
    for (unsigned int s = 0; s < chain.getNrOfSegments(); ++s) {
      const KDL::Segment& seg = chain.getSegment(s);
      const KDL::Joint& joint = seg.getJoint();
      const Pose X0 = toPose(seg.pose(0.0));
      if (joint.getType() == KDL::Joint::Fixed) {
        E = E * X0;
      } else {
        const auto j = static_cast<std::size_t>(body);
        const KDL::Vector a_kdl = joint.JointAxis();
        const KDL::Vector o_kdl = joint.JointOrigin();
        const Vector3d a = Vector3d(a_kdl.x(), a_kdl.y(), a_kdl.z()).normalized();
        Pose J;
        J.R = frameAlong(a);
        J.p = Vector3d(o_kdl.x(), o_kdl.y(), o_kdl.z());
        K[j] = E * J;
        // X(q) = J Rz(q) C: rotating about the axis through o (or sliding along it) moves the
        // child frame X0 = J C as Rz(q) (Tz(q)) between J and C.
        C[j].R.noalias() = J.R.transpose() * X0.R;
        C[j].p = J.R.transpose() * (X0.p - J.p);
        const bool prismatic =
            joint.getType() == KDL::Joint::TransAxis || joint.getType() == KDL::Joint::TransX ||
            joint.getType() == KDL::Joint::TransY || joint.getType() == KDL::Joint::TransZ;
        type[j] = prismatic ? Type::kPrismatic : Type::kRevolute;
        E = C[j];
        ++body;
      }
      if (frame_body) frame_body->push_back(body);
      if (frame_offset) frame_offset->push_back(E);
    }
  }

  /// X_{j-1,j}: body j in body j-1, from cos q, sin q (revolute) or q (prismatic).
  void step(std::size_t j, double q, double cq, double sq, Eigen::Matrix3d& R,
            Vector3d& p) const noexcept {
    const Pose& k = K[j];
    if (type[j] == Type::kRevolute) {
      R.col(0) = cq * k.R.col(0) + sq * k.R.col(1);
      R.col(1) = cq * k.R.col(1) - sq * k.R.col(0);
      R.col(2) = k.R.col(2);
      p = k.p;
    } else {
      R = k.R;
      p = k.p + q * k.R.col(2);
    }
  }
};

// Inertia of one body in its body frame B, as KDL's RigidBodyInertia keeps it: mass, h = m c,
// rotational inertia about B's origin.
struct BodyInertia {
  double m{0.0};
  Vector3d c{Vector3d::Zero()};
  Vector3d h{Vector3d::Zero()};
  Eigen::Matrix3d I{Eigen::Matrix3d::Zero()};
};

}  // namespace

namespace detail {

// One user's workspace: the per-q caches and the KDL solver behind mass(), allocated once by
// makeData(). Nothing in it is shared, so two users of one model never write the same memory.
struct ArmDataImpl {
  // The data keeps its own copy of the model's merged chain for KDL's solver: a KDL::Joint
  // caches its last pose in mutable members (joint_pose, q_previous), so a solver on the
  // model's chain would write shared memory from every thread that asks for mass().
  ArmDataImpl(const ArmModelImpl& owner_model, const KDL::Chain& model_dyn_chain)
      : owner(&owner_model),
        dyn_chain(model_dyn_chain),
        // Gravity zero: mass does not depend on it.
        dyn_param(dyn_chain, KDL::Vector::Zero()),
        q_kdl(dyn_chain.getNrOfJoints()),
        M_kdl(dyn_chain.getNrOfJoints()) {}
  ArmDataImpl(const ArmDataImpl&) = delete;  // dyn_param refers to dyn_chain
  ArmDataImpl& operator=(const ArmDataImpl&) = delete;

  const ArmModelImpl* owner;  // the model that made it: a data from another model gives NaN

  KDL::Chain dyn_chain;          // this data's copy; declared before the solver that refers to it
  KDL::ChainDynParam dyn_param;  // mass() only
  KDL::JntArray q_kdl;
  KDL::JntSpaceInertiaMatrix M_kdl;

  // trig(): cos q and sin q of every joint at trig_q.
  bool trig_valid{false};
  Vector7d trig_q{Vector7d::Zero()};
  Vector7d cos_q{Vector7d::Ones()}, sin_q{Vector7d::Zero()};

  // kinematics(): body frames in O at fk_q, B[0] = O.
  bool fk_valid{false};
  Vector7d fk_q{Vector7d::Zero()};
  std::array<Pose, kArmDof + 1> B;
};

// The description of one arm, immutable once built; every algorithm is const and writes only
// to the ArmDataImpl it is given (each data solves on its own copy of `dyn_chain`). A data points
// at its model, so an ArmModelImpl never moves: it lives on the heap and ArmModel moves the
// pointer.
struct ArmModelImpl {
  ArmModelImpl(UrdfChain&& urdf_chain, std::string source, const ArmModelOptions& options)
      : source_name(std::move(source)),
        chain(urdf_chain.chain),
        dyn_chain(mergeFixedSegments(chain)),
        link_names(std::move(urdf_chain.link_names)),
        limits{toVector7(urdf_chain.q_min), toVector7(urdf_chain.q_max),
               toVector7(urdf_chain.dq_max), toVector7(urdf_chain.tau_max)} {
    if (options.gravity_O) {
      g_O = *options.gravity_O;
    } else {
      const KDL::Vector g_O_kdl =
          urdf_chain.X_RO.M.Inverse(KDL::Vector(0.0, 0.0, -kStandardGravity));
      g_O = Eigen::Map<const Vector3d>(g_O_kdl.data);
    }

    // mergeFixedSegments leaves one segment per moving joint; the dynamics rely on it.
    if (dyn_chain.getNrOfSegments() != static_cast<unsigned int>(kArmDof)) {
      throw ModelError(source_name + ": internal error: the merged chain has " +
                       std::to_string(dyn_chain.getNrOfSegments()) + " segments");
    }
    kin.build(chain, &frame_body, &frame_offset);
    for (const Pose& E : frame_offset) {
      frame_plain.push_back(E.R.isIdentity(0.0) && E.p.isZero(0.0));
    }
    dyn.build(dyn_chain, nullptr, nullptr);
    // Merging fixed segments changes only the tips of the merged segments, not where the joints
    // are: then both chains have the same body frames and gravity() can use the kinematics.
    shared_bodies = true;
    for (std::size_t j = 0; j < static_cast<std::size_t>(kArmDof); ++j) {
      shared_bodies = shared_bodies && dyn.type[j] == kin.type[j] && dyn.K[j].R == kin.K[j].R &&
                      dyn.K[j].p == kin.K[j].p;
    }
    for (unsigned int s = 0; s < dyn_chain.getNrOfSegments(); ++s) {
      const KDL::Segment& seg = dyn_chain.getSegment(s);
      if (seg.getJoint().getType() == KDL::Joint::Fixed || seg.getJoint().getInertia() != 0.0) {
        throw ModelError(source_name + ": internal error: unexpected segment in the merged chain");
      }
      // The segment's inertia is stated in its tip frame, the child link frame C in B.
      const Pose& Cj = dyn.C[s];
      KDL::Frame C_kdl;
      Eigen::Map<RowMajorMatrix3d>(C_kdl.M.data) = Cj.R;
      Eigen::Map<Vector3d>(C_kdl.p.data) = Cj.p;
      const KDL::RigidBodyInertia I_B = C_kdl * seg.getInertia();
      BodyInertia& b = inertia[s];
      b.m = I_B.getMass();
      const KDL::Vector cog = I_B.getCOG();
      b.c = Vector3d(cog.x(), cog.y(), cog.z());
      b.h = b.m * b.c;
      b.I = Eigen::Map<const Eigen::Matrix3d>(I_B.getRotationalInertia().data);
    }
    selfCheck();
  }
  ArmModelImpl(const ArmModelImpl&) = delete;
  ArmModelImpl& operator=(const ArmModelImpl&) = delete;
  ArmModelImpl(ArmModelImpl&&) = delete;
  ArmModelImpl& operator=(ArmModelImpl&&) = delete;
  ~ArmModelImpl() = default;

  [[nodiscard]] std::unique_ptr<ArmDataImpl> makeData() const {
    return std::make_unique<ArmDataImpl>(*this, dyn_chain);
  }

  [[nodiscard]] bool owns(const ArmDataImpl* d) const noexcept {
    return d != nullptr && d->owner == this;
  }
  [[nodiscard]] bool valid(FrameId frame) const noexcept {
    return frame.index >= 0 && static_cast<std::size_t>(frame.index) < link_names.size();
  }

  /// cos q and sin q of every joint, kept in `d` until q changes: kinematics, gravity and
  /// Newton-Euler at one q (a device's model terms, a controller's) share them.
  static void trig(ArmDataImpl& d, const Vector7d& q) noexcept {
    if (d.trig_valid && d.trig_q == q) return;
    for (int j = 0; j < kArmDof; ++j) ::sincos(q(j), &d.sin_q(j), &d.cos_q(j));  // glibc
    d.trig_q = q;
    d.trig_valid = true;
  }

  /// Every body frame in O at q, kept in `d` until q changes: a controller asking for a pose, a
  /// Jacobian and another pose at one q pays for one pass.
  void kinematics(ArmDataImpl& d, const Vector7d& q) const noexcept {
    if (d.fk_valid && d.fk_q == q) return;
    trig(d, q);
    Eigen::Matrix3d R;
    Vector3d p;
    std::array<Pose, kArmDof + 1>& B = d.B;
    for (std::size_t j = 0; j < static_cast<std::size_t>(kArmDof); ++j) {
      const auto ji = static_cast<Eigen::Index>(j);
      kin.step(j, q(ji), d.cos_q(ji), d.sin_q(ji), R, p);
      B[j + 1].p = B[j].p + mul(B[j].R, p);
      mul(B[j].R, R, B[j + 1].R);
    }
    d.fk_q = q;
    // A NaN in q fails the comparison above, so such a q is simply evaluated again next time.
    d.fk_valid = true;
  }

  /// Frame k in O (after kinematics()).
  void framePose(const ArmDataImpl& d, std::size_t k, Eigen::Matrix3d& R,
                 Vector3d& p) const noexcept {
    const Pose& b = d.B[static_cast<std::size_t>(frame_body[k])];
    if (frame_plain[k]) {
      R = b.R;
      p = b.p;
      return;
    }
    const Pose& E = frame_offset[k];
    mul(b.R, E.R, R);
    p = b.p + mul(b.R, E.p);
  }

  /// Zero Jacobian at frame k with frame k's origin p_k (after kinematics()).
  void zeroJacobian(const ArmDataImpl& d, std::size_t k, const Vector3d& p_k,
                    Jacobian& J) const noexcept {
    const int moved_by = frame_body[k];  // joints 1..moved_by move frame k
    for (int j = 0; j < kArmDof; ++j) {
      const auto ju = static_cast<std::size_t>(j);
      if (j >= moved_by) {
        J.col(j).setZero();
        continue;
      }
      const Pose& b = d.B[ju + 1];  // joint j's frame, turned: z and origin as the joint's
      if (kin.type[ju] == JointChain::Type::kPrismatic) {
        J.col(j).head<3>() = b.R.col(2);
        J.col(j).tail<3>().setZero();
      } else {
        J.col(j).head<3>() = b.R.col(2).cross(p_k - b.p);
        J.col(j).tail<3>() = b.R.col(2);
      }
    }
  }

  /// Frame `frame` at q: its pose R, p in O and its zero Jacobian, from one kinematics pass.
  /// False (nothing written) for a frame not on the chain or a data of another model.
  bool frameWithJacobian(ArmDataImpl* d, const Vector7d& q, FrameId frame, Eigen::Matrix3d& R,
                         Vector3d& p, Jacobian& O_J_F) const noexcept {
    if (!owns(d) || !valid(frame)) return false;
    kinematics(*d, q);
    const auto k = static_cast<std::size_t>(frame.index);
    framePose(*d, k, R, p);
    zeroJacobian(*d, k, p, O_J_F);
    return true;
  }

  /// Recursive Newton-Euler on the merged chain in its body frames (KDL's ChainIdSolver_RNE
  /// algorithm: same spatial algebra, other frames, so the same torques): M(q) ddq + C(q, dq) dq
  /// + the torque holding the arm against `gravity` (zero: no gravity term). `ddq` null: zero.
  void rne(ArmDataImpl& d, const Vector7d& q, const Vector7d& dq, const Vector7d* ddq,
           const Vector3d& gravity, Vector7d& tau) const noexcept {
    trig(d, q);
    std::array<Eigen::Matrix3d, kArmDof> R;
    std::array<Vector3d, kArmDof> p, f, n;
    Vector3d v_lin = Vector3d::Zero(), v_ang = Vector3d::Zero();
    Vector3d a_lin = -gravity, a_ang = Vector3d::Zero();  // KDL's ag = -gravity
    for (std::size_t i = 0; i < static_cast<std::size_t>(kArmDof); ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      dyn.step(i, q(ii), d.cos_q(ii), d.sin_q(ii), R[i], p[i]);
      // Into this body's frame (KDL Frame::Inverse(Twist): rot' = R^T rot,
      // vel' = R^T (vel - p x rot)).
      Vector3d w = mulT(R[i], v_ang);
      Vector3d v = mulT(R[i], v_lin - p[i].cross(v_ang));
      Vector3d aw = mulT(R[i], a_ang);
      Vector3d al = mulT(R[i], a_lin - p[i].cross(a_ang));
      const double qd = dq(ii);
      const double qdd = ddq != nullptr ? (*ddq)(ii) : 0.0;
      // S = z (angular) or z (linear); vj = S qd; a = X^-1 a_parent + S qdd + v x vj.
      if (dyn.type[i] == JointChain::Type::kRevolute) {
        w.z() += qd;
        // v x vj with vj = [0; qd z]: angular w x qd z, linear v x qd z.
        aw += Vector3d(w.y() * qd, -w.x() * qd, qdd);
        al += Vector3d(v.y() * qd, -v.x() * qd, 0.0);
      } else {
        v.z() += qd;
        // vj = [qd z; 0]: angular 0, linear w x qd z.
        al += Vector3d(w.y() * qd, -w.x() * qd, qdd);
      }
      v_ang = w;
      v_lin = v;
      a_ang = aw;
      a_lin = al;
      // f = I a + v x* (I v), with I t = [m t_lin - h x t_ang; I t_ang + h x t_lin].
      const BodyInertia& b = inertia[i];
      const Vector3d Ia_f = b.m * a_lin - b.h.cross(a_ang);
      const Vector3d Ia_n = mul(b.I, a_ang) + b.h.cross(a_lin);
      const Vector3d Iv_f = b.m * v_lin - b.h.cross(v_ang);
      const Vector3d Iv_n = mul(b.I, v_ang) + b.h.cross(v_lin);
      f[i] = Ia_f + v_ang.cross(Iv_f);
      n[i] = Ia_n + (v_ang.cross(Iv_n) + v_lin.cross(Iv_f));
    }
    for (std::size_t i = static_cast<std::size_t>(kArmDof); i-- > 0;) {
      tau(static_cast<Eigen::Index>(i)) =
          dyn.type[i] == JointChain::Type::kRevolute ? n[i].z() : f[i].z();
      if (i > 0) {
        // Onto the parent (KDL Frame * Wrench): force' = R f, moment' = R n + p x force'.
        const Vector3d F = mul(R[i], f[i]);
        f[i - 1] += F;
        n[i - 1] += mul(R[i], n[i]) + p[i].cross(F);
      }
    }
  }

  /// Construction only: poses and Newton-Euler must agree with KDL's (in a scratch data).
  void selfCheck() const {
    KDL::ChainFkSolverPos_recursive fk(chain);
    KDL::ChainDynParam coriolis_kdl(dyn_chain, KDL::Vector::Zero());
    KDL::JntArray q(chain.getNrOfJoints()), dq(chain.getNrOfJoints()), c(chain.getNrOfJoints());
    const std::unique_ptr<ArmDataImpl> scratch = makeData();
    ArmDataImpl& d = *scratch;
    for (int trial = 0; trial < 3; ++trial) {
      Vector7d qe, dqe;
      for (int j = 0; j < kArmDof; ++j) {
        qe(j) = 0.3 * (trial + 1) * (j % 2 == 0 ? 1.0 : -1.0) + 0.1 * j;
        dqe(j) = 0.5 - 0.2 * j + 0.1 * trial;
      }
      q.data = qe;
      dq.data = dqe;
      kinematics(d, qe);
      for (std::size_t k = 0; k < link_names.size(); ++k) {
        KDL::Frame X;
        (void)fk.JntToCart(q, X, static_cast<int>(k));
        const Isometry3d Xe = toIsometry(X);
        Eigen::Matrix3d R;
        Vector3d p;
        framePose(d, k, R, p);
        if ((Xe.linear() - R).cwiseAbs().maxCoeff() > 1e-9 ||
            (Xe.translation() - p).cwiseAbs().maxCoeff() > 1e-9) {
          throw ModelError(source_name +
                           ": internal error: forward kinematics disagree with KDL at '" +
                           link_names[k] + "'");
        }
      }
      Vector7d c_ours;
      rne(d, qe, dqe, nullptr, Vector3d::Zero(), c_ours);
      (void)coriolis_kdl.JntToCoriolis(q, dq, c);
      if ((c_ours - c.data).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + c.data.cwiseAbs().maxCoeff())) {
        throw ModelError(source_name + ": internal error: Newton-Euler disagrees with KDL");
      }
    }
  }

  std::string source_name;
  KDL::Chain chain;      // every link: poses and Jacobians of any frame
  KDL::Chain dyn_chain;  // one segment per moving joint, fixed ones folded in: M, C, g
  std::vector<std::string> link_names;
  JointLimits limits;
  Vector3d g_O{0.0, 0.0, -kStandardGravity};

  JointChain kin;                            // of `chain`
  std::vector<int> frame_body;               // per frame: the body it rides on
  std::vector<Pose> frame_offset;            // per frame: its offset in that body's frame
  std::vector<bool> frame_plain;             // per frame: offset is the identity
  JointChain dyn;                            // of `dyn_chain`
  bool shared_bodies{false};                 // dyn's body frames are kin's
  std::array<BodyInertia, kArmDof> inertia;  // of dyn's bodies, in their body frames
};

}  // namespace detail

using detail::ArmDataImpl;
using detail::ArmModelImpl;

namespace {

/// `d` if `model` made it; otherwise null, with `out` set to NaN (see the real-time section).
template <typename Out>
ArmDataImpl* workspace(const ArmModelImpl& model, ArmDataImpl* d, Out& out) noexcept {
  if (model.owns(d)) return d;
  out.setConstant(kNaN);
  return nullptr;
}

}  // namespace

ArmData::ArmData(std::unique_ptr<ArmDataImpl> impl) : impl_(std::move(impl)) {}
// A moved-from ArmData holds no workspace: every model call with it gives NaN.
ArmData::ArmData(ArmData&&) noexcept = default;
ArmData& ArmData::operator=(ArmData&&) noexcept = default;
ArmData::~ArmData() = default;

ArmModel::ArmModel(std::unique_ptr<ArmModelImpl> impl) : impl_(std::move(impl)) {}
// A moved-from ArmModel holds no description: it may only be destroyed or assigned to.
ArmModel::ArmModel(ArmModel&&) noexcept = default;
ArmModel& ArmModel::operator=(ArmModel&&) noexcept = default;
ArmModel::~ArmModel() = default;

ArmModel ArmModel::fromFile(const std::string& urdf_path, const std::string& base_link,
                            const std::string& tip_link, const ArmModelOptions& options) {
  return fromString(readUrdfFile(urdf_path), urdf_path, base_link, tip_link, options);
}

ArmModel ArmModel::fromString(std::string_view urdf_xml, std::string_view source_name,
                              const std::string& base_link, const std::string& tip_link,
                              const ArmModelOptions& options) {
  return fromUrdf(*parseUrdf(urdf_xml, source_name), source_name, base_link, tip_link, options);
}

ArmModel ArmModel::fromUrdf(const urdf::ModelInterface& urdf, std::string_view source_name,
                            const std::string& base_link, const std::string& tip_link,
                            const ArmModelOptions& options) {
  UrdfChain urdf_chain = urdfToKdlChain(urdf, source_name, base_link, tip_link);
  const unsigned int dof = urdf_chain.chain.getNrOfJoints();
  if (dof != static_cast<unsigned int>(kArmDof)) {
    throw ModelError(std::string(source_name) + ": chain '" + base_link + "' -> '" + tip_link +
                     "' has " + std::to_string(dof) + " moving joints; an arm model needs " +
                     std::to_string(kArmDof));
  }
  return ArmModel(
      std::make_unique<ArmModelImpl>(std::move(urdf_chain), std::string(source_name), options));
}

// Not real-time: allocates the workspace (KDL's solver sizes its buffers here, once).
ArmData ArmModel::makeData() const { return ArmData(impl_->makeData()); }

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

// --- real-time --------------------------------------------------------------------------------
// A FrameId that is not on this chain, or a data of another model, cannot throw here; the
// outputs are NaN instead, so that the caller's finiteness check stops the arm rather than a
// plausible wrong number moving it. (KDL's own solvers would read a negative segment number as
// "the whole chain", hence the check first.)

// Real-time. The pose of the frame after `frame.index` segments (KDL's segmentNr).
Isometry3d ArmModel::pose(ArmData& data, const Vector7d& q, FrameId frame) const noexcept {
  const ArmModelImpl& m = *impl_;
  ArmDataImpl* d = data.impl_.get();
  if (!m.owns(d) || !m.valid(frame)) return nanPose();
  m.kinematics(*d, q);
  Eigen::Matrix3d R;
  Vector3d p;
  m.framePose(*d, static_cast<std::size_t>(frame.index), R, p);
  Isometry3d X = Isometry3d::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}

// Real-time. Reference point at the frame's origin, expressed in the base: libfranka's zero
// Jacobian (and KDL's ChainJntToJacSolver's); columns of joints beyond `frame` are zero.
void ArmModel::zeroJacobian(ArmData& data, const Vector7d& q, FrameId frame,
                            Jacobian& O_J_F) const noexcept {
  Eigen::Matrix3d R;
  Vector3d p;
  if (!impl_->frameWithJacobian(data.impl_.get(), q, frame, R, p, O_J_F)) O_J_F.setConstant(kNaN);
}

// Real-time. F_J_F = blockdiag(R_OF^T, R_OF^T) O_J_F: same reference point, axes of F.
void ArmModel::bodyJacobian(ArmData& data, const Vector7d& q, FrameId frame,
                            Jacobian& F_J_F) const noexcept {
  Eigen::Matrix3d R;
  Vector3d p;
  Jacobian O_J_F;
  if (!impl_->frameWithJacobian(data.impl_.get(), q, frame, R, p, O_J_F)) {
    F_J_F.setConstant(kNaN);
    return;
  }
  const Eigen::Matrix3d R_FO = R.transpose();
  F_J_F.topRows<3>().noalias() = R_FO * O_J_F.topRows<3>();
  F_J_F.bottomRows<3>().noalias() = R_FO * O_J_F.bottomRows<3>();
}

// Real-time. Composite-rigid-body M(q) from KDL, folded branch inertia included.
void ArmModel::mass(ArmData& data, const Vector7d& q, Matrix7d& M) const noexcept {
  ArmDataImpl* d = workspace(*impl_, data.impl_.get(), M);
  if (d == nullptr) return;
  d->q_kdl.data = q;
  if (d->dyn_param.JntToMass(d->q_kdl, d->M_kdl) < 0) {
    M.setConstant(kNaN);
    return;
  }
  M = d->M_kdl.data;
}

// Real-time. Newton-Euler with zero gravity and zero acceleration leaves C(q, dq) dq (what
// KDL's ChainDynParam::JntToCoriolis computes).
void ArmModel::coriolis(ArmData& data, const Vector7d& q, const Vector7d& dq,
                        Vector7d& c) const noexcept {
  ArmDataImpl* d = workspace(*impl_, data.impl_.get(), c);
  if (d != nullptr) impl_->rne(*d, q, dq, nullptr, Vector3d::Zero(), c);
}

// Real-time. One Newton-Euler pass with the model's gravity.
void ArmModel::inverseDynamics(ArmData& data, const Vector7d& q, const Vector7d& dq,
                               const Vector7d& ddq, Vector7d& tau) const noexcept {
  ArmDataImpl* d = workspace(*impl_, data.impl_.get(), tau);
  if (d != nullptr) impl_->rne(*d, q, dq, &ddq, impl_->g_O, tau);
}

// Real-time. tau_g = dV/dq with V = -sum_i m_i g_O^T p_Ci(q): one pass out to get each body's
// mass moment m_i p_Ci and each joint axis in O, one pass back accumulating the subtree beyond
// each joint. Our own rather than a KDL solver's because KDL fixes gravity when a solver is
// built, and a model given its gravity in ArmModelOptions would need a solver per data.
void ArmModel::gravity(ArmData& data, const Vector7d& q, Vector7d& tau_g) const noexcept {
  const ArmModelImpl& m = *impl_;
  ArmDataImpl* dp = workspace(m, data.impl_.get(), tau_g);
  if (dp == nullptr) return;
  ArmDataImpl& d = *dp;
  ArmModelImpl::trig(d, q);
  std::array<Vector3d, kArmDof> mc_O{};     // body j's mass times COM position in O [kg m]
  std::array<Vector3d, kArmDof> axis_O{};   // joint j's unit axis in O
  std::array<Vector3d, kArmDof> point_O{};  // a point on joint j's axis, in O [m]
  Pose X;                                   // body j in O
  Eigen::Matrix3d R;
  Vector3d p;
  if (m.shared_bodies) m.kinematics(d, q);  // the body frames a pose or Jacobian at q computed
  for (std::size_t j = 0; j < static_cast<std::size_t>(kArmDof); ++j) {
    if (m.shared_bodies) {
      X = d.B[j + 1];
    } else {
      const auto ji = static_cast<Eigen::Index>(j);
      m.dyn.step(j, q(ji), d.cos_q(ji), d.sin_q(ji), R, p);
      X.p += mul(X.R, p);
      const Eigen::Matrix3d R_prev = X.R;
      mul(R_prev, R, X.R);
    }
    axis_O[j] = X.R.col(2);  // z of the (turned) joint frame
    point_O[j] = X.p;        // its origin, on the axis (prismatic: any point will do)
    const BodyInertia& b = m.inertia[j];
    mc_O[j] = b.m * (X.p + mul(X.R, b.c));
  }

  double mass_sub = 0.0;               // mass beyond joint j [kg]
  Vector3d mc_sub = Vector3d::Zero();  // its mass moment in O [kg m]
  for (std::size_t j = kArmDof; j-- > 0;) {
    mass_sub += m.inertia[j].m;
    mc_sub += mc_O[j];
    const double tau_j =
        m.dyn.type[j] == JointChain::Type::kPrismatic
            // Gravity's force along the axis, which the motor must cancel.
            ? -axis_O[j].dot(mass_sub * m.g_O)
            // Gravity's moment about the axis: sum_i (p_Ci - p) x m_i g = (mc_sub - M_sub p) x g.
            : -axis_O[j].dot((mc_sub - mass_sub * point_O[j]).cross(m.g_O));
    tau_g(static_cast<Eigen::Index>(j)) = tau_j;
  }
}

// Real-time. Damped least squares on the zero Jacobian; all sizes fixed, so the LDLT of the 6x6
// lives on the stack. Pose and Jacobian come from one kinematics pass.
Vector7d ArmModel::ikStep(ArmData& data, const Vector7d& q, const Isometry3d& X_OF_d, FrameId frame,
                          double lambda) const noexcept {
  Eigen::Matrix3d R;
  Vector3d p;
  Jacobian O_J_F;
  if (!impl_->frameWithJacobian(data.impl_.get(), q, frame, R, p, O_J_F)) {
    return Vector7d::Constant(kNaN);
  }

  Vector6d e;  // [m; rad], in O
  e.head<3>() = X_OF_d.translation() - p;
  const Eigen::Matrix3d R_err = X_OF_d.linear() * R.transpose();
  const Eigen::AngleAxisd log_R_err(R_err);  // angle in [0, pi]
  e.tail<3>() = log_R_err.angle() * log_R_err.axis();

  return O_J_F.transpose() * solveDampedNormal(O_J_F, lambda, e);
}

}  // namespace hil::controllers
