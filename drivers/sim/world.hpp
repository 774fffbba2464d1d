// The simulated world: one btMultiBodyDynamicsWorld in double precision, stepped exactly 1 ms at
// a time from simulated time, built from URDF assemblies (urdfdom) and a world file.
//
// What becomes what:
//  - Every `*panda_link0` subtree of an assembly is one arm: a fixed-base btMultiBody mounted at
//    the pose the URDF's fixed joints give it (composed from the root `world`, then the
//    assembly's own pose in the world). Its 7 revolute joints are Featherstone joints with the
//    URDF's origins, axes, limits and inertias. Links joined by fixed joints are merged into one
//    rigid body, except at an F/T sensor: everything beyond `*ft_sensor_frame` (the hand) is a
//    separate fixed link, and the sensor's measurement is the Newton-Euler balance of that link
//    (sensorWrench_W; not Bullet's joint feedback, which is wrong under joint torques).
//  - Every other link of an assembly (a torso, a seat) is static.
//  - Objects of the world file are static (mass 0) or dynamic rigid bodies.
//
// Frames: W is the world (z up). A Bullet body's own frame is at its centre of mass along the
// principal axes (btMultiBody requires a diagonal inertia); every URDF link keeps its pose
// relative to that frame, so lookups by URDF link name return URDF link frames.
//
// Per cycle (lockstep, see drivers/sim/README.md):
//    devices' read() -> controllers -> devices' write() -> World::step()
//  and step() itself runs: every StepHook::beforeStep (a SimArm applies the stored torque),
//  one 1 ms stepSimulation, every StepHook::afterStep (a SimArm computes its new state, a
//  SimFtSensor samples), in the order the hooks were added. Same inputs -> bit-identical states.
//
// Construction throws WorldError (naming the file, and the line and column for a world file).
// Everything marked real-time is noexcept and allocation-free after warm-up.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "controllers/device_types.hpp"
#include "controllers/types.hpp"

class btMultiBodyDynamicsWorld;  // for benchmarks that time the bare stepSimulation
class btRigidBody;               // a SimHand's finger pads

namespace hil::sim {

using controllers::Isometry3d;
using controllers::TimeNs;
using controllers::Vector3d;
using controllers::Vector6d;
using controllers::Vector7d;

inline constexpr int kArmJoints = 7;
/// The physics step [ns] and [s]: FCI's 1 kHz.
inline constexpr TimeNs kStepNs = 1'000'000;
inline constexpr double kStepS = 1e-3;

class WorldError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// --- description ---------------------------------------------------------------------------

/// The two stations of the bench (DESIGN: each owns its own world; they never touch). A world
/// file names both; the bench builds one World per station from it (stationWorld).
enum class Station : std::uint8_t { kOperator, kAvatar };
[[nodiscard]] const char* toString(Station station) noexcept;

/// Surface parameters of a body (Bullet's per-object contact parameters).
struct SurfaceParameters {
  double friction{0.8};            ///< Coulomb coefficient [-]; Bullet multiplies the two bodies'
  double restitution{0.0};         ///< [-]; manipulation contacts are inelastic
  double rolling_friction{1e-3};   ///< [m] rolling resistance arm; stops spheres rolling forever
  double spinning_friction{1e-3};  ///< [m] torsional friction about the contact normal
  /// Contact compliance [N/m] and damping [N s/m]; 0 = rigid (Bullet's default). A rigid
  /// contact stops a moving hand within one 1 ms step, an impulse no real hand, pad or table
  /// produces; FCI's collision detection would see it as a crash. Two compliant bodies combine
  /// like springs in series (Bullet).
  double contact_stiffness{0.0};
  double contact_damping{0.0};
};

struct AssemblyDescription {
  std::string urdf_path;  ///< as given (resolved relative to the world file by loadWorldFile)
  std::string name;       ///< for messages; the URDF's robot name if empty
  Isometry3d X_WR{Isometry3d::Identity()};  ///< pose of the URDF root link R in the world
  /// Initial joint positions per arm, keyed by the arm's prefix ("right_", "left_", "" for a
  /// bare panda). Arms not listed start in the Panda's ready pose.
  std::vector<std::pair<std::string, Vector7d>> initial_q;
  SurfaceParameters surface{0.5, 0.0, 1e-3, 1e-3};  ///< arm links and static parts
  /// The world file's `station:`; unset: the station the name says (stationOf).
  std::optional<Station> station;
};

enum class ShapeKind { kBox, kCylinder, kSphere };

struct ObjectDescription {
  std::string name;
  ShapeKind shape{ShapeKind::kBox};
  Vector3d size{0.1, 0.1, 0.1};  ///< box: full extents [m]; cylinder: radius, length (along z),
                                 ///< -; sphere: radius, -, - [m]
  /// Box only: a rectangular through-hole along the box's z, centred, full extents x, y [m]
  /// (zero: solid). The box is then four walls (a compound), e.g. the part a peg goes into.
  Eigen::Vector2d hole{Eigen::Vector2d::Zero()};
  double mass{0.0};                         ///< [kg]; 0 makes the object static
  Isometry3d X_WB{Isometry3d::Identity()};  ///< initial pose of the object's centre in W
  SurfaceParameters surface;
  /// Mass 0 only: a kinematic body instead of a static one, so setObjectPose can move it and
  /// contacts see its velocity (a scripted moving obstacle).
  bool kinematic{false};
  /// Created out of the way (far below the floor, kinematic, touching nothing) until
  /// spawnObject puts it at its pose: a scenario's `spawn` costs no allocation on the loop.
  bool parked{false};
  /// The world file's `station:`; unset: the avatar's (stationOf).
  std::optional<Station> station;
};

/// Solver and contact settings; defaults and their reasons in drivers/sim/README.md.
struct SolverParameters {
  int iterations{20};        ///< sequential-impulse iterations per step
  double erp{0.2};           ///< joint limits, motors: share of the position error fixed per step
  double contact_erp{0.2};   ///< contacts (Bullet's erp2)
  double friction_erp{0.2};  ///< friction anchors
  double cfm{0.0};           ///< constraint force mixing: hard constraints
  bool split_impulse{true};  ///< rigid bodies: push deep penetrations apart without energy
  double split_impulse_penetration_threshold{-0.02};  ///< [m]
  double collision_margin{0.001};                     ///< [m] convex margin of every shape
  bool self_collision{true};                          ///< non-adjacent links of one arm collide
};

struct WorldDescription {
  std::string source;                   ///< file the description came from ("" if built in code)
  Vector3d gravity_W{0.0, 0.0, -9.81};  ///< [m/s^2]
  SolverParameters solver;
  std::vector<AssemblyDescription> assemblies;
  std::vector<ObjectDescription> objects;
};

/// Which station's world a part of the world file goes to (drivers/sim/README.md, "Stations"):
/// its `station:` if given; else an assembly named `operator` or `avatar` goes to that station
/// (the bench finds a station's arms as `<station>/<side>_panda_link0`), any other assembly and
/// every object to the avatar's.
[[nodiscard]] Station stationOf(const AssemblyDescription& assembly) noexcept;
[[nodiscard]] Station stationOf(const ObjectDescription& object) noexcept;
/// The part of `description` that belongs to `station`: its assemblies and objects in the
/// file's order, with the file's gravity and solver (`source` says which station).
[[nodiscard]] WorldDescription stationWorld(const WorldDescription& description, Station station);

/// Reads a world file (fixtures/worlds/*.yaml). URDF paths in it are relative to the file.
/// @throws WorldError "<file>:<line>:<column>: <what>".
[[nodiscard]] WorldDescription loadWorldFile(const std::string& path);
/// As loadWorldFile, from text; relative URDF paths resolve against `base_dir`.
[[nodiscard]] WorldDescription parseWorldDescription(std::string_view yaml,
                                                     std::string_view source_name,
                                                     const std::string& base_dir);

/// The Panda's ready pose {0, -pi/4, 0, -3pi/4, 0, pi/2, pi/4} [rad].
[[nodiscard]] Vector7d pandaReadyPose() noexcept;

// --- handles --------------------------------------------------------------------------------

struct ArmId {
  int index{-1};
  [[nodiscard]] bool valid() const noexcept { return index >= 0; }
  friend bool operator==(ArmId, ArmId) = default;
};
/// A URDF link (of an arm or a static part) or a world-file object.
struct BodyId {
  int index{-1};
  [[nodiscard]] bool valid() const noexcept { return index >= 0; }
  friend bool operator==(BodyId, BodyId) = default;
};

/// What the world knows of one arm (configuration time).
struct ArmInfo {
  /// "<assembly name>/" when the assembly is named, else "": prepended to every link name the
  /// world knows (body(), arm()), so two assemblies from one URDF family can share a world.
  std::string scope;
  std::string prefix;           ///< "right_", "left_", "" (from `<prefix>panda_link0`)
  std::string base_link;        ///< `<prefix>panda_link0` (URDF name, unscoped)
  std::string flange_link;      ///< `<prefix>panda_link8` (or the last revolute joint's child)
  std::string ee_link;          ///< `<prefix>hand_frame` if present, else the flange
  std::string ft_sensor_frame;  ///< `<prefix>ft_sensor_frame`, "" if the arm has no sensor
  std::string urdf_path;        ///< the assembly's URDF
  std::array<std::string, kArmJoints> joint_names;
  Vector7d q_min, q_max, dq_max, tau_max;  ///< from the URDF [rad, rad/s, Nm]
  Vector7d damping;                        ///< URDF <dynamics damping> [Nm s/rad]
  Isometry3d X_WO;                         ///< mount: base O in the world
};

/// Called by World::step() around each physics step. Real-time.
class StepHook {
 public:
  virtual ~StepHook() = default;
  /// Before the physics step that ends at `t_end` [ns]: apply what this step should apply.
  virtual void beforeStep(TimeNs t_end) noexcept = 0;
  /// After that step: read the new state (stamped t_end).
  virtual void afterStep(TimeNs t_end) noexcept = 0;
};

// --- hands' contact sensing (SimHand) -------------------------------------------------------

/// Broadphase group of the collision shapes a SimHand uses to sense contact along its fingers
/// (no contact response: they only produce contact manifolds). They pair with world objects and
/// static parts (mask DefaultFilter | StaticFilter), never with each other (the group is not in
/// their mask) and never with an arm link (World's pair filter drops those pairs, since arm links
/// share DefaultFilter with the objects). Bit 6: Bullet's predefined groups use bits 0-5.
inline constexpr int kFingerSensorFilterGroup = 1 << 6;

/// A finger pad: a kinematic rigid body of that group that a SimHand places every step. Unlike
/// a sensing shape it has contact response: it presses on dynamic objects (never on static
/// parts, kinematic against static makes no solver rows) and the solver's impulses on it are
/// summed per step (World::padImpulse), so the hand can pass them on to its arm.
struct PadId {
  int index{-1};
  [[nodiscard]] bool valid() const noexcept { return index >= 0; }
};

// --- shapes for rendering (hil/render): read-only ------------------------------------------
// What a renderer needs to draw the world without seeing Bullet: every collision primitive with
// its pose in W, and the contact points of the last step. Configuration-time code (allocates);
// nothing here changes the world.

/// One collision primitive: compounds are flattened into their children.
struct ShapePrimitive {
  enum class Kind { kBox, kCylinder, kSphere, kCapsule, kConvexMesh, kOther };
  Kind kind{Kind::kBox};
  /// The primitive's frame P in W: centred on the primitive; cylinders and capsules run along
  /// P's `axis`; for kOther centred on the shape's local bounding box.
  Isometry3d X_WP{Isometry3d::Identity()};
  Vector3d half_extents{Vector3d::Zero()};  ///< box (kOther: its bounding box) [m]
  double radius{0.0};                       ///< cylinder, sphere, capsule [m]
  double half_length{0.0};  ///< cylinder: half its length; capsule: half its straight part [m]
  int axis{2};              ///< cylinder, capsule: 0 x, 1 y, 2 z of P
  /// Convex mesh: its hull as triangles, 3 vertices each, in P; valid during the call only.
  std::span<const Vector3d> triangles;
};

/// Whose primitive it is.
struct ShapeOwner {
  enum class Kind {
    kStatic,   ///< a static URDF link or a static world-file object
    kArmLink,  ///< a link of an arm (base, moving links, the hand beyond the sensor)
    kObject,   ///< a dynamic or kinematic world-file object
    kSensing,  ///< a SimHand finger phalanx (pad), or a shape without contact response
    kOther,    ///< a collision object the world does not know by name
  };
  Kind kind{Kind::kOther};
  /// The name body() knows (an arm link's group is named by its first URDF link); "" if none.
  std::string_view name;
  int arm{-1};   ///< kArmLink: the arm's index
  int link{-2};  ///< kArmLink: -1 the base, 0..6 the moving links, 7 the hand beyond the sensor
  bool parked{false};  ///< an object waiting out of the way for spawnObject: not in the scene
  /// The collision object's index in the world's order (what PoseSample::X_WO is indexed by).
  int object{-1};
};

class ShapeVisitor {
 public:
  virtual ~ShapeVisitor() = default;
  virtual void shape(const ShapeOwner& owner, const ShapePrimitive& primitive) = 0;
};

/// One contact point of the last step.
struct ContactPointInfo {
  Vector3d p_W{Vector3d::Zero()};   ///< on body B [m]
  Vector3d n_W{Vector3d::UnitZ()};  ///< contact normal on B, pointing toward A
  double normal_force{0.0};  ///< the solver's normal impulse / step [N]; 0 for sensing contacts
  double distance{0.0};      ///< signed separation, negative in penetration [m]
  bool sensing{false};       ///< one of the two has no contact response (finger sensing)
};

class ContactVisitor {
 public:
  virtual ~ContactVisitor() = default;
  virtual void contact(const ContactPointInfo& point) = 0;
};
/// The world's moving state at one instant, for a reader on another thread (a real-time run's
/// report draws from it while the world loop steps): the pose of every collision object, which
/// objects are parked, and the contact points. A shape's geometry does not change during a run,
/// so a reader that captured the shapes once (visitShapes, before the run) needs only this.
/// Sized once by World::preparePoseSample; World::samplePoses fills it without allocating.
struct PoseSample {
  std::vector<Isometry3d> X_WO;            ///< per collision object, its frame O in W [m]
  std::vector<std::uint8_t> parked;        ///< per collision object: 1 if parked
  std::vector<ContactPointInfo> contacts;  ///< the first contact_count are this instant's
  std::size_t contact_count{0};
  bool valid{false};  ///< false: the world's objects changed since preparation (nothing sampled)
};
/// Where a named body's frame (a URDF link, a world-file object) is in a PoseSample: the
/// collision object it rides on and its fixed place in that object's frame, so that a reader of
/// samples (a recording of the scene) poses every link as X_WB = X_WO * X_OB without the world.
struct BodyAnchor {
  std::string name;  ///< as body() knows it, e.g. "avatar/right_panda_link3", "cube"
  /// The collision object (PoseSample::X_WO index) that carries the frame; -1 for a body without
  /// one (a link with no collision geometry of its own group, e.g. a static root link).
  int object{-1};
  Isometry3d X_OB{Isometry3d::Identity()};  ///< the body's frame in that object's frame
  Isometry3d X_WB{Isometry3d::Identity()};  ///< the body's frame in W now (pose())
  bool moving{false};  ///< an arm link or a dynamic or kinematic object; static parts never move
};
// --- end shapes for rendering ----------------------------------------------------------------

// --- the world ------------------------------------------------------------------------------

class World {
 public:
  /// Builds everything. @throws WorldError naming the file and the element.
  explicit World(const WorldDescription& description);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // --- configuration time (may allocate, may throw) ---

  [[nodiscard]] int armCount() const noexcept;
  /// The arm whose base link is `base_link`, scoped (e.g. "avatar/right_panda_link0").
  /// @throws WorldError if there is none.
  [[nodiscard]] ArmId arm(std::string_view base_link) const;
  [[nodiscard]] const ArmInfo& armInfo(ArmId arm) const;
  /// A URDF link or object by name. @throws WorldError if unknown.
  [[nodiscard]] BodyId body(std::string_view name) const;
  [[nodiscard]] bool hasBody(std::string_view name) const noexcept;
  /// Mass of everything rigidly beyond the arm's F/T sensor frame [kg] (0 without a sensor).
  [[nodiscard]] double massBeyondSensor(ArmId arm) const;
  /// Registers a device to be called around every step, in the order added.
  void addStepHook(StepHook& hook);
  void removeStepHook(StepHook& hook) noexcept;
  /// Sets joint positions and velocities directly (teleport; tests and scenario set-up).
  void setArmState(ArmId arm, const Vector7d& q, const Vector7d& dq = Vector7d::Zero());
  /// Moves a dynamic object and zeroes its velocity; moves a kinematic one (its velocity over
  /// the next step follows from the displacement). Real-time for valid ids.
  /// @throws WorldError for an id that is not a dynamic or kinematic object.
  void setObjectPose(BodyId object, const Isometry3d& X_WB);
  /// Puts a parked object at X_WB (at rest) and gives it its mass: from the next step on it
  /// is part of the world. Real-time: noexcept, no allocation. Ignored for an unparked id.
  void spawnObject(BodyId object, const Isometry3d& X_WB) noexcept;

  // --- real-time ---

  /// Advances exactly one 1 ms physics step, with the hooks around it.
  void step() noexcept;
  /// Simulated time [ns]: 0 at construction, +kStepNs per step().
  [[nodiscard]] TimeNs time() const noexcept;
  [[nodiscard]] std::uint64_t stepCount() const noexcept;
  [[nodiscard]] const Vector3d& gravity_W() const noexcept;

  /// Joint positions [rad] and velocities [rad/s] after the last step.
  void armJointState(ArmId arm, Vector7d& q, Vector7d& dq) const noexcept;
  /// Joint torque [Nm] the next step applies (replaces, not adds). Cleared by each step.
  void setArmJointTorque(ArmId arm, const Vector7d& tau) noexcept;
  /// Brakes: a velocity motor at zero speed per joint whose torque is bounded by
  /// `max_torque` [Nm] (0 releases). Stays as set until changed.
  void setArmBrakes(ArmId arm, const Vector7d& max_torque) noexcept;
  /// Torque [Nm] the brakes exerted on each joint during the last step.
  void armBrakeTorque(ArmId arm, Vector7d& tau_brake) const noexcept;
  /// Torque [Nm] the drives' velocity limit (a one-sided cap at +-dq_max) exerted during the last
  /// step; nonzero means the joint would have passed dq_max.
  void armVelocityCapTorque(ArmId arm, Vector7d& tau_cap) const noexcept;
  /// Torque [Nm] the joint-limit hard stops exerted during the last step.
  void armLimitTorque(ArmId arm, Vector7d& tau_limit) const noexcept;

  /// X_WL: pose of a URDF link frame or an object's frame in W.
  [[nodiscard]] Isometry3d pose(BodyId body) const noexcept;
  /// Linear velocity [m/s] of the body's frame origin, in W.
  [[nodiscard]] Vector3d velocity(BodyId body) const noexcept;
  /// Angular velocity [rad/s] of the body, in W.
  [[nodiscard]] Vector3d angularVelocity(BodyId body) const noexcept;
  /// Applies `f_W` [N] at the point `p_W` [m] (both in W) on `body` during the next step only.
  /// Static bodies ignore it. Forces add up until the step.
  void applyExternalForce(BodyId body, const Vector3d& f_W, const Vector3d& p_W) noexcept;
  /// Applies the pure moment `m_W` [Nm] (in W) on `body` during the next step only; adds up
  /// with applyExternalForce (the modelled human's hand holds a handle with force and torque).
  void applyExternalTorque(BodyId body, const Vector3d& m_W) noexcept;
  /// Asks for the sensor's wrench to be computed in the next step (the hand's velocities before
  /// and after it, and the contact impulses on it), so only steps on which a sensor samples pay.
  void requestSensorWrench(ArmId arm) noexcept;
  /// Wrench [N, Nm] that the body beyond the arm's F/T sensor (the hand H) exerts on the sensor
  /// during the last step, in W, moment about the sensor frame origin S: Newton-Euler of H,
  ///   F = m g + f_contact + f_ext - m a_c
  ///   M = (c - s) x (m g - m a_c) + m_contact + m_ext - (I alpha + omega x I omega)
  /// with the contact impulses the solver applied to H in that step / dt (normal, friction,
  /// rolling and spinning rows), the forces applyExternalForce put on H, and a_c, alpha the
  /// change of H's COM and angular velocity over the step / dt (Bullet's own link velocities,
  /// so the inertial terms match the impulses exactly). Geometry at the start of the step,
  /// where the solver evaluated the impulses. Zero for an arm without a sensor, or if
  /// requestSensorWrench was not called before that step.
  void sensorWrench_W(ArmId arm, Vector6d& W_F) const noexcept;
  /// The terms behind sensorWrench_W for the last step (diagnostics, tests); all in W, moments
  /// about the sensor frame origin.
  struct SensorWrenchTerms {
    bool valid{false};                    ///< requestSensorWrench was called before the last step
    double mass{0.0};                     ///< of the hand [kg]
    Vector3d com_W{Vector3d::Zero()};     ///< hand COM at the start of the step [m]
    Vector3d sensor_W{Vector3d::Zero()};  ///< sensor frame origin at the start [m]
    Vector3d a_com_W{Vector3d::Zero()};   ///< COM acceleration over the step [m/s^2]
    Vector3d omega_W{Vector3d::Zero()};   ///< angular velocity at the start [rad/s]
    Vector3d alpha_W{Vector3d::Zero()};   ///< angular acceleration over the step [rad/s^2]
    Vector3d f_contact_W{Vector3d::Zero()};   ///< contact impulses on the hand / dt [N]
    Vector3d m_contact_W{Vector3d::Zero()};   ///< their moment about S [Nm]
    Vector3d f_external_W{Vector3d::Zero()};  ///< applyExternalForce on the hand [N]
    Vector3d m_external_W{Vector3d::Zero()};  ///< its moment about S [Nm]
    int contact_rows{0};  ///< solver rows (normal, friction, rolling, spinning) acting on H
  };
  void sensorWrenchTerms(ArmId arm, SensorWrenchTerms& terms) const noexcept;
  /// Number of contact points in the last step (diagnostics, tests).
  [[nodiscard]] int contactCount() const noexcept;

  // --- hands' contact sensing (SimHand): finger pads ---
  /// Registers `body` (kinematic, already in the Bullet world, in kFingerSensorFilterGroup) as
  /// a pad; from the next step on the solver sums what its contact rows apply to it. Uses the
  /// body's userIndex3. Configuration time; the World must outlive the registration.
  PadId registerPad(btRigidBody& body);
  void unregisterPad(PadId pad) noexcept;
  /// The impulse p_W [N s] the contacts applied to the pad during the last step, and its
  /// moment L_W [N m s] about the pad's centre (the body's origin), both in W: normal,
  /// friction and rolling/spinning rows. Real-time.
  void padImpulse(PadId pad, Vector3d& p_W, Vector3d& L_W) const noexcept;
  // --- end hands' contact sensing ---

  /// The Bullet world, for benchmarks that time the bare stepSimulation.
  [[nodiscard]] btMultiBodyDynamicsWorld& bulletWorld() noexcept;

  // --- shapes for rendering (hil/render): read-only ---
  /// Calls `visitor` once per collision primitive in the Bullet world, in the world's order
  /// (arms and static links as built, objects, then shapes others added), at the poses after the
  /// last step.
  void visitShapes(ShapeVisitor& visitor) const;
  /// Calls `visitor` once per contact point of the last step.
  void visitContacts(ContactVisitor& visitor) const;
  /// Sizes `sample` for this world's collision objects and up to `max_contacts` contact points
  /// (more are left out, the sample keeping the strongest first is not worth the sort).
  void preparePoseSample(PoseSample& sample, std::size_t max_contacts = 256) const;
  /// Real-time: fills a prepared sample with the poses and contacts after the last step.
  void samplePoses(PoseSample& sample) const noexcept;
  /// Every named body in body() order with its anchor in a pose sample. Configuration time.
  [[nodiscard]] std::vector<BodyAnchor> bodyAnchors() const;
  // --- end shapes for rendering ---

 private:
  friend class WorldView;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Worlds that share the frame W and nothing else (a world per station), read together as one
/// scene: what a renderer draws. Collision objects are numbered through the worlds in order
/// (ShapeOwner::object, PoseSample::X_WO), contacts listed world after world. A view of one
/// world is that world. Holds pointers: the worlds must outlive the view.
class WorldView {
 public:
  WorldView() = default;
  WorldView(const World& world) : worlds_{&world} {}  // NOLINT(google-explicit-constructor)
  explicit WorldView(std::vector<const World*> worlds) : worlds_(std::move(worlds)) {}

  [[nodiscard]] std::span<const World* const> worlds() const noexcept { return worlds_; }
  /// As World::visitShapes, world after world.
  void visitShapes(ShapeVisitor& visitor) const;
  /// As World::visitContacts, world after world.
  void visitContacts(ContactVisitor& visitor) const;
  /// As World::preparePoseSample, for every world's collision objects and `max_contacts` in all.
  void preparePoseSample(PoseSample& sample, std::size_t max_contacts = 256) const;
  /// Real-time: as World::samplePoses, every world into its range of the sample.
  void samplePoses(PoseSample& sample) const noexcept;
  /// As World::bodyAnchors, world after world, objects numbered through the worlds.
  [[nodiscard]] std::vector<BodyAnchor> bodyAnchors() const;

 private:
  std::vector<const World*> worlds_;
};

}  // namespace hil::sim
