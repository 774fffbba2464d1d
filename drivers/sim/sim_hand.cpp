#include "drivers/sim/sim_hand.hpp"

#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <btBulletCollisionCommon.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "drivers/sim/rng.hpp"
#include "drivers/svh/svh_protocol.hpp"

namespace hil::sim {

using controllers::HandCommand;
using controllers::HandState;
using controllers::kFingers;
using controllers::kMaxHandChannels;
using drivers::HandChannelInfo;
using drivers::Status;
using Eigen::Matrix3d;

namespace {

// ---------------------------------------------------------------------------------------------
// Channel tables.

// SVH firmware position-controller settings (schunk_svh_library, SVHFingerManager.cpp,
// getDefaultPositionSettings; the comment there: "a speed that will close the complete range of
// the finger in 1 second, except the thumb"): dwmx, the set point's rate limit [ticks/s], and kp,
// the position controller's gain [mA/tick], in the protocol's channel order.
constexpr std::array<double, drivers::svh::kChannels> kSvhDwmxTicksPerS{
    65.0e3, 50.0e3, 45.0e3, 40.0e3, 45.0e3, 40.0e3, 45.0e3, 45.0e3, 25.0e3};
constexpr std::array<double, drivers::svh::kChannels> kSvhKpMilliAmpPerTick{0.5, 0.5, 0.5, 0.8, 0.5,
                                                                            0.8, 0.5, 0.5, 0.5};

// The SIH: no protocol or data sheet figures were found (devices.md section 2); the bench's model.
// Order and ranges as controllers' sihHandMapping(): 0..pi/2 each. Current limit 0.5 A (the
// brake thresholds of sihHandMapping, 0.25 A, sit at half of it, as the SVH's do), full range in
// 1 s (Prensilia quotes about 1 s closing), kp = 25 A/rad (the limit after 20 mrad, like the SVH).
constexpr std::size_t kSihChannels = 5;
constexpr std::array<std::string_view, kSihChannels> kSihNames{
    "Thumb_Opposition", "Thumb_Flexion", "Index_Finger", "Middle_Finger", "Ring_Little_Finger"};
constexpr double kSihRange = 1.5708;           // [rad]
constexpr double kSihCurrentLimit = 0.5;       // [A]
constexpr double kSihSpeed = kSihRange / 1.0;  // [rad/s]
constexpr double kSihKp = 25.0;                // [A/rad]

// Channel torque per motor current, both hands [Nm/A]: the bench's figure (the SVH driver's
// effort constants, N per mA, were not in our references). 2 Nm/A puts 0.6-1.0 Nm on a channel
// at its current limit (0.3-0.5 A): 7-11 N at a 90 mm finger's tip, a firm grip, and keeps the
// controller's stiffness k_tau kp (34-175 Nm/rad) well above a pad's rotational stiffness
// (k_pad L^2, 30 Nm/rad at 3 kN/m and 0.1 m), which the finger's quasi-static step needs to
// settle (stepChannels).
constexpr double kTorquePerAmpere = 2.0;

// ---------------------------------------------------------------------------------------------
// Finger kinematics, in the anatomical frame of a right hand: origin and axes of `*hand_frame`
// (palm centre on the palm surface; x toward the fingertips, z out of the palm), y toward the
// little finger. A left hand is its mirror image (y -> -y), which is exactly its hand frame's
// convention (README of fixtures: y toward the thumb on a left hand).

struct JointSpec {
  std::string_view name;
  int channel{-1};         ///< driving channel, -1: none
  double multiplier{1.0};  ///< joint angle = multiplier * channel position (URDF mimic)
};

constexpr int kMaxFlex = 3;

struct FingerSpec {
  Vector3d base{Vector3d::Zero()};    ///< [m] first joint
  Matrix3d R0{Matrix3d::Identity()};  ///< columns: along the finger, -flexion axis, palmar
  int base_joint{-1};                 ///< spread / opposition joint at `base`, -1 none
  Vector3d base_axis{Vector3d::UnitZ()};
  int flex_count{3};
  std::array<int, kMaxFlex> flex{-1, -1, -1};    ///< joint indices, proximal to distal
  std::array<double, kMaxFlex> length{0, 0, 0};  ///< [m] phalanx lengths
  double radius{0.009};                          ///< [m] capsule radius
};

struct HandSpec {
  std::vector<JointSpec> joints;
  std::array<FingerSpec, kFingers> fingers;
};

Matrix3d thumbFrame() {
  // The open thumb lies in the palm plane pointing distally and radially (45 degrees); it
  // flexes across the palm toward the little finger.
  const double c = std::sqrt(0.5);
  Matrix3d R;
  R.col(0) = Vector3d(c, -c, 0.0);
  R.col(2) = Vector3d(c, c, 0.0);
  R.col(1) = R.col(2).cross(R.col(0));
  return R;
}

// Phalanx lengths and couplings of the SVH: schunk_svh_description/urdf/svh.urdf.xacro (joint
// origins along each finger, mimic multipliers). Distal phalanx lengths are not in it (they end
// in meshes): 22 mm (20 mm pinky, 28 mm thumb) taken from the hand's photographs' proportions.
// Finger bases and the thumb's base are placed on the avatar's hand stand-in (palm box 110 mm
// long, 95 mm wide, 40 mm thick): MCP joints on the palm's distal edge, 22 mm apart.
HandSpec svhSpec() {
  HandSpec h;
  h.joints = {
      {"Thumb_Opposition", 1, 1.0},        // 0
      {"j5", 1, 1.0},                      // 1 palm curvature (no geometry here)
      {"Thumb_Flexion", 0, 1.0},           // 2
      {"j3", 0, 1.01511},                  // 3
      {"j4", 0, 1.44889},                  // 4
      {"index_spread", 8, 0.5},            // 5
      {"Index_Finger_Proximal", 3, 1.0},   // 6
      {"Index_Finger_Distal", 2, 1.0},     // 7
      {"j14", 2, 1.0450},                  // 8
      {"Middle_Finger_Proximal", 5, 1.0},  // 9
      {"Middle_Finger_Distal", 4, 1.0},    // 10
      {"j15", 4, 1.0454},                  // 11
      {"ring_spread", 8, 0.5},             // 12
      {"Ring_Finger", 6, 1.0},             // 13
      {"j12", 6, 1.3588},                  // 14
      {"j16", 6, 1.42093},                 // 15
      {"Finger_Spread", 8, 1.0},           // 16
      {"Pinky", 7, 1.0},                   // 17
      {"j13", 7, 1.3588},                  // 18
      {"j17", 7, 1.42307},                 // 19
  };
  FingerSpec& thumb = h.fingers[0];
  thumb.base = Vector3d(-0.02, -0.04, -0.015);
  thumb.R0 = thumbFrame();
  thumb.base_joint = 0;
  thumb.base_axis = -Vector3d::UnitX();  // opposition turns the thumb out of the palm plane
  thumb.flex = {2, 3, 4};
  thumb.length = {0.0485, 0.030, 0.028};
  thumb.radius = 0.010;
  FingerSpec& index = h.fingers[1];
  index.base = Vector3d(0.055, -0.033, -0.012);
  index.base_joint = 5;
  index.base_axis = -Vector3d::UnitZ();  // spreads toward the thumb
  index.flex = {6, 7, 8};
  index.length = {0.04804, 0.026, 0.022};
  FingerSpec& middle = h.fingers[2];
  middle.base = Vector3d(0.055, -0.011, -0.012);
  middle.flex = {9, 10, 11};
  middle.length = {0.05004, 0.032, 0.022};
  FingerSpec& ring = h.fingers[3];
  ring.base = Vector3d(0.055, 0.011, -0.012);
  ring.base_joint = 12;
  ring.base_axis = Vector3d::UnitZ();  // spreads toward the little finger
  ring.flex = {13, 14, 15};
  ring.length = {0.05004, 0.032, 0.022};
  FingerSpec& pinky = h.fingers[4];
  pinky.base = Vector3d(0.050, 0.033, -0.012);
  pinky.base_joint = 16;
  pinky.base_axis = Vector3d::UnitZ();
  pinky.flex = {17, 18, 19};
  pinky.length = {0.04454, 0.022, 0.020};
  pinky.radius = 0.008;
  return h;
}

// The SIH (Prensilia IH2-like: 5 degrees of actuation, tendon-coupled fingers): no joint data
// was found, so the bench's model: each finger's channel flexes MCP, PIP and DIP by 0.5, 0.85 and
// 0.9 of the channel position (at pi/2: 0.79, 1.34, 1.41 rad, the SVH index's closed posture:
// proximal 0.8, distal 1.33 and 1.39 rad). The first model (0.6, 0.6, 0.4: a flat fist) swept
// its proximal phalanges through the space a hooked part needs and pushed every part out; this
// one hooks a 26 mm square tube at its current limit (scenarios/ci/peg-in-hole). The thumb's flexion
// channel its MCP and IP by 0.5 each; thumb opposition rotates the thumb's base. Ring and little
// finger share channel 4. Human-sized phalanges on the same palm as the SVH's.
HandSpec sihSpec() {
  HandSpec h;
  h.joints = {
      {"thumb_opposition", 0, 1.0},  // 0
      {"thumb_mcp", 1, 0.5},         // 1
      {"thumb_ip", 1, 0.5},          // 2
      {"index_mcp", 2, 0.5},         // 3
      {"index_pip", 2, 0.85},        // 4
      {"index_dip", 2, 0.9},         // 5
      {"middle_mcp", 3, 0.5},        // 6
      {"middle_pip", 3, 0.85},       // 7
      {"middle_dip", 3, 0.9},        // 8
      {"ring_mcp", 4, 0.5},          // 9
      {"ring_pip", 4, 0.85},         // 10
      {"ring_dip", 4, 0.9},          // 11
      {"little_mcp", 4, 0.5},        // 12
      {"little_pip", 4, 0.85},       // 13
      {"little_dip", 4, 0.9},        // 14
  };
  FingerSpec& thumb = h.fingers[0];
  thumb.base = Vector3d(-0.02, -0.04, -0.015);
  thumb.R0 = thumbFrame();
  thumb.base_joint = 0;
  thumb.base_axis = -Vector3d::UnitX();
  thumb.flex_count = 2;
  thumb.flex = {1, 2, -1};
  thumb.length = {0.045, 0.035, 0.0};
  thumb.radius = 0.010;
  const std::array<double, 4> y{-0.033, -0.011, 0.011, 0.033};
  for (std::size_t f = 1; f < kFingers; ++f) {
    FingerSpec& s = h.fingers[f];
    s.base = Vector3d(f == 4 ? 0.050 : 0.055, y[f - 1], -0.012);
    const int j0 = 3 + 3 * static_cast<int>(f - 1);
    s.flex = {j0, j0 + 1, j0 + 2};
    s.length = f == 4 ? std::array<double, 3>{0.040, 0.024, 0.020}
                      : std::array<double, 3>{0.046, 0.028, 0.022};
    s.radius = f == 4 ? 0.008 : 0.009;
  }
  return h;
}

/// One phalanx: a capsule pad, a kinematic rigid body placed every step.
struct Phalanx {
  int finger{0};
  int index{0};  ///< 0 proximal .. flex_count-1 distal
  std::unique_ptr<btCapsuleShapeX> shape;
  std::unique_ptr<btRigidBody> object;
  PadId pad;
  Vector3d c_W{Vector3d::Zero()};           ///< capsule centre where the step started [m]
  Isometry3d X_HC{Isometry3d::Identity()};  ///< the capsule in the hand frame (placeCapsules)
};

/// A finger's chain at the current channel positions, in the anatomical frame.
struct FingerPose {
  Matrix3d R_base{Matrix3d::Identity()};       ///< R0 turned by the base joint
  Vector3d flex_axis{-Vector3d::UnitY()};      ///< every flexion joint's axis
  std::array<Vector3d, kMaxFlex + 1> point{};  ///< joint origins, then the tip [m]
};

}  // namespace

// ---------------------------------------------------------------------------------------------

struct SimHand::Impl {
  std::size_t channels{0};
  std::array<HandChannelInfo, kMaxHandChannels> info{};
  std::array<SimHandChannelModel, kMaxHandChannels> model{};
  HandSpec spec;
  double side{1.0};  ///< +1 right hand, -1 left (mirrors y)

  // Lookups (configure).
  BodyId hand_frame;
  btMultiBodyDynamicsWorld* bt{nullptr};
  std::vector<Phalanx> phalanges;
  bool hooked{false};
  bool capsules_in_world{false};

  // Channel state.
  std::array<double, kMaxHandChannels> target{};   ///< commanded [rad]
  std::array<double, kMaxHandChannels> w{};        ///< ramped set point [rad]
  std::array<double, kMaxHandChannels> q{};        ///< position [rad]
  std::array<double, kMaxHandChannels> current{};  ///< [A], noiseless
  std::array<bool, kMaxHandChannels> blocked_plus{};
  std::array<bool, kMaxHandChannels> blocked_minus{};
  /// Torque [Nm] that the contacts on dynamic objects exert on each channel in its closing
  /// direction during the last step (negative: the object resists closing).
  std::array<double, kMaxHandChannels> tau_ext{};
  /// The same contacts' wrench on the hand, to pass on to the arm in the next step [N, Nm]:
  /// force, and moment about the hand frame origin, in W.
  Vector3d f_hand_W{Vector3d::Zero()}, m_hand_W{Vector3d::Zero()};

  // Geometry at the start of the step (beforeStep).
  Isometry3d X_WH{Isometry3d::Identity()};
  std::array<FingerPose, kFingers> pose{};
  /// The channel positions `pose` and the phalanges' X_HC were computed for: they are a
  /// function of q alone, so they are recomputed only when q changes (bit for bit the same).
  std::array<double, kMaxHandChannels> posed_q{};
  bool poses_valid{false};    ///< pose matches posed_q
  bool capsules_stale{true};  ///< the phalanges' X_HC are older than pose

  HandState state{};
  TimeNs last_fresh{0};
  Rng rng{1};

  [[nodiscard]] double jointAngle(int joint) const noexcept {
    const JointSpec& j = spec.joints[static_cast<std::size_t>(joint)];
    return j.channel < 0 ? 0.0 : j.multiplier * q[static_cast<std::size_t>(j.channel)];
  }

  /// Anatomical frame -> hand frame: the mirror for a left hand (its own inverse).
  [[nodiscard]] Vector3d mirror(const Vector3d& v) const noexcept {
    return Vector3d(v.x(), side * v.y(), v.z());
  }

  void computePoses() noexcept {
    if (poses_valid && std::memcmp(posed_q.data(), q.data(), sizeof(q)) == 0) return;
    posed_q = q;
    poses_valid = true;
    capsules_stale = true;
    for (std::size_t f = 0; f < kFingers; ++f) {
      const FingerSpec& s = spec.fingers[f];
      FingerPose& p = pose[f];
      p.R_base = s.R0;
      if (s.base_joint >= 0) {
        p.R_base =
            Eigen::AngleAxisd(jointAngle(s.base_joint), s.base_axis).toRotationMatrix() * s.R0;
      }
      p.flex_axis = -p.R_base.col(1);  // flexing turns the finger's x toward its palmar z
      double phi = 0.0;
      p.point[0] = s.base;
      for (int k = 0; k < s.flex_count; ++k) {
        const auto ku = static_cast<std::size_t>(k);
        phi += jointAngle(s.flex[ku]);
        const Vector3d dir = p.R_base * Vector3d(std::cos(phi), 0.0, std::sin(phi));
        p.point[ku + 1] = p.point[ku] + s.length[ku] * dir;
      }
    }
  }

  /// Places every pad: X_WC = X_WH X_HC, with each capsule's X_HC (from `pose`) recomputed
  /// only after computePoses changed `pose`.
  void placeCapsules() noexcept {
    for (Phalanx& ph : phalanges) {
      if (capsules_stale) {
        const FingerPose& p = pose[static_cast<std::size_t>(ph.finger)];
        const auto k = static_cast<std::size_t>(ph.index);
        const Vector3d a_H = mirror(p.point[k]);
        const Vector3d b_H = mirror(p.point[k + 1]);
        const Vector3d x = (b_H - a_H).normalized();
        Vector3d y = mirror(p.flex_axis);
        y = (y - y.dot(x) * x).normalized();
        Isometry3d X_HC = Isometry3d::Identity();
        X_HC.linear().col(0) = x;
        X_HC.linear().col(1) = y;
        X_HC.linear().col(2) = x.cross(y);
        X_HC.translation() = 0.5 * (a_H + b_H);
        ph.X_HC = X_HC;
      }
      const Isometry3d X_WC = X_WH * ph.X_HC;
      const Matrix3d& R = X_WC.linear();
      const Vector3d& t = X_WC.translation();
      btTransform T;
      T.setBasis(btMatrix3x3(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1),
                             R(2, 2)));
      T.setOrigin(btVector3(t.x(), t.y(), t.z()));
      ph.object->setWorldTransform(T);
      ph.c_W = t;
    }
    capsules_stale = false;
  }

  /// A contact at c (anatomical frame) on phalanx k of finger f whose normal into the object is
  /// n: which channels' motion pushes c into the object.
  void block(std::size_t f, int k, const Vector3d& c, const Vector3d& n) noexcept {
    const FingerSpec& s = spec.fingers[f];
    const FingerPose& p = pose[f];
    auto consider = [&](int joint, const Vector3d& axis, const Vector3d& origin) {
      const JointSpec& j = spec.joints[static_cast<std::size_t>(joint)];
      if (j.channel < 0) return;
      // Velocity of c per unit channel velocity: multiplier * axis x (c - origin).
      const double into = j.multiplier * axis.cross(c - origin).dot(n);
      constexpr double kEps = 1e-9;  // [m/rad]: a lever arm along the normal of 1 nm is none
      if (into > kEps) blocked_plus[static_cast<std::size_t>(j.channel)] = true;
      if (into < -kEps) blocked_minus[static_cast<std::size_t>(j.channel)] = true;
    };
    if (s.base_joint >= 0) consider(s.base_joint, s.base_axis, s.base);
    for (int i = 0; i <= k; ++i) {
      const auto iu = static_cast<std::size_t>(i);
      consider(s.flex[iu], p.flex_axis, p.point[iu]);
    }
  }

  void senseContacts(double touch_distance) noexcept {
    blocked_plus.fill(false);
    blocked_minus.fill(false);
    btDispatcher* dispatcher = bt->getDispatcher();
    const int n = dispatcher->getNumManifolds();
    const Matrix3d R_HW = X_WH.linear().transpose();
    for (int m = 0; m < n; ++m) {
      const btPersistentManifold* manifold = dispatcher->getManifoldByIndexInternal(m);
      const btCollisionObject* a = manifold->getBody0();
      const btCollisionObject* b = manifold->getBody1();
      const bool mine_a = a->getUserPointer() == this;
      const bool mine_b = b->getUserPointer() == this;
      if (mine_a == mine_b) continue;  // not ours (both ours cannot pair: the group masks it)
      const btCollisionObject* finger_object = mine_a ? a : b;
      // Dynamic objects push back through the solver (contactLoad); only what cannot move
      // (static parts, kinematic movers) blocks geometrically.
      if (!(mine_a ? b : a)->isStaticOrKinematicObject()) continue;
      const Phalanx& ph = phalanges[static_cast<std::size_t>(finger_object->getUserIndex())];
      for (int i = 0; i < manifold->getNumContacts(); ++i) {
        const btManifoldPoint& pt = manifold->getContactPoint(i);
        if (pt.getDistance() >= touch_distance) continue;
        // normalWorldOnB points from B toward A: into the object is -n if the finger is A.
        const btVector3& p_W = mine_a ? pt.getPositionWorldOnA() : pt.getPositionWorldOnB();
        const btVector3 n_W = mine_a ? -pt.m_normalWorldOnB : pt.m_normalWorldOnB;
        const Vector3d c_H = R_HW * (Vector3d(p_W.x(), p_W.y(), p_W.z()) - X_WH.translation());
        const Vector3d n_H = R_HW * Vector3d(n_W.x(), n_W.y(), n_W.z());
        block(static_cast<std::size_t>(ph.finger), ph.index, mirror(c_H), mirror(n_H));
      }
    }
  }

  /// The pads' contact impulses of the last step (geometry of its start, where the solver
  /// applied them): each channel's torque by the principle of virtual work (a channel
  /// velocity moves the phalanx's centre at multiplier * axis x (c - origin) and turns it at
  /// multiplier * axis per joint), and the wrench the pads pass on to the hand.
  void contactLoad(const World& world) noexcept {
    tau_ext.fill(0.0);
    f_hand_W.setZero();
    m_hand_W.setZero();
    const Matrix3d R_HW = X_WH.linear().transpose();
    const Vector3d& o_W = X_WH.translation();
    for (const Phalanx& ph : phalanges) {
      Vector3d p_W, L_W;
      world.padImpulse(ph.pad, p_W, L_W);
      if (p_W.isZero(0.0) && L_W.isZero(0.0)) continue;
      const Vector3d f_W = p_W / kStepS;
      const Vector3d m_W = L_W / kStepS;  // about the capsule centre
      f_hand_W += f_W;
      m_hand_W += m_W + (ph.c_W - o_W).cross(f_W);
      // Into the anatomical frame: forces and points mirror, moments (axial vectors) mirror and
      // change sign with the mirror's determinant.
      const Vector3d f_A = mirror(R_HW * f_W);
      const Vector3d m_A = side * mirror(R_HW * m_W);
      const Vector3d c_A = mirror(R_HW * (ph.c_W - o_W));
      const std::size_t f = static_cast<std::size_t>(ph.finger);
      const FingerSpec& spec_f = spec.fingers[f];
      const FingerPose& pf = pose[f];
      auto add = [&](int joint, const Vector3d& axis, const Vector3d& origin) {
        const JointSpec& j = spec.joints[static_cast<std::size_t>(joint)];
        if (j.channel < 0) return;
        tau_ext[static_cast<std::size_t>(j.channel)] +=
            j.multiplier * (f_A.dot(axis.cross(c_A - origin)) + m_A.dot(axis));
      };
      if (spec_f.base_joint >= 0) add(spec_f.base_joint, spec_f.base_axis, spec_f.base);
      for (int i = 0; i <= ph.index; ++i) {
        const auto iu = static_cast<std::size_t>(i);
        add(spec_f.flex[iu], pf.flex_axis, pf.point[iu]);
      }
    }
  }

  void stepChannels(const SimHandConfig& cfg) noexcept {
    for (std::size_t i = 0; i < channels; ++i) {
      const SimHandChannelModel& m = model[i];
      const double dmax = m.speed_max * kStepS;
      w[i] += std::clamp(target[i] - w[i], -dmax, dmax);
      // The position controller's current drives the finger against the contact load: the step
      // that balances the motor torque k_tau i (i = kp (w - q), at most the limit) with the load
      // tau_ext over the controller's stiffness k_tau kp. Free, it is w - q (the finger follows
      // its set point); on an object it stops where k_tau i = -tau_ext, so the current reads
      // the load; a load beyond the limit stalls it. The gears are self-locking: a load never
      // drives a finger back (d keeps the sign of w - q).
      const double e = w[i] - q[i];
      const double i_motor = std::clamp(m.kp * e, -info[i].current_limit, info[i].current_limit);
      double d = tau_ext[i] == 0.0 ? e : (m.k_tau * i_motor + tau_ext[i]) / (m.k_tau * m.kp);
      if (d * e <= 0.0) d = 0.0;
      if (std::abs(d) > std::abs(e)) d = e;  // a load may slow a finger, never push it past w
      d = std::clamp(d, -dmax, dmax);
      if (tau_ext[i] != 0.0 && d == 0.0 && e != 0.0)
        (e > 0.0 ? blocked_plus : blocked_minus)[i] = true;
      if ((d > 0.0 && blocked_plus[i]) || (d < 0.0 && blocked_minus[i])) d = 0.0;
      q[i] = std::clamp(q[i] + d, 0.0, info[i].position_max);
      const double speed_fraction = std::abs(d) / dmax;
      const double friction =
          d == 0.0 ? 0.0
                   : std::copysign(cfg.current_coulomb + cfg.current_viscous * speed_fraction, d);
      const double limit = info[i].current_limit;
      current[i] = std::clamp(m.kp * (w[i] - q[i]) + friction, -limit, limit);
    }
  }

  void publish(TimeNs t, const SimHandConfig& cfg) noexcept {
    for (std::size_t i = 0; i < channels; ++i) {
      state.position[i] = q[i];
      const double noise = cfg.current_noise_std > 0.0 ? cfg.current_noise_std * rng.normal() : 0.0;
      state.current[i] = current[i] + noise;
    }
    state.channel_count = static_cast<std::uint8_t>(channels);
    state.homed = true;
    state.time = t;
    last_fresh = t;
  }
};

// ---------------------------------------------------------------------------------------------

SimHand::SimHand(World& world, std::string name, SimHandConfig config)
    : Hand(std::move(name)),
      world_(world),
      config_(std::move(config)),
      impl_(std::make_unique<Impl>()) {
  if (!(config_.current_noise_std >= 0.0) || !(config_.touch_distance >= 0.0) ||
      config_.timeout <= 0) {
    throw std::invalid_argument("SimHand: noise, touch distance and timeout must be >= 0");
  }
  Impl& h = *impl_;
  h.rng = Rng(config_.seed);
  if (config_.kind == SimHandConfig::Kind::kSvh) {
    namespace svh = drivers::svh;
    h.channels = svh::kChannels;
    h.spec = svhSpec();
    for (std::size_t i = 0; i < svh::kChannels; ++i) {
      const svh::ChannelSpec& c = svh::kChannelSpecs[i];
      const double rad_per_tick = std::abs(svh::ticksToRadFactor(c.home));
      h.info[i] = {c.name, c.position_max_rad, 1e-3 * c.current_limit_mA};
      h.model[i].speed_max = kSvhDwmxTicksPerS[i] * rad_per_tick;
      h.model[i].kp = 1e-3 * kSvhKpMilliAmpPerTick[i] / rad_per_tick;
      h.model[i].k_tau = kTorquePerAmpere;
      // Idle: the home settings' idle offset from the hard stop, as the driver reports it.
      const svh::SoftLimits limits = svh::softLimitsFrom(0, c.home);
      h.model[i].idle =
          config_.start_at_idle ? svh::ticksToRad(limits.idle_ticks, limits, c.home) : 0.0;
    }
  } else {
    h.channels = kSihChannels;
    h.spec = sihSpec();
    for (std::size_t i = 0; i < kSihChannels; ++i) {
      h.info[i] = {kSihNames[i], kSihRange, kSihCurrentLimit};
      h.model[i] = {kSihSpeed, kSihKp, 0.0, kTorquePerAmpere};
    }
  }
  for (std::size_t i = 0; i < h.channels; ++i) {
    h.q[i] = h.w[i] = h.target[i] = h.model[i].idle;
  }
}

SimHand::~SimHand() { onShutdown(); }

std::size_t SimHand::channelCount() const noexcept { return impl_->channels; }

HandChannelInfo SimHand::channel(std::size_t index) const noexcept {
  return index < impl_->channels ? impl_->info[index] : HandChannelInfo{};
}

const SimHandChannelModel& SimHand::channelModel(std::size_t index) const noexcept {
  return impl_->model[index < impl_->channels ? index : 0];
}

bool SimHand::blockedClosing(std::size_t channel) const noexcept {
  return channel < impl_->channels && impl_->blocked_plus[channel];
}
bool SimHand::blockedOpening(std::size_t channel) const noexcept {
  return channel < impl_->channels && impl_->blocked_minus[channel];
}
double SimHand::setPoint(std::size_t channel) const noexcept {
  return channel < impl_->channels ? impl_->w[channel] : 0.0;
}
std::size_t SimHand::jointCount() const noexcept { return impl_->spec.joints.size(); }
double SimHand::jointPosition(std::size_t joint) const noexcept {
  return joint < jointCount() ? impl_->jointAngle(static_cast<int>(joint)) : 0.0;
}
std::string_view SimHand::jointName(std::size_t joint) const noexcept {
  return joint < jointCount() ? impl_->spec.joints[joint].name : std::string_view{};
}

Vector3d SimHand::fingertip_W(std::size_t finger) const noexcept {
  const Impl& h = *impl_;
  if (finger >= kFingers) return Vector3d::Zero();
  const FingerSpec& s = h.spec.fingers[finger];
  return h.X_WH * h.mirror(h.pose[finger].point[static_cast<std::size_t>(s.flex_count)]);
}

void SimHand::onConfigure() {
  Impl& h = *impl_;
  const ArmId arm = world_.arm(config_.arm_base_link);
  const ArmInfo& info = world_.armInfo(arm);
  if (info.ee_link == info.flange_link) {
    throw drivers::ConfigurationError(name() + ": arm '" + config_.arm_base_link +
                                      "' has no *hand_frame link to carry the fingers");
  }
  h.hand_frame = world_.body(info.scope + info.ee_link);
  h.side = info.prefix.rfind("left", 0) == 0 ? -1.0 : 1.0;
  h.bt = &world_.bulletWorld();

  h.phalanges.clear();
  h.poses_valid = false;
  h.capsules_stale = true;
  for (std::size_t f = 0; f < kFingers; ++f) {
    const FingerSpec& s = h.spec.fingers[f];
    for (int k = 0; k < s.flex_count; ++k) {
      Phalanx ph;
      ph.finger = static_cast<int>(f);
      ph.index = k;
      ph.shape = std::make_unique<btCapsuleShapeX>(s.radius, s.length[static_cast<std::size_t>(k)]);
      // A kinematic pad (mass 0, placed by us every step; Bullet takes its velocity from the
      // displacement): it presses on dynamic objects with the pad's compliance and friction.
      btRigidBody::btRigidBodyConstructionInfo ci(0.0, nullptr, ph.shape.get());
      ci.m_friction = config_.pad_friction;
      ci.m_rollingFriction = 0.0;
      ci.m_spinningFriction = 0.0;
      ph.object = std::make_unique<btRigidBody>(ci);
      ph.object->setCollisionFlags(ph.object->getCollisionFlags() |
                                   btCollisionObject::CF_KINEMATIC_OBJECT);
      ph.object->setContactStiffnessAndDamping(config_.pad_stiffness, config_.pad_damping);
      ph.object->setActivationState(DISABLE_DEACTIVATION);
      ph.object->setUserPointer(&h);
      ph.object->setUserIndex(static_cast<int>(h.phalanges.size()));
      h.phalanges.push_back(std::move(ph));
    }
  }
  h.X_WH = world_.pose(h.hand_frame);
  h.computePoses();
  h.placeCapsules();
  for (Phalanx& ph : h.phalanges) {
    // At rest where it starts: no velocity from wherever the body was constructed.
    ph.object->setInterpolationWorldTransform(ph.object->getWorldTransform());
    h.bt->addRigidBody(ph.object.get(), kFingerSensorFilterGroup,
                       btBroadphaseProxy::DefaultFilter | btBroadphaseProxy::StaticFilter);
    ph.pad = world_.registerPad(*ph.object);
  }
  h.capsules_in_world = true;
  world_.addStepHook(*this);
  h.hooked = true;
  h.publish(world_.time(), config_);  // homed at once (see the header)
}

void SimHand::onActivate() {
  Impl& h = *impl_;
  for (std::size_t i = 0; i < h.channels; ++i) h.target[i] = h.w[i] = h.q[i];
}

void SimHand::onShutdown() noexcept {
  Impl& h = *impl_;
  if (h.hooked) world_.removeStepHook(*this);
  h.hooked = false;
  if (h.capsules_in_world) {
    for (Phalanx& ph : h.phalanges) {
      world_.unregisterPad(ph.pad);
      h.bt->removeRigidBody(ph.object.get());
    }
  }
  h.capsules_in_world = false;
}

void SimHand::beforeStep(TimeNs /*t_end*/) noexcept {
  Impl& h = *impl_;
  // What the objects did to the pads in the last step, the hand passes on to its arm in this
  // one (one step late: the pads are placed, not simulated, so the arm only learns of the
  // load through this force; the F/T sensor's balance counts it as an external force).
  if (!h.f_hand_W.isZero(0.0) || !h.m_hand_W.isZero(0.0)) {
    world_.applyExternalForce(h.hand_frame, h.f_hand_W, h.X_WH.translation());
    world_.applyExternalTorque(h.hand_frame, h.m_hand_W);
  }
  h.X_WH = world_.pose(h.hand_frame);
  h.computePoses();
  h.placeCapsules();
}

void SimHand::afterStep(TimeNs t_end) noexcept {
  Impl& h = *impl_;
  h.senseContacts(config_.touch_distance);
  h.contactLoad(world_);
  h.stepChannels(config_);
  if (connected_) h.publish(t_end, config_);
}

Status SimHand::doRead(TimeNs now, HandState& state) {
  state = impl_->state;
  if (!connected_ && now - impl_->last_fresh > config_.timeout) {
    return Status::Disconnected("no feedback from the hand within the timeout");
  }
  return Status::Ok();
}

Status SimHand::doWrite(TimeNs now, const HandCommand& command) {
  if (!connected_ && now - impl_->last_fresh > config_.timeout) {
    return Status::Disconnected("no feedback from the hand within the timeout");
  }
  if (!connected_) return Status::Ok();  // a cut link: the command goes nowhere, as on a wire
  for (std::size_t i = 0; i < impl_->channels; ++i) impl_->target[i] = command.position_d[i];
  return Status::Ok();
}

}  // namespace hil::sim
