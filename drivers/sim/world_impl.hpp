// World::Impl: what the World's files share (private to hil::sim). The Bullet world and its
// extensions (drivers/sim/bullet/), the table of bodies and arms, and where each part is done:
//   world.cpp        the API, the step, the sensor's Newton-Euler of the hand
//   world_build.cpp  construction: solver settings, world-file objects, spawning, and the
//                    throwaway step that sizes Bullet's arrays for the loop
//   world_urdf.cpp   assemblies from URDF (urdfdom): arms as btMultiBody, static parts
//   world_visit.cpp  shapes and contacts for rendering, the sensors' and pads' readouts
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>

#include "drivers/sim/bullet/compound_pair_algorithm.hpp"
#include "drivers/sim/bullet/dispatch.hpp"
#include "drivers/sim/bullet/joint_constraints.hpp"
#include "drivers/sim/bullet/multibody_world.hpp"
#include "drivers/sim/bullet/sensing_solver.hpp"
#include "drivers/sim/world.hpp"

namespace urdf {
class Geometry;
class Joint;
class Link;
class ModelInterface;
}  // namespace urdf

namespace hil::sim {

struct World::Impl {
  enum class BodyKind { kStatic, kArmLink, kObject };
  struct BodyEntry {
    std::string name;
    BodyKind kind{BodyKind::kStatic};
    int arm{-1};
    int link{-2};                                     ///< multibody link index; -1 the base
    btCollisionObject* object{nullptr};               ///< static or object
    btRigidBody* rigid{nullptr};                      ///< dynamic object
    Isometry3d X_CL{Isometry3d::Identity()};          ///< URDF link frame in the Bullet body frame
    btTransform bt_X_CL{btTransform::getIdentity()};  ///< the same, for pose()
    Isometry3d X_WL_static{Isometry3d::Identity()};
    // Objects: mass properties kept for spawnObject; kinematic while parked or if mass 0.
    double mass{0.0};
    btVector3 inertia{0, 0, 0};
    bool kinematic{false};
    bool parked{false};
  };
  struct ArmEntry {
    ArmInfo info;
    btMultiBody* mb{nullptr};
    int hand_link{-1};  ///< multibody link beyond the sensor, -1 if none
    double mass_beyond_sensor{0.0};
    Isometry3d X_HS{Isometry3d::Identity()};  ///< sensor frame S in the hand's body frame H
    int watch{-1};                            ///< the hand's slot in SensingSolver::watches
    std::array<bullet::Brake*, kArmJoints> brakes{};
    std::array<bullet::HardStop*, kArmJoints> limits{};
    std::array<bullet::VelocityCap*, kArmJoints> caps{};
    std::array<bool, kArmJoints> limit_listed{}, cap_listed{}, brake_listed{};
    bool sensor_wanted{false};  ///< compute the sensor's wrench in the next step
    // Forces applyExternalForce put on the hand: for the next step, and for the last one.
    Vector3d ext_f_next{Vector3d::Zero()}, ext_m_O_next{Vector3d::Zero()};  ///< moment about W's O
    Vector3d ext_f{Vector3d::Zero()}, ext_m_O{Vector3d::Zero()};
    // The hand at the start of the step the sensor asked for.
    Isometry3d X_WH0{Isometry3d::Identity()};
    Vector3d v0_W{Vector3d::Zero()}, w0_W{Vector3d::Zero()};
    Vector6d sensor_W_F{Vector6d::Zero()};
    World::SensorWrenchTerms sensor_terms;
    Vector7d tau_next{Vector7d::Zero()};
    Vector7d brake_max{Vector7d::Zero()};
  };

  static btDefaultCollisionConstructionInfo collisionConstructionInfo() {
    btDefaultCollisionConstructionInfo info;
    // The pool the dispatcher takes collision algorithms from must hold ours too, or each one
    // would come from the heap.
    info.m_customCollisionAlgorithmMaxElementSize = sizeof(bullet::CompoundPairAlgorithm);
    return info;
  }

  WorldDescription desc;
  btDefaultCollisionConfiguration collision_config{collisionConstructionInfo()};
  bullet::CompoundPairAlgorithm::CreateFunc compound_create;  // registered in configureSolver()
  bullet::Dispatcher dispatcher{&collision_config};
  btDbvtBroadphase broadphase;
  bullet::SensingSolver solver;
  bullet::MultiBodyWorld world{&dispatcher, &broadphase, &solver, &collision_config};
  bullet::ArmPairFilter pair_filter;

  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btCollisionObject>> objects;
  std::vector<std::unique_ptr<btMultiBody>> multibodies;
  std::vector<std::unique_ptr<btMultiBodyConstraint>> constraints;
  std::vector<BodyEntry> bodies;
  std::vector<ArmEntry> arms;
  std::vector<StepHook*> hooks;
  TimeNs time{0};
  std::uint64_t steps{0};

  ~Impl() {
    for (auto& c : constraints) world.removeMultiBodyConstraint(c.get());
    for (auto& mb : multibodies) world.removeMultiBody(mb.get());
    for (auto& o : objects) {
      if (auto* rb = btRigidBody::upcast(o.get())) {
        world.removeRigidBody(rb);
      } else {
        world.removeCollisionObject(o.get());
      }
    }
  }

  // --- construction (world_build.cpp) ---

  void configureSolver();
  static void setSurface(btCollisionObject& o, const SurfaceParameters& s);

  /// Sleeping thresholds of a dynamic object [m/s], [rad/s]: an object slower than both for
  /// Bullet's 2 s (gDeactivationTime) goes to sleep, and costs nothing until something wakes it
  /// (contact with an arm link, another object or a kinematic body; a push, a move or a spawn
  /// through World). Far below Bullet's defaults (0.8 m/s, 1 rad/s), which would stop a slow
  /// slide: a resting object jitters at ~1e-5 m/s.
  static constexpr double kSleepLinear = 1e-3;
  static constexpr double kSleepAngular = 1e-2;
  static void allowSleep(btRigidBody& rb);
  /// A static part counts as asleep (as Bullet's own static rigid bodies do), so a sleeping
  /// object resting on it needs no narrowphase; anything awake still collides with it.
  static void staticAsleep(btCollisionObject& o);

  void addBodyName(BodyEntry e, std::string_view src);
  /// A static collision object (a static URDF link, a static world-file object): `shape` at
  /// X_WB, asleep, in the static broadphase group, owned by `objects`.
  btCollisionObject* addStaticObject(btCollisionShape* shape, const Isometry3d& X_WB,
                                     const SurfaceParameters& surface);

  /// A box with a centred through-hole along z: two walls along x (full length in y) and two
  /// between them along y. Its inertia about the centre is the walls' (each a solid box of the
  /// compound's density, moved by the parallel-axis term): Bullet's compound estimate would
  /// take the bounding box's.
  std::unique_ptr<btCollisionShape> holedBox(const ObjectDescription& o, const std::string& where,
                                             std::optional<btVector3>& inertia);
  void addObject(const ObjectDescription& o);

  /// Bullet's solver arrays grow to the most rows they have seen and never shrink. One
  /// throwaway step with every brake engaged and every hard stop active sizes them for the
  /// worst case (all arms in a reflex at their limits), so that a reflex later does not
  /// allocate on the loop. The world's state is put back afterwards; time stays 0.
  static constexpr int kReservedManifolds = 512;
  /// Contact points the solver's row arrays hold without growing, multibody and rigid each.
  static constexpr int kReservedContactPoints = 512;
  static constexpr int kReservedPairs = 512;
  void reservePairs();
  std::vector<std::unique_ptr<btMultiBodyConstraint>> joinIslands();
  std::vector<btPersistentManifold*> addEmptyManifolds();
  void sizeSolverArrays();
  /// Makes an object with mass dynamic (true) or kinematic (false); its mass properties follow.
  void setDynamic(BodyEntry& b, bool dynamic);

  // --- assemblies from URDF (world_urdf.cpp) ---

  struct GroupLink;
  struct Group;
  static void computeGroupInertia(Group& g);
  btCollisionShape* makeShape(const urdf::Geometry& geometry, std::string_view where);
  /// A compound of every collision element of the group, in the body frame C. nullptr if none.
  btCollisionShape* makeGroupShape(const Group& g, const Isometry3d& X_GC, std::string_view src);
  void addAssembly(const AssemblyDescription& a);
  void addStaticLink(const urdf::Link& link, const Isometry3d& X_WL, const AssemblyDescription& a,
                     std::string_view src, const std::string& scope);
  /// Collects `link` and everything rigidly attached to it into `g`. Stops at movable joints
  /// (returned in `movable`) and at the F/T sensor frame (its children go to `beyond_sensor`).
  static void collect(const urdf::ModelInterface& model, const urdf::Link& link,
                      const Isometry3d& X_GL, Group& g, bool in_hand,
                      std::vector<std::pair<const urdf::Joint*, Isometry3d>>& movable,
                      const urdf::Link** sensor_frame, Isometry3d& X_GS);
  void addArm(const urdf::ModelInterface& model, const urdf::Link& base, const Isometry3d& X_WO,
              const AssemblyDescription& a, const std::string& src, const std::string& scope);

  // --- in the class: setListed on every step, syncColliders wherever joints were set ---

  /// Keeps a constraint in Bullet's list only while it can act: the solver visits every
  /// listed constraint several times per step (islands, rows) even when it adds no rows. The
  /// list's capacity was reached at construction (all added), so this never allocates.
  void setListed(btMultiBodyConstraint* c, bool& listed, bool want) {
    if (listed == want) return;
    if (want) {
      world.addMultiBodyConstraint(c);
    } else {
      world.removeMultiBodyConstraint(c);
    }
    listed = want;
  }

  void syncColliders(ArmEntry& arm) {
    btAlignedObjectArray<btQuaternion> world_to_local;
    btAlignedObjectArray<btVector3> local_origin;
    arm.mb->updateCollisionObjectWorldTransforms(world_to_local, local_origin);
  }

  // --- readouts for rendering (world_visit.cpp); `first_object`: this world's first index in
  // a WorldView's numbering ---

  void visitShapes(ShapeVisitor& visitor, int first_object) const;
  [[nodiscard]] std::size_t collisionObjectCount() const noexcept {
    return static_cast<std::size_t>(world.getCollisionObjectArray().size());
  }
  /// Writes the poses and parked flags from X_WO[first_object] on and appends the contacts
  /// after sample.contact_count (as many as fit).
  void samplePoses(PoseSample& sample, std::size_t first_object) const noexcept;

  // --- the step and the lookups (world.cpp, inline there) ---

  /// The hand's COM velocity and angular velocity in W, from Bullet's own link velocities.
  void handVelocity_W(const ArmEntry& arm, const Eigen::Matrix3d& R_WH, Vector3d& v_W,
                      Vector3d& w_W) const noexcept;
  void beginSensorStep(ArmEntry& a) noexcept;
  /// Newton-Euler of the hand over the step just taken (World::sensorWrench_W).
  void endSensorStep(ArmEntry& a) noexcept;
  [[nodiscard]] Isometry3d linkFrame_W(const ArmEntry& arm, int link) const noexcept;
};

}  // namespace hil::sim
