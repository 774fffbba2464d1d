// The model library FCI's LoadModelLibrary serves (franka_model.hpp has the interface and its
// conventions): the bench's own Panda model, controllers::ArmModel on the URDF embedded at build
// time (fixtures/urdf/panda.urdf, chain panda_link0 -> panda_link8), plus the load fixed to the
// flange, which the caller gives on every call.
//
// It runs in a foreign process (a libfranka program dlopen()s it), so:
//  - it exports the 30 C functions and nothing else (hidden visibility, exports.map), and holds
//    no state of the bench: its own copy of ArmModel, built on first use from the embedded text
//    by urdfdom's parser directly (the bench's parseUrdf swaps console_bridge's process-wide
//    handler, which is the host's here);
//  - no exception leaves it: a model that cannot be built, or a workspace that cannot be
//    allocated, gives NaN in every output;
//  - the first call on a thread allocates that thread's workspaces (ArmData); later calls
//    allocate nothing and take no lock.
//
// The load enters as a rigid body on the flange, worked out here from the arm's flange pose and
// Jacobian (the arm's own terms are ArmModel's):
//   J_C = [J_v + J_w x r; J_w] at the load's centre C (r = R_OF F_x_C, in O),
//   M  += m J_Cv^T J_Cv + J_w^T I_O J_w,                     I_O = R_OF I_C R_OF^T,
//   c  += J_Cv^T m a_C + J_w^T (I_O alpha + w x I_O w),      a_C, alpha at ddq = 0,
//   g  += -m J_Cv^T g_earth.
// Gravity is linear in g_earth and an ArmModel's gravity is fixed when it is built, so the
// arm's own g is sum_k g_earth[k] g_k(q) over three models built with unit gravity along x, y, z.
#pragma GCC visibility push(default)
#include "hil/devices/franka_model/franka_model.hpp"
#pragma GCC visibility pop

#include <array>
#include <cstddef>
#include <limits>
#include <memory>
#include <new>
#include <string>

#include <urdf_parser/urdf_parser.h>

#include "controllers/arm_model.hpp"
#include "hil/devices/franka_model/panda_urdf.hpp"

namespace hil::franka_model {
namespace {

using controllers::ArmData;
using controllers::ArmModel;
using controllers::FrameId;
using controllers::Isometry3d;
using controllers::Jacobian;
using controllers::kArmDof;
using controllers::Matrix7d;
using controllers::Vector3d;
using controllers::Vector7d;
using Eigen::Matrix3d;
using Eigen::Matrix4d;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kFrames = 8;  // J1..J7 and the flange J8

/// The three unit-gravity models (every kinematic and inertial query uses the first: gravity
/// does not enter them) and the frames J1..J8 on their chain.
struct Models {
  std::array<std::unique_ptr<const ArmModel>, 3> unit_g;
  std::array<FrameId, kFrames + 1> frame{};  // frame[k]: J_k, k = 1..8
};

const Models* buildModels() noexcept {
  try {
    const std::string_view text = pandaUrdf();
    const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(std::string(text));
    if (!urdf) return nullptr;
    auto m = std::make_unique<Models>();
    for (int k = 0; k < 3; ++k) {
      controllers::ArmModelOptions options;
      options.gravity_O = Vector3d::Unit(k);
      m->unit_g[static_cast<std::size_t>(k)] = std::make_unique<const ArmModel>(
          ArmModel::fromUrdf(*urdf, "hil_franka_model", "panda_link0", "panda_link8", options));
    }
    for (int k = 1; k <= kFrames; ++k) {
      m->frame[static_cast<std::size_t>(k)] = m->unit_g[0]->frame("panda_link" + std::to_string(k));
    }
    return m.release();
  } catch (...) {
    return nullptr;
  }
}

/// Built once, on first use, and kept until the process ends: a thread's workspace refers to
/// the models, and threads may outlive a dlclose().
const Models* models() noexcept {
  static const Models* const m = buildModels();
  return m;
}

/// One thread's workspaces, one per model.
struct Workspace {
  explicit Workspace(const Models& m)
      : data{m.unit_g[0]->makeData(), m.unit_g[1]->makeData(), m.unit_g[2]->makeData()} {}
  std::array<ArmData, 3> data;
};

Workspace* workspace(const Models& m) noexcept {
  try {
    thread_local Workspace w(m);
    return &w;
  } catch (...) {
    return nullptr;  // out of memory: tried again on the next call
  }
}

/// What a call works with: the models and this thread's workspace, or nothing (outputs NaN).
struct Context {
  const Models* m{nullptr};
  Workspace* w{nullptr};
  [[nodiscard]] const ArmModel& arm() const noexcept { return *m->unit_g[0]; }
  [[nodiscard]] ArmData& data() const noexcept { return w->data[0]; }
};

bool context(Context& c) noexcept {
  c.m = models();
  if (c.m == nullptr) return false;
  c.w = workspace(*c.m);
  return c.w != nullptr;
}

void fillNaN(double* out, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) out[i] = kNaN;
}

Vector7d joints(const double q[7]) noexcept { return Eigen::Map<const Vector7d>(q); }

/// Writes `value` into the column-major array `out` as a T.
template <typename T, typename V>
void store(double* out, const V& value) noexcept {
  Eigen::Map<T> target(out);
  target = value;
}

// --- frames --------------------------------------------------------------------------------------

void pose(int k, const double q[7], double out[16]) noexcept {
  Context c;
  if (!context(c)) return fillNaN(out, 16);
  const Isometry3d X = c.arm().pose(c.data(), joints(q), c.m->frame[static_cast<std::size_t>(k)]);
  store<Matrix4d>(out, X.matrix());
}

void poseEE(const double q[7], const double F_T_EE[16], double out[16]) noexcept {
  Context c;
  if (!context(c)) return fillNaN(out, 16);
  const Isometry3d O_T_F = c.arm().pose(c.data(), joints(q), c.m->frame[kFrames]);
  store<Matrix4d>(out, O_T_F.matrix() * Eigen::Map<const Matrix4d>(F_T_EE));
}

/// Frame k's zero Jacobian; q null: frame 1's, the same at every q (evaluated at q = 0).
void zeroJacobian(int k, const double q[7], double out[42]) noexcept {
  Context c;
  if (!context(c)) return fillNaN(out, 42);
  Jacobian J;
  c.arm().zeroJacobian(c.data(), q != nullptr ? joints(q) : Vector7d::Zero(),
                       c.m->frame[static_cast<std::size_t>(k)], J);
  store<Jacobian>(out, J);
}

void bodyJacobian(int k, const double q[7], double out[42]) noexcept {
  Context c;
  if (!context(c)) return fillNaN(out, 42);
  Jacobian J;
  c.arm().bodyJacobian(c.data(), q != nullptr ? joints(q) : Vector7d::Zero(),
                       c.m->frame[static_cast<std::size_t>(k)], J);
  store<Jacobian>(out, J);
}

/// The EE's zero Jacobian: the flange's, its reference point moved to EE's origin (v + w x r).
/// `R_OEE`, if given, gets EE's orientation in O.
bool eeZeroJacobian(const Context& c, const double q[7], const double F_T_EE[16], Jacobian& J,
                    Matrix3d* R_OEE) noexcept {
  const Vector7d qv = joints(q);
  const Isometry3d O_T_F = c.arm().pose(c.data(), qv, c.m->frame[kFrames]);
  c.arm().zeroJacobian(c.data(), qv, c.m->frame[kFrames], J);
  const Matrix4d F_T_EE_m = Eigen::Map<const Matrix4d>(F_T_EE);
  const Vector3d r = O_T_F.linear() * F_T_EE_m.block<3, 1>(0, 3);
  for (int j = 0; j < kArmDof; ++j) {
    const Vector3d w = J.block<3, 1>(3, j);
    J.block<3, 1>(0, j) += w.cross(r);
  }
  if (R_OEE != nullptr) *R_OEE = O_T_F.linear() * F_T_EE_m.block<3, 3>(0, 0);
  return true;
}

// --- the load on the flange ----------------------------------------------------------------------

/// The flange's pose and Jacobian at q and the load's centre C: its Jacobian J_C (linear rows
/// at C, angular rows the flange's) and its inertia in O.
struct LoadTerms {
  Matrix3d R_OF;
  Vector3d p_F;  // flange origin in O [m]
  Jacobian J_F;  // flange zero Jacobian
  Jacobian J_C;  // at the load's centre
  Vector3d p_C;  // load's centre in O [m]
  Matrix3d I_O;  // load inertia about C, axes of O [kg m^2]
};

void loadTerms(const Context& c, const Vector7d& q, const double* I_load, const double F_x_Cload[3],
               LoadTerms& t) noexcept {
  const Isometry3d O_T_F = c.arm().pose(c.data(), q, c.m->frame[kFrames]);
  c.arm().zeroJacobian(c.data(), q, c.m->frame[kFrames], t.J_F);
  t.R_OF = O_T_F.linear();
  t.p_F = O_T_F.translation();
  const Vector3d r = t.R_OF * Eigen::Map<const Vector3d>(F_x_Cload);
  t.p_C = t.p_F + r;
  t.J_C = t.J_F;
  for (int j = 0; j < kArmDof; ++j) {
    const Vector3d w = t.J_F.block<3, 1>(3, j);
    t.J_C.block<3, 1>(0, j) += w.cross(r);
  }
  if (I_load != nullptr) {
    t.I_O = t.R_OF * Eigen::Map<const Matrix3d>(I_load) * t.R_OF.transpose();
  } else {
    t.I_O.setZero();
  }
}

/// The load's C(q, dq) dq: Newton-Euler on the one body, its accelerations at ddq = 0 from the
/// joint axes (all revolute), each axis read off the flange Jacobian: column j is
/// [z_j x (p_F - a_j); z_j], so z_j is its angular part and p_F + z_j x v_j a point on the axis.
Vector7d loadCoriolis(const LoadTerms& t, const Vector7d& dq, double m_load) noexcept {
  std::array<Vector3d, kArmDof> z, a;
  for (int j = 0; j < kArmDof; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    z[ju] = t.J_F.block<3, 1>(3, j);
    a[ju] = t.p_F + z[ju].cross(Vector3d(t.J_F.block<3, 1>(0, j)));
  }
  const Vector3d v_C = t.J_C.topRows<3>() * dq;
  Vector3d w = Vector3d::Zero();      // angular velocity of the body before joint j [rad/s]
  Vector3d alpha = Vector3d::Zero();  // the load's angular acceleration [rad/s^2]
  Vector3d a_C = Vector3d::Zero();    // its centre's acceleration [m/s^2]
  for (int j = 0; j < kArmDof; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    // z_j and a_j ride on the body before joint j: dz_j/dt = w x z_j, da_j/dt its point velocity.
    const Vector3d dz = w.cross(z[ju]);
    Vector3d v_a = Vector3d::Zero();
    for (std::size_t k = 0; k < ju; ++k) v_a += z[k].cross(a[ju] - a[k]) * dq(static_cast<int>(k));
    // d/dt of z_j x (p_C - a_j) dq_j at ddq = 0.
    a_C += (dz.cross(t.p_C - a[ju]) + z[ju].cross(v_C - v_a)) * dq(j);
    alpha += dz * dq(j);
    w += z[ju] * dq(j);
  }
  const Vector3d f = m_load * a_C;                                  // [N]
  const Vector3d n = t.I_O * alpha + w.cross(Vector3d(t.I_O * w));  // about C [Nm]
  return t.J_C.topRows<3>().transpose() * f + t.J_C.bottomRows<3>().transpose() * n;
}

}  // namespace
}  // namespace hil::franka_model

// --- the exported functions ----------------------------------------------------------------------

namespace fm = hil::franka_model;

extern "C" {

void O_T_J1(const double q[7], double out[16]) { fm::pose(1, q, out); }
void O_T_J2(const double q[7], double out[16]) { fm::pose(2, q, out); }
void O_T_J3(const double q[7], double out[16]) { fm::pose(3, q, out); }
void O_T_J4(const double q[7], double out[16]) { fm::pose(4, q, out); }
void O_T_J5(const double q[7], double out[16]) { fm::pose(5, q, out); }
void O_T_J6(const double q[7], double out[16]) { fm::pose(6, q, out); }
void O_T_J7(const double q[7], double out[16]) { fm::pose(7, q, out); }
void O_T_J8(const double q[7], double out[16]) { fm::pose(8, q, out); }
void O_T_J9(const double q[7], const double F_T_EE[16], double out[16]) {
  fm::poseEE(q, F_T_EE, out);
}

void O_J_J1(double out[42]) { fm::zeroJacobian(1, nullptr, out); }
void O_J_J2(const double q[7], double out[42]) { fm::zeroJacobian(2, q, out); }
void O_J_J3(const double q[7], double out[42]) { fm::zeroJacobian(3, q, out); }
void O_J_J4(const double q[7], double out[42]) { fm::zeroJacobian(4, q, out); }
void O_J_J5(const double q[7], double out[42]) { fm::zeroJacobian(5, q, out); }
void O_J_J6(const double q[7], double out[42]) { fm::zeroJacobian(6, q, out); }
void O_J_J7(const double q[7], double out[42]) { fm::zeroJacobian(7, q, out); }
void O_J_J8(const double q[7], double out[42]) { fm::zeroJacobian(8, q, out); }
void O_J_J9(const double q[7], const double F_T_EE[16], double out[42]) {
  fm::Context c;
  if (!fm::context(c)) return fm::fillNaN(out, 42);
  hil::controllers::Jacobian J;
  fm::eeZeroJacobian(c, q, F_T_EE, J, nullptr);
  fm::store<hil::controllers::Jacobian>(out, J);
}

void Ji_J_J1(double out[42]) { fm::bodyJacobian(1, nullptr, out); }
void Ji_J_J2(const double q[7], double out[42]) { fm::bodyJacobian(2, q, out); }
void Ji_J_J3(const double q[7], double out[42]) { fm::bodyJacobian(3, q, out); }
void Ji_J_J4(const double q[7], double out[42]) { fm::bodyJacobian(4, q, out); }
void Ji_J_J5(const double q[7], double out[42]) { fm::bodyJacobian(5, q, out); }
void Ji_J_J6(const double q[7], double out[42]) { fm::bodyJacobian(6, q, out); }
void Ji_J_J7(const double q[7], double out[42]) { fm::bodyJacobian(7, q, out); }
void Ji_J_J8(const double q[7], double out[42]) { fm::bodyJacobian(8, q, out); }
void Ji_J_J9(const double q[7], const double F_T_EE[16], double out[42]) {
  fm::Context c;
  if (!fm::context(c)) return fm::fillNaN(out, 42);
  hil::controllers::Jacobian J;
  Eigen::Matrix3d R_OEE;
  fm::eeZeroJacobian(c, q, F_T_EE, J, &R_OEE);
  const Eigen::Matrix3d R_EEO = R_OEE.transpose();
  Eigen::Map<hil::controllers::Jacobian> out_J(out);
  out_J.topRows<3>() = R_EEO * J.topRows<3>();
  out_J.bottomRows<3>() = R_EEO * J.bottomRows<3>();
}

void M_NE(const double q[7], const double I_load[9], double m_load, const double F_x_Cload[3],
          double out[49]) {
  fm::Context c;
  if (!fm::context(c)) return fm::fillNaN(out, 49);
  const hil::controllers::Vector7d qv = fm::joints(q);
  hil::controllers::Matrix7d M;
  c.arm().mass(c.data(), qv, M);
  fm::LoadTerms t;
  fm::loadTerms(c, qv, I_load, F_x_Cload, t);
  const auto J_v = t.J_C.topRows<3>();
  const auto J_w = t.J_C.bottomRows<3>();
  M += m_load * J_v.transpose() * J_v + J_w.transpose() * t.I_O * J_w;
  fm::store<hil::controllers::Matrix7d>(out, M);
}

void c_NE(const double q[7], const double dq[7], const double I_load[9], double m_load,
          const double F_x_Cload[3], double out[7]) {
  fm::Context c;
  if (!fm::context(c)) return fm::fillNaN(out, 7);
  const hil::controllers::Vector7d qv = fm::joints(q);
  const hil::controllers::Vector7d dqv = fm::joints(dq);
  hil::controllers::Vector7d c_arm;
  c.arm().coriolis(c.data(), qv, dqv, c_arm);
  fm::LoadTerms t;
  fm::loadTerms(c, qv, I_load, F_x_Cload, t);
  fm::store<hil::controllers::Vector7d>(out, c_arm + fm::loadCoriolis(t, dqv, m_load));
}

void g_NE(const double q[7], const double g_earth[3], double m_load, const double F_x_Cload[3],
          double out[7]) {
  fm::Context c;
  if (!fm::context(c)) return fm::fillNaN(out, 7);
  const hil::controllers::Vector7d qv = fm::joints(q);
  const Eigen::Map<const Eigen::Vector3d> g(g_earth);
  hil::controllers::Vector7d tau = hil::controllers::Vector7d::Zero();
  for (int k = 0; k < 3; ++k) {
    hil::controllers::Vector7d g_k;
    c.m->unit_g[static_cast<std::size_t>(k)]->gravity(c.w->data[static_cast<std::size_t>(k)], qv,
                                                      g_k);
    tau += g(k) * g_k;
  }
  fm::LoadTerms t;
  fm::loadTerms(c, qv, nullptr, F_x_Cload, t);
  tau -= m_load * t.J_C.topRows<3>().transpose() * g;
  fm::store<hil::controllers::Vector7d>(out, tau);
}

}  // extern "C"
