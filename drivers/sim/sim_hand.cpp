#include "drivers/sim/sim_hand.hpp"

#include <btBulletCollisionCommon.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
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
constexpr std::array<double, drivers::svh::kChannels> kSvhKpMilliAmpPerTick{
    0.5, 0.5, 0.5, 0.8, 0.5, 0.8, 0.5, 0.5, 0.5};

// The SIH: no protocol or data sheet figures were found (devices.md section 2); the bench's model.
// Order and ranges as controllers' sihHandMapping(): 0..pi/2 each. Current limit 0.5 A (the
// brake thresholds of sihHandMapping, 0.25 A, sit at half of it, as the SVH's do), full range in
// 1 s (Prensilia quotes about 1 s closing), kp = 25 A/rad (the limit after 20 mrad, like the SVH).
constexpr std::size_t kSihChannels = 5;
constexpr std::array<std::string_view, kSihChannels> kSihNames{
    "Thumb_Opposition", "Thumb_Flexion", "Index_Finger", "Middle_Finger", "Ring_Little_Finger"};
constexpr double kSihRange = 1.5708;          // [rad]
constexpr double kSihCurrentLimit = 0.5;      // [A]
constexpr double kSihSpeed = kSihRange / 1.0;  // [rad/s]
constexpr double kSihKp = 25.0;               // [A/rad]

// ---------------------------------------------------------------------------------------------
// Finger kinematics, in the anatomical frame of a right hand: origin and axes of `*hand_frame`
// (palm centre on the palm surface; x toward the fingertips, z out of the palm), y toward the
// little finger. A left hand is its mirror image (y -> -y), which is exactly its hand frame's
// convention (README of fixtures: y toward the thumb on a left hand).

struct JointSpec {
  std::string_view name;
  int channel{-1};        ///< driving channel, -1: none
  double multiplier{1.0};  ///< joint angle = multiplier * channel position (URDF mimic)
};

constexpr int kMaxFlex = 3;

struct FingerSpec {
  Vector3d base{Vector3d::Zero()};  ///< [m] first joint
  Matrix3d R0{Matrix3d::Identity()};  ///< columns: along the finger, -flexion axis, palmar
  int base_joint{-1};                 ///< spread / opposition joint at `base`, -1 none
  Vector3d base_axis{Vector3d::UnitZ()};
  int flex_count{3};
  std::array<int, kMaxFlex> flex{-1, -1, -1};        ///< joint indices, proximal to distal
  std::array<double, kMaxFlex> length{0, 0, 0};      ///< [m] phalanx lengths
  double radius{0.009};                              ///< [m] capsule radius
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
      {"Thumb_Opposition", 1, 1.0},       // 0
      {"j5", 1, 1.0},                     // 1 palm curvature (no geometry here)
      {"Thumb_Flexion", 0, 1.0},          // 2
      {"j3", 0, 1.01511},                 // 3
      {"j4", 0, 1.44889},                 // 4
      {"index_spread", 8, 0.5},           // 5
      {"Index_Finger_Proximal", 3, 1.0},  // 6
      {"Index_Finger_Distal", 2, 1.0},    // 7
      {"j14", 2, 1.0450},                 // 8
      {"Middle_Finger_Proximal", 5, 1.0},  // 9
      {"Middle_Finger_Distal", 4, 1.0},   // 10
      {"j15", 4, 1.0454},                 // 11
      {"ring_spread", 8, 0.5},            // 12
      {"Ring_Finger", 6, 1.0},            // 13
      {"j12", 6, 1.3588},                 // 14
      {"j16", 6, 1.42093},                // 15
      {"Finger_Spread", 8, 1.0},          // 16
      {"Pinky", 7, 1.0},                  // 17
      {"j13", 7, 1.3588},                 // 18
      {"j17", 7, 1.42307},                // 19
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
// was found, so the bench's model: each finger's channel flexes MCP, PIP and DIP by 0.6, 0.6 and
// 0.4 of the channel position (a fist at pi/2: 0.94, 0.94, 0.63 rad); the thumb's flexion
// channel its MCP and IP by 0.5 each; thumb opposition rotates the thumb's base. Ring and little
// finger share channel 4. Human-sized phalanges on the same palm as the SVH's.
HandSpec sihSpec() {
  HandSpec h;
  h.joints = {
      {"thumb_opposition", 0, 1.0},  // 0
      {"thumb_mcp", 1, 0.5},         // 1
      {"thumb_ip", 1, 0.5},          // 2
      {"index_mcp", 2, 0.6},         // 3
      {"index_pip", 2, 0.6},         // 4
      {"index_dip", 2, 0.4},         // 5
      {"middle_mcp", 3, 0.6},        // 6
      {"middle_pip", 3, 0.6},        // 7
      {"middle_dip", 3, 0.4},        // 8
      {"ring_mcp", 4, 0.6},          // 9
      {"ring_pip", 4, 0.6},          // 10
      {"ring_dip", 4, 0.4},          // 11
      {"little_mcp", 4, 0.6},        // 12
      {"little_pip", 4, 0.6},        // 13
      {"little_dip", 4, 0.4},        // 14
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

/// One phalanx: a finger link of the arm's multibody (World::addFingerLinks).
struct Phalanx {
  int finger{0};
  int index{0};          ///< 0 proximal .. flex_count-1 distal
  int world_joint{-1};   ///< its joint in the World's finger joints
  const btCollisionObject* collider{nullptr};
};

/// A joint that has a body: the channel drives it through a servo.
struct DrivenJoint {
  int world_joint{-1};
  double multiplier{1.0};
  double max_torque{0.0};  ///< [Nm] its share of the channel's torque at the current limit
};

// Drive torque at each channel's current limit [Nm] (the motor constant is this / the limit):
// not published for either hand. Chosen for fingertip forces of a few newtons at the fingers'
// lengths (index: 0.5 Nm / 0.096 m = 5 N), which is what holds a 0.2 kg bar with margin
// (drivers/sim/README.md, "Grasping").
constexpr std::array<double, drivers::svh::kChannels> kSvhTorqueAtLimit{
    0.6, 0.6, 0.25, 0.5, 0.25, 0.5, 0.4, 0.3, 0.4};
constexpr double kSihTorqueAtLimit = 0.5;  // [Nm], every channel
// Phalanx mass: a solid cylinder of the capsule's radius and length at 500 kg/m^3 (hollow
// aluminium and plastic shells, the motors sit in the palm: 6 g for a proximal phalanx, 75 g
// for the SVH's fingers). Heavier fingers need more than the pinky's share of its channel's
// torque (0.08 Nm) to start at full speed within one step.
constexpr double kPhalanxDensity = 500.0;  // [kg/m^3]
// Spread and opposition links have no length: 2 g, and a small inertia [kg m^2].
constexpr double kBaseLinkMass = 0.002;
constexpr double kBaseLinkInertia = 1e-7;
// Reflected rotor inertia of a finger drive (motor inertia x gear ratio^2) [kg m^2]: not
// published; a small DC motor's 1e-8 kg m^2 through a 1:45 gear (2e-5). It also conditions the
// solver: gram-light phalanges alone left Gauss-Seidel unconverged (a pressed finger bent back).
constexpr double kArmature = 2e-5;
// Fingers are rubber-padded: friction 1.0 (x the object's 0.8 = 0.8 for aluminium).
constexpr double kFingerFriction = 1.0;

/// A finger's chain at the current channel positions, in the anatomical frame.
struct FingerPose {
  Matrix3d R_base{Matrix3d::Identity()};      ///< R0 turned by the base joint
  Vector3d flex_axis{-Vector3d::UnitY()};     ///< every flexion joint's axis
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
  ArmId arm;
  btMultiBodyDynamicsWorld* bt{nullptr};
  std::vector<Phalanx> phalanges;
  std::array<std::vector<DrivenJoint>, kMaxHandChannels> driven;  ///< per channel
  std::array<double, kMaxHandChannels> sum_m2{};  ///< sum of the driven multipliers squared
  std::array<double, kMaxHandChannels> torque_limit{};  ///< [Nm] at the current limit
  bool hooked{false};
  bool fingers_added{false};

  // Channel state.
  std::array<double, kMaxHandChannels> target{};    ///< commanded [rad]
  std::array<double, kMaxHandChannels> w{};         ///< ramped set point [rad]
  std::array<double, kMaxHandChannels> q{};         ///< position [rad]
  std::array<double, kMaxHandChannels> current{};   ///< [A], noiseless
  std::array<double, kMaxHandChannels> q_step{};    ///< where this step drives the channel [rad]
  std::array<bool, kMaxHandChannels> lagging{};     ///< the fingers did not get there last step
  std::array<bool, kMaxHandChannels> blocked_plus{};
  std::array<bool, kMaxHandChannels> blocked_minus{};

  // Geometry at the start of the step (beforeStep).
  Isometry3d X_WH{Isometry3d::Identity()};
  std::array<FingerPose, kFingers> pose{};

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
    for (std::size_t f = 0; f < kFingers; ++f) {
      const FingerSpec& s = spec.fingers[f];
      FingerPose& p = pose[f];
      p.R_base = s.R0;
      if (s.base_joint >= 0) {
        p.R_base = Eigen::AngleAxisd(jointAngle(s.base_joint), s.base_axis).toRotationMatrix() *
                   s.R0;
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

  [[nodiscard]] int phalanxOf(const btCollisionObject* o) const noexcept {
    for (std::size_t k = 0; k < phalanges.size(); ++k) {
      if (phalanges[k].collider == o) return static_cast<int>(k);
    }
    return -1;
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
      const int pa = phalanxOf(a), pb = phalanxOf(b);
      if ((pa < 0) == (pb < 0)) continue;  // not ours (two of ours never pair: World filters it)
      const bool mine_a = pa >= 0;
      const Phalanx& ph = phalanges[static_cast<std::size_t>(mine_a ? pa : pb)];
      for (int i = 0; i < manifold->getNumContacts(); ++i) {
        const btManifoldPoint& pt = manifold->getContactPoint(i);
        if (pt.getDistance() >= touch_distance) continue;
        // normalWorldOnB points from B toward A: into the object is -n if the finger is A.
        const btVector3& p_W = mine_a ? pt.getPositionWorldOnA() : pt.getPositionWorldOnB();
        const btVector3 n_W = mine_a ? -pt.m_normalWorldOnB : pt.m_normalWorldOnB;
        const Vector3d c_H =
            R_HW * (Vector3d(p_W.x(), p_W.y(), p_W.z()) - X_WH.translation());
        const Vector3d n_H = R_HW * Vector3d(n_W.x(), n_W.y(), n_W.z());
        block(static_cast<std::size_t>(ph.finger), ph.index, mirror(c_H), mirror(n_H));
      }
    }
  }

  /// Before the step: the set point ramps toward the target (the firmware's limiter), and each
  /// channel's joints are driven to where the channel goes in this step, q + (w - q) limited
  /// to the speed, with at most the torque of the current limit.
  void driveChannels(World& world) noexcept {
    for (std::size_t i = 0; i < channels; ++i) {
      const SimHandChannelModel& m = model[i];
      const double dmax = m.speed_max * kStepS;
      w[i] += std::clamp(target[i] - w[i], -dmax, dmax);
      q_step[i] = std::clamp(q[i] + std::clamp(w[i] - q[i], -dmax, dmax), 0.0, info[i].position_max);
      for (const DrivenJoint& j : driven[i]) {
        world.setFingerServo(arm, j.world_joint, j.multiplier * q_step[i], j.max_torque);
      }
    }
  }

  /// After the step: each channel's position from its joints (the least-squares fit of
  /// q_c to theta_j = m_j q_c), taken as the step's target when the fingers got there (within
  /// kFollowTolerance: the solver's residual, not a motion), else as measured: a finger stopped
  /// by an object, or pushed back. The current is the position controller's kp (w - q) plus the
  /// gear friction of the motion, saturated at the limit.
  void measureChannels(const World& world, const SimHandConfig& cfg) noexcept {
    for (std::size_t i = 0; i < channels; ++i) {
      const SimHandChannelModel& m = model[i];
      const double dmax = m.speed_max * kStepS;
      // Lagging starts beyond 1.5 steps of travel (the solver may leave up to one step behind
      // when a finger starts; an object stops it for good) and ends when the fingers are back
      // within a quarter step of where they were sent.
      const double enter = 1.5 * dmax, leave = 0.25 * dmax;
      double q_new = q_step[i];
      if (!driven[i].empty()) {
        double fit = 0.0;
        for (const DrivenJoint& j : driven[i]) {
          fit += j.multiplier * world.fingerJointPosition(arm, j.world_joint);
        }
        fit /= sum_m2[i];
        const double lag = q_step[i] - fit;
        lagging[i] = std::abs(lag) > (lagging[i] ? leave : enter);
        if (lagging[i]) {
          if (lag > 0.0) blocked_plus[i] = true;
          if (lag < 0.0) blocked_minus[i] = true;
          q_new = std::clamp(fit, 0.0, info[i].position_max);
        }
      }
      const double d = q_new - q[i];
      q[i] = q_new;
      const double speed_fraction = std::min(std::abs(d) / dmax, 1.0);
      const double friction =
          d == 0.0 ? 0.0
                   : std::copysign(cfg.current_coulomb + cfg.current_viscous * speed_fraction, d);
      const double limit = info[i].current_limit;
      current[i] = std::clamp(m.kp * (w[i] - q[i]) + friction, -limit, limit);
    }
  }

  /// The finger links (World::addFingerLinks): per finger, the spread / opposition joint (a
  /// short link at the finger's base) if it has one, then one link per phalanx, each a capsule.
  /// Built in the hand frame: a left hand's geometry is the right one's mirror image (y -> -y),
  /// so each link frame is the mirrored finger frame made right-handed again (x along the
  /// finger, z palmar, y = z x x) and a mirrored joint axis changes sign (an axis is a pseudo-
  /// vector); in those frames the flexion axis is -y for both hands.
  void addFingers(World& world) {
    std::vector<FingerLinkDescription> links;
    std::vector<int> link_joint;  // spec joint of each link
    phalanges.clear();
    const Matrix3d M = Vector3d(1.0, side, 1.0).asDiagonal();
    for (std::size_t f = 0; f < kFingers; ++f) {
      const FingerSpec& s = spec.fingers[f];
      Matrix3d R_L;
      R_L.col(0) = M * s.R0.col(0);
      R_L.col(2) = M * s.R0.col(2);
      R_L.col(1) = R_L.col(2).cross(R_L.col(0));
      Isometry3d X_HJ = Isometry3d::Identity();
      X_HJ.linear() = R_L;
      X_HJ.translation() = M * s.base;
      int parent = -1;
      Isometry3d X_PJ = X_HJ;
      if (s.base_joint >= 0) {
        FingerLinkDescription d;
        d.parent = -1;
        d.X_PJ = X_HJ;
        const Vector3d axis_H = side > 0 ? Vector3d(s.base_axis) : Vector3d(-(M * s.base_axis));
        d.axis_J = (R_L.transpose() * axis_H).normalized();
        d.mass = kBaseLinkMass;
        d.inertia_J = Vector3d::Constant(kBaseLinkInertia);
        d.q0 = jointAngle(s.base_joint);
        parent = static_cast<int>(links.size());
        links.push_back(d);
        link_joint.push_back(s.base_joint);
        X_PJ = Isometry3d::Identity();
      }
      for (int k = 0; k < s.flex_count; ++k) {
        const auto ku = static_cast<std::size_t>(k);
        FingerLinkDescription d;
        d.parent = parent;
        d.X_PJ = X_PJ;
        d.axis_J = -Vector3d::UnitY();
        const double r = s.radius, l = s.length[ku];
        d.mass = kPhalanxDensity * std::numbers::pi * r * r * l;
        // Solid cylinder along x [kg m^2].
        // Plus the drive's reflected rotor inertia (kArmature) about the flexion axis (y).
        d.inertia_J = Vector3d(0.5 * d.mass * r * r, d.mass * (3 * r * r + l * l) / 12.0 + kArmature,
                               d.mass * (3 * r * r + l * l) / 12.0);
        d.capsule_radius = r;
        d.capsule_length = l;
        d.q0 = jointAngle(s.flex[ku]);
        parent = static_cast<int>(links.size());
        Phalanx ph;
        ph.finger = static_cast<int>(f);
        ph.index = k;
        ph.world_joint = parent;  // World's finger joints are numbered in this order
        phalanges.push_back(ph);
        links.push_back(d);
        link_joint.push_back(s.flex[ku]);
        X_PJ = Isometry3d::Identity();
        X_PJ.translation() = Vector3d(l, 0.0, 0.0);
      }
    }
    SurfaceParameters surface;
    surface.friction = kFingerFriction;
    const int first = world.addFingerLinks(arm, links, surface);
    fingers_added = true;
    for (Phalanx& ph : phalanges) {
      ph.world_joint += first;
      ph.collider = world.fingerCollider(arm, ph.world_joint);
    }
    for (std::size_t i = 0; i < channels; ++i) {
      driven[i].clear();
      sum_m2[i] = 0.0;
    }
    for (std::size_t k = 0; k < links.size(); ++k) {
      const JointSpec& j = spec.joints[static_cast<std::size_t>(link_joint[k])];
      if (j.channel < 0) continue;
      const auto c = static_cast<std::size_t>(j.channel);
      driven[c].push_back({first + static_cast<int>(k), j.multiplier, 0.0});
      sum_m2[c] += j.multiplier * j.multiplier;
    }
    // A channel's torque tau_c = sum m_j tau_j (virtual work through the couplings): each joint
    // gets tau_c / sum m_j, so with every joint at its bound the channel delivers tau_c.
    for (std::size_t i = 0; i < channels; ++i) {
      double sum_m = 0.0;
      for (const DrivenJoint& j : driven[i]) sum_m += j.multiplier;
      for (DrivenJoint& j : driven[i]) j.max_torque = torque_limit[i] / sum_m;
      for (const DrivenJoint& j : driven[i]) {
        world.setFingerServo(arm, j.world_joint, j.multiplier * q[i], j.max_torque);
      }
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
    : Hand(std::move(name)), world_(world), config_(std::move(config)),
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
      // Idle: the home settings' idle offset from the hard stop, as the driver reports it.
      const svh::SoftLimits limits = svh::softLimitsFrom(0, c.home);
      h.model[i].idle = config_.start_at_idle ? svh::ticksToRad(limits.idle_ticks, limits, c.home)
                                              : 0.0;
      h.torque_limit[i] = kSvhTorqueAtLimit[i];
    }
  } else {
    h.channels = kSihChannels;
    h.spec = sihSpec();
    for (std::size_t i = 0; i < kSihChannels; ++i) {
      h.info[i] = {kSihNames[i], kSihRange, kSihCurrentLimit};
      h.model[i] = {kSihSpeed, kSihKp, 0.0};
      h.torque_limit[i] = kSihTorqueAtLimit;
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

  h.arm = arm;
  if (!h.fingers_added) h.addFingers(world_);
  h.X_WH = world_.pose(h.hand_frame);
  h.computePoses();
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
  // The fingers stay in the world, their servos holding the last set points.
  if (h.hooked) world_.removeStepHook(*this);
  h.hooked = false;
}

void SimHand::beforeStep(TimeNs /*t_end*/) noexcept {
  Impl& h = *impl_;
  h.X_WH = world_.pose(h.hand_frame);
  h.computePoses();
  h.driveChannels(world_);
}

void SimHand::afterStep(TimeNs t_end) noexcept {
  Impl& h = *impl_;
  h.senseContacts(config_.touch_distance);
  h.measureChannels(world_, config_);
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
