#include "drivers/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <optional>
#include <sstream>
#include <utility>

#include <Eigen/Eigenvalues>
#include <btBulletDynamicsCommon.h>
#include <BulletCollision/CollisionShapes/btShapeHull.h>  // visitShapes (rendering)
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <urdf_parser/urdf_parser.h>

#include "drivers/sim/bullet/compound_pair_algorithm.hpp"
#include "drivers/sim/bullet/convert.hpp"
#include "drivers/sim/bullet/dispatch.hpp"
#include "drivers/sim/bullet/island_join.hpp"
#include "drivers/sim/bullet/joint_constraints.hpp"
#include "drivers/sim/bullet/multibody_world.hpp"
#include "drivers/sim/bullet/sensing_solver.hpp"

namespace hil::sim {

namespace {

using bullet::ArmPairFilter;
using bullet::Brake;
using bullet::CompoundPairAlgorithm;
using bullet::Dispatcher;
using bullet::HardStop;
using bullet::IslandJoin;
using bullet::MultiBodyWorld;
using bullet::SensingSolver;
using bullet::toBt;
using bullet::toBtQuaternion;
using bullet::toEigen;
using bullet::VelocityCap;
using Eigen::Matrix3d;

bool endsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

Isometry3d toIsometry(const urdf::Pose& pose) {
  double qx = 0, qy = 0, qz = 0, qw = 1;
  pose.rotation.getQuaternion(qx, qy, qz, qw);
  Isometry3d X = Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
  X.translation() = Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

/// One URDF link inside a rigid group, and its pose in the group's frame G.
struct GroupLink {
  const urdf::Link* link;
  Isometry3d X_GL;
};

/// Links rigidly joined (fixed joints) that become one Bullet body.
struct Group {
  std::vector<GroupLink> links;
  double mass{0.0};
  Isometry3d X_GC{Isometry3d::Identity()};  ///< COM principal frame C in the group frame G
  Vector3d principal_inertia{Vector3d::Zero()};  ///< about C, along C's axes [kg m^2]
};

/// Sums the links' inertias into G and diagonalises the tensor about the COM: btMultiBody takes
/// a diagonal inertia in the body's own frame, so the body frame is put there.
void computeGroupInertia(Group& g) {
  double m = 0.0;
  Vector3d mc = Vector3d::Zero();
  for (const GroupLink& gl : g.links) {
    const auto& in = gl.link->inertial;
    if (!in) continue;
    const Vector3d c_G = gl.X_GL * toIsometry(in->origin).translation();
    m += in->mass;
    mc += in->mass * c_G;
  }
  g.mass = m;
  if (m <= 0.0) return;
  const Vector3d com = mc / m;
  Matrix3d I = Matrix3d::Zero();
  for (const GroupLink& gl : g.links) {
    const auto& in = gl.link->inertial;
    if (!in) continue;
    const Isometry3d X_GI = gl.X_GL * toIsometry(in->origin);
    Matrix3d I_I;
    I_I << in->ixx, in->ixy, in->ixz, in->ixy, in->iyy, in->iyz, in->ixz, in->iyz, in->izz;
    const Vector3d d = X_GI.translation() - com;
    I += X_GI.linear() * I_I * X_GI.linear().transpose() +
         in->mass * (d.squaredNorm() * Matrix3d::Identity() - d * d.transpose());
  }
  const Eigen::SelfAdjointEigenSolver<Matrix3d> eig(I);
  Matrix3d V = eig.eigenvectors();
  if (V.determinant() < 0.0) V.col(2) = -V.col(2);  // a rotation, not a reflection
  g.X_GC = Isometry3d::Identity();
  g.X_GC.linear() = V;
  g.X_GC.translation() = com;
  // Floor tiny principal moments: a point mass would make the articulated inertia singular.
  g.principal_inertia = eig.eigenvalues().cwiseMax(1e-7);
}

}  // namespace

Vector7d pandaReadyPose() noexcept {
  constexpr double pi = std::numbers::pi;
  Vector7d q;
  q << 0.0, -pi / 4, 0.0, -3 * pi / 4, 0.0, pi / 2, pi / 4;
  return q;
}

// ---------------------------------------------------------------------------------------------

struct World::Impl {
  enum class BodyKind { kStatic, kArmLink, kObject };
  struct BodyEntry {
    std::string name;
    BodyKind kind{BodyKind::kStatic};
    int arm{-1};
    int link{-2};  ///< multibody link index; -1 the base
    btCollisionObject* object{nullptr};  ///< static or object
    btRigidBody* rigid{nullptr};         ///< dynamic object
    Isometry3d X_CL{Isometry3d::Identity()};  ///< URDF link frame in the Bullet body frame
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
    std::array<Brake*, kArmJoints> brakes{};
    std::array<HardStop*, kArmJoints> limits{};
    std::array<VelocityCap*, kArmJoints> caps{};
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
    info.m_customCollisionAlgorithmMaxElementSize = sizeof(CompoundPairAlgorithm);
    return info;
  }

  WorldDescription desc;
  btDefaultCollisionConfiguration collision_config{collisionConstructionInfo()};
  CompoundPairAlgorithm::CreateFunc compound_create;  // registered in configureSolver()
  Dispatcher dispatcher{&collision_config};
  btDbvtBroadphase broadphase;
  SensingSolver solver;
  MultiBodyWorld world{&dispatcher, &broadphase, &solver, &collision_config};
  ArmPairFilter pair_filter;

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

  void configureSolver() {
    btContactSolverInfo& info = world.getSolverInfo();
    const SolverParameters& p = desc.solver;
    info.m_timeStep = kStepS;
    info.m_numIterations = p.iterations;
    info.m_erp = p.erp;
    info.m_erp2 = p.contact_erp;
    info.m_frictionERP = p.friction_erp;
    info.m_globalCfm = p.cfm;
    info.m_splitImpulse = p.split_impulse ? 1 : 0;
    info.m_splitImpulsePenetrationThreshold = p.split_impulse_penetration_threshold;
    world.setGravity(toBt(desc.gravity_W));
    world.getPairCache()->setOverlapFilterCallback(&pair_filter);
    for (int t = 0; t < MAX_BROADPHASE_COLLISION_TYPES; ++t) {
      dispatcher.registerCollisionCreateFunc(COMPOUND_SHAPE_PROXYTYPE, t, &compound_create);
      dispatcher.registerCollisionCreateFunc(t, COMPOUND_SHAPE_PROXYTYPE, &compound_create);
    }
    // Pair order: btHashedOverlappingPairCache hashes proxies by their unique ids, which follow
    // the insertion order, so the processing order is the same in every run without
    // m_deterministicOverlappingPairs (whose per-step sort copies the pairs into a fresh array,
    // i.e. allocates every step).
    world.getDispatchInfo().m_deterministicOverlappingPairs = false;
  }

  btCollisionShape* makeShape(const urdf::Geometry& geometry, std::string_view where) {
    std::unique_ptr<btCollisionShape> shape;
    switch (geometry.type) {
      case urdf::Geometry::BOX: {
        const auto& b = static_cast<const urdf::Box&>(geometry);
        shape = std::make_unique<btBoxShape>(btVector3(b.dim.x / 2, b.dim.y / 2, b.dim.z / 2));
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& c = static_cast<const urdf::Cylinder&>(geometry);
        shape = std::make_unique<btCylinderShapeZ>(btVector3(c.radius, c.radius, c.length / 2));
        break;
      }
      case urdf::Geometry::SPHERE: {
        const auto& s = static_cast<const urdf::Sphere&>(geometry);
        shape = std::make_unique<btSphereShape>(s.radius);
        break;
      }
      default:
        throw WorldError(std::string(where) + ": only box, cylinder and sphere collisions are "
                                              "simulated (meshes are not)");
    }
    shape->setMargin(desc.solver.collision_margin);
    shapes.push_back(std::move(shape));
    return shapes.back().get();
  }

  /// A compound of every collision element of the group, in the body frame C. nullptr if none.
  btCollisionShape* makeGroupShape(const Group& g, const Isometry3d& X_GC, std::string_view src) {
    auto compound = std::make_unique<btCompoundShape>(false);
    const Isometry3d X_CG = X_GC.inverse();
    for (const GroupLink& gl : g.links) {
      for (const auto& col : gl.link->collision_array) {
        if (!col || !col->geometry) continue;
        btCollisionShape* child = makeShape(*col->geometry, std::string(src) + ": link '" +
                                                                gl.link->name + "'");
        compound->addChildShape(toBt(X_CG * gl.X_GL * toIsometry(col->origin)), child);
      }
    }
    if (compound->getNumChildShapes() == 0) return nullptr;
    compound->setMargin(desc.solver.collision_margin);
    shapes.push_back(std::move(compound));
    return shapes.back().get();
  }

  static void setSurface(btCollisionObject& o, const SurfaceParameters& s) {
    o.setFriction(s.friction);
    o.setRestitution(s.restitution);
    o.setRollingFriction(s.rolling_friction);
    o.setSpinningFriction(s.spinning_friction);
    if (s.contact_stiffness > 0.0) o.setContactStiffnessAndDamping(s.contact_stiffness, s.contact_damping);
    // Arm links and kinematic bodies never sleep (a multibody whose base collider slept would
    // stop being simulated; a kinematic body is moved by us). Static parts and dynamic objects
    // are set apart below (allowSleep, staticAsleep).
    o.setActivationState(DISABLE_DEACTIVATION);
  }

  /// Sleeping thresholds of a dynamic object [m/s], [rad/s]: an object slower than both for
  /// Bullet's 2 s (gDeactivationTime) goes to sleep, and costs nothing until something wakes it
  /// (contact with an arm link, another object or a kinematic body; a push, a move or a spawn
  /// through World). Far below Bullet's defaults (0.8 m/s, 1 rad/s), which would stop a slow
  /// slide: a resting object jitters at ~1e-5 m/s.
  static constexpr double kSleepLinear = 1e-3;
  static constexpr double kSleepAngular = 1e-2;
  static void allowSleep(btRigidBody& rb) {
    rb.setSleepingThresholds(kSleepLinear, kSleepAngular);
    rb.setDeactivationTime(0.0);
    rb.forceActivationState(ACTIVE_TAG);
  }
  /// A static part counts as asleep (as Bullet's own static rigid bodies do), so a sleeping
  /// object resting on it needs no narrowphase; anything awake still collides with it.
  static void staticAsleep(btCollisionObject& o) { o.forceActivationState(ISLAND_SLEEPING); }

  void addBodyName(BodyEntry e, std::string_view src) {
    for (const BodyEntry& b : bodies) {
      if (b.name == e.name) {
        throw WorldError(std::string(src) + ": body name '" + e.name +
                         "' is used twice (give assemblies distinct prefixes)");
      }
    }
    bodies.push_back(std::move(e));
  }

  // --- assemblies ---

  void addAssembly(const AssemblyDescription& a) {
    const std::string& src = a.urdf_path;
    const std::string scope = a.name.empty() ? std::string() : a.name + "/";
    std::ifstream in(a.urdf_path);
    if (!in) throw WorldError(src + ": cannot open URDF");
    std::stringstream text;
    text << in.rdbuf();
    urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(text.str());
    if (!model) throw WorldError(src + ": malformed URDF");
    const urdf::Link* root = model->getRoot().get();
    if (!root) throw WorldError(src + ": URDF has no root link");

    // Poses of every link in W at zero joint positions, following joints from the root.
    std::vector<const urdf::Link*> arm_bases;
    std::vector<std::pair<const urdf::Link*, Isometry3d>> static_links;
    struct Walk {
      const urdf::Link* link;
      Isometry3d X_WL;
    };
    std::vector<Walk> stack{{root, a.X_WR}};
    while (!stack.empty()) {
      const Walk w = stack.back();
      stack.pop_back();
      if (endsWith(w.link->name, "panda_link0")) {
        arm_bases.push_back(w.link);
        addArm(*model, *w.link, w.X_WL, a, src, scope);
        continue;  // the arm's subtree belongs to the arm
      }
      static_links.emplace_back(w.link, w.X_WL);
      for (const auto& j : w.link->child_joints) {
        if (j->type != urdf::Joint::FIXED) {
          throw WorldError(src + ": joint '" + j->name +
                           "' moves but is not part of an arm; only fixed joints may connect "
                           "the static parts of an assembly");
        }
        const urdf::Link* child = model->getLink(j->child_link_name).get();
        stack.push_back({child, w.X_WL * toIsometry(j->parent_to_joint_origin_transform)});
      }
    }
    if (arm_bases.empty()) throw WorldError(src + ": no '*panda_link0' link, so no arm");
    for (const auto& [link, X_WL] : static_links) addStaticLink(*link, X_WL, a, src, scope);
  }

  void addStaticLink(const urdf::Link& link, const Isometry3d& X_WL, const AssemblyDescription& a,
                     std::string_view src, const std::string& scope) {
    Group g;
    g.links.push_back({&link, Isometry3d::Identity()});
    BodyEntry e;
    e.name = scope + link.name;
    e.kind = BodyKind::kStatic;
    e.X_WL_static = X_WL;
    if (btCollisionShape* shape = makeGroupShape(g, Isometry3d::Identity(), src)) {
      auto o = std::make_unique<btCollisionObject>();
      o->setCollisionShape(shape);
      o->setWorldTransform(toBt(X_WL));
      o->setCollisionFlags(o->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
      setSurface(*o, a.surface);
      staticAsleep(*o);
      world.addCollisionObject(o.get(), btBroadphaseProxy::StaticFilter,
                               btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
      e.object = o.get();
      objects.push_back(std::move(o));
    }
    addBodyName(std::move(e), src);
  }

  /// Collects `link` and everything rigidly attached to it into `g`. Stops at movable joints
  /// (returned in `movable`) and at the F/T sensor frame (its children go to `beyond_sensor`).
  static void collect(const urdf::ModelInterface& model, const urdf::Link& link,
                      const Isometry3d& X_GL, Group& g, bool in_hand,
                      std::vector<std::pair<const urdf::Joint*, Isometry3d>>& movable,
                      const urdf::Link** sensor_frame, Isometry3d& X_GS) {
    g.links.push_back({&link, X_GL});
    const bool is_sensor = !in_hand && endsWith(link.name, "ft_sensor_frame");
    if (is_sensor) {
      *sensor_frame = &link;
      X_GS = X_GL;
      return;  // the subtree beyond the sensor is the hand; the caller collects it
    }
    for (const auto& j : link.child_joints) {
      const urdf::Link* child = model.getLink(j->child_link_name).get();
      const Isometry3d X_GJ = X_GL * toIsometry(j->parent_to_joint_origin_transform);
      // Beyond the sensor every joint is taken as fixed: the hands here are rigid stand-ins.
      if (!in_hand && j->type != urdf::Joint::FIXED) {
        movable.emplace_back(j.get(), X_GJ);
        continue;
      }
      collect(model, *child, X_GJ, g, in_hand, movable, sensor_frame, X_GS);
    }
  }

  void addArm(const urdf::ModelInterface& model, const urdf::Link& base, const Isometry3d& X_WO,
              const AssemblyDescription& a, const std::string& src, const std::string& scope) {
    ArmEntry arm;
    ArmInfo& info = arm.info;
    info.scope = scope;
    info.prefix = base.name.substr(0, base.name.size() - std::string_view("panda_link0").size());
    info.base_link = base.name;
    info.urdf_path = a.urdf_path;
    info.X_WO = X_WO;

    // Groups: 0 the base, 1..7 the moving links, then the hand beyond the sensor.
    std::vector<Group> groups(1);
    std::vector<const urdf::Joint*> joints;
    std::vector<Isometry3d> X_GpJ;  // joint frame in the parent group's frame
    const urdf::Link* sensor_frame = nullptr;
    Isometry3d X_GS = Isometry3d::Identity();  // sensor frame in its group (the last one)
    int sensor_group = -1;
    const urdf::Link* current = &base;
    for (int gi = 0;; ++gi) {
      std::vector<std::pair<const urdf::Joint*, Isometry3d>> movable;
      const urdf::Link* sf = nullptr;
      Isometry3d X_S = Isometry3d::Identity();
      collect(model, *current, Isometry3d::Identity(), groups[static_cast<std::size_t>(gi)],
              false, movable, &sf, X_S);
      if (sf) {
        sensor_frame = sf;
        X_GS = X_S;
        sensor_group = gi;
      }
      if (movable.empty()) break;
      if (movable.size() > 1) {
        throw WorldError(src + ": link '" + current->name + "' (arm '" + base.name +
                         "') has more than one moving child joint; an arm is a chain");
      }
      const urdf::Joint* j = movable.front().first;
      if (j->type != urdf::Joint::REVOLUTE) {
        throw WorldError(src + ": joint '" + j->name + "' of arm '" + base.name +
                         "' is not revolute");
      }
      joints.push_back(j);
      X_GpJ.push_back(movable.front().second);
      current = model.getLink(j->child_link_name).get();
      groups.emplace_back();
    }
    if (joints.size() != static_cast<std::size_t>(kArmJoints)) {
      throw WorldError(src + ": arm '" + base.name + "' has " + std::to_string(joints.size()) +
                       " revolute joints, expected 7");
    }
    if (sensor_frame && sensor_group != kArmJoints) {
      throw WorldError(src + ": '" + sensor_frame->name + "' must sit beyond the last joint");
    }
    Group hand;
    if (sensor_frame) {
      std::vector<std::pair<const urdf::Joint*, Isometry3d>> unused;
      const urdf::Link* none = nullptr;
      Isometry3d ignored;
      for (const auto& j : sensor_frame->child_joints) {
        collect(model, *model.getLink(j->child_link_name),
                toIsometry(j->parent_to_joint_origin_transform), hand, true, unused, &none,
                ignored);
      }
      computeGroupInertia(hand);
      if (hand.mass <= 0.0) hand.links.clear();  // nothing with mass beyond the sensor
      info.ft_sensor_frame = sensor_frame->name;
      arm.mass_beyond_sensor = hand.mass;
    }
    for (int i = 0; i < kArmJoints; ++i) {
      const urdf::Joint& j = *joints[static_cast<std::size_t>(i)];
      info.joint_names[static_cast<std::size_t>(i)] = j.name;
      if (!j.limits) throw WorldError(src + ": joint '" + j.name + "' has no <limit>");
      info.q_min[i] = j.limits->lower;
      info.q_max[i] = j.limits->upper;
      info.dq_max[i] = j.limits->velocity;
      info.tau_max[i] = j.limits->effort;
      info.damping[i] = j.dynamics ? j.dynamics->damping : 0.0;
    }
    const std::string flange = info.prefix + "panda_link8";
    info.flange_link = flange;
    info.ee_link = info.prefix + "hand_frame";
    bool has_flange = false, has_ee = false;
    for (const Group& g : groups) {
      for (const GroupLink& gl : g.links) {
        has_flange = has_flange || gl.link->name == flange;
        has_ee = has_ee || gl.link->name == info.ee_link;
      }
    }
    for (const GroupLink& gl : hand.links) has_ee = has_ee || gl.link->name == info.ee_link;
    if (!has_flange) info.flange_link = joints.back()->child_link_name;
    if (!has_ee) info.ee_link = info.flange_link;

    for (std::size_t i = 1; i < groups.size(); ++i) {
      computeGroupInertia(groups[i]);
      if (groups[i].mass <= 0.0) {
        throw WorldError(src + ": link '" + groups[i].links.front().link->name +
                         "' has no mass; a moving link of an arm needs an <inertial>");
      }
    }

    // The multibody: base frame = link0 frame (fixed, so its inertia never matters).
    const bool with_hand = !hand.links.empty();
    const int n_links = kArmJoints + (with_hand ? 1 : 0);
    auto mb = std::make_unique<btMultiBody>(n_links, 1.0, btVector3(1, 1, 1), true, false);
    mb->setBaseWorldTransform(toBt(X_WO));
    const auto X_GC = [&](std::size_t gi) -> const Isometry3d& { return groups[gi].X_GC; };
    for (int i = 0; i < kArmJoints; ++i) {
      const auto gi = static_cast<std::size_t>(i + 1);
      const Isometry3d& X_GpCp = i == 0 ? Isometry3d::Identity() : X_GC(gi - 1);
      const Isometry3d& X_GpJ_i = X_GpJ[static_cast<std::size_t>(i)];  // child frame G at q = 0
      const Isometry3d& X_GC_i = X_GC(gi);
      const Matrix3d R_CCp = X_GC_i.linear().transpose() * X_GpJ_i.linear().transpose() *
                             X_GpCp.linear();
      const urdf::Vector3& ax = joints[static_cast<std::size_t>(i)]->axis;
      const Vector3d axis_C = X_GC_i.linear().transpose() * Vector3d(ax.x, ax.y, ax.z).normalized();
      const Vector3d e_Cp = X_GpCp.inverse() * X_GpJ_i.translation();  // parent COM -> pivot
      const Vector3d d_C = X_GC_i.linear().transpose() * X_GC_i.translation();  // pivot -> COM
      mb->setupRevolute(i, groups[gi].mass, toBt(groups[gi].principal_inertia), i - 1,
                        toBtQuaternion(R_CCp), toBt(axis_C), toBt(e_Cp), toBt(d_C), true);
      mb->getLink(i).m_jointLowerLimit = info.q_min[i];
      mb->getLink(i).m_jointUpperLimit = info.q_max[i];
    }
    if (with_hand) {
      // The sensor as a fixed joint whose pivot is the sensor frame. Its reaction is not read
      // from Bullet (btMultiBodyJointFeedback is wrong under joint torques and motion in 3.24,
      // bullet3 #2966/#4451); sensorWrench_W balances the hand itself.
      const Isometry3d& X_GpCp = X_GC(kArmJoints);
      const Matrix3d R_CCp =
          hand.X_GC.linear().transpose() * X_GS.linear().transpose() * X_GpCp.linear();
      const Vector3d e_Cp = X_GpCp.inverse() * X_GS.translation();
      const Vector3d d_C = hand.X_GC.linear().transpose() * hand.X_GC.translation();
      mb->setupFixed(kArmJoints, hand.mass, toBt(hand.principal_inertia), kArmJoints - 1,
                     toBtQuaternion(R_CCp), toBt(e_Cp), toBt(d_C), true);
      arm.X_HS = hand.X_GC.inverse();  // the hand group's frame G is the sensor frame S
    }
    mb->finalizeMultiDof();
    // No artificial damping: the controller's model has none, so any would show as tau_ext.
    mb->setLinearDamping(0.0);
    mb->setAngularDamping(0.0);
    mb->setCanSleep(false);
    mb->setHasSelfCollision(desc.solver.self_collision);
    mb->setUseGyroTerm(true);

    const int arm_index = static_cast<int>(arms.size());
    world.addMultiBody(mb.get());

    // Colliders and names. Base: static (never pairs with the static torso it is bolted to).
    auto addCollider = [&](const Group& g, const Isometry3d& X_GCg, int link) {
      btCollisionShape* shape = makeGroupShape(g, X_GCg, src);
      if (!shape) return;
      auto col = std::make_unique<btMultiBodyLinkCollider>(mb.get(), link);
      col->setCollisionShape(shape);
      setSurface(*col, a.surface);
      if (link < 0) {
        col->setWorldTransform(toBt(X_WO));
        col->setCollisionFlags(col->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
        world.addCollisionObject(col.get(), btBroadphaseProxy::StaticFilter,
                                 btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
        mb->setBaseCollider(col.get());
      } else {
        world.addCollisionObject(col.get(), btBroadphaseProxy::DefaultFilter,
                                 btBroadphaseProxy::AllFilter);
        mb->getLink(link).m_collider = col.get();
      }
      objects.push_back(std::move(col));
    };
    addCollider(groups[0], Isometry3d::Identity(), -1);
    for (int i = 0; i < kArmJoints; ++i) {
      addCollider(groups[static_cast<std::size_t>(i + 1)], X_GC(static_cast<std::size_t>(i + 1)),
                  i);
    }
    if (with_hand) addCollider(hand, hand.X_GC, kArmJoints);
    auto addNames = [&](const Group& g, const Isometry3d& X_GCg, int link) {
      for (const GroupLink& gl : g.links) {
        BodyEntry e;
        e.name = scope + gl.link->name;
        e.kind = BodyKind::kArmLink;
        e.arm = arm_index;
        e.link = link;
        e.X_CL = X_GCg.inverse() * gl.X_GL;
        e.bt_X_CL = toBt(e.X_CL);
        addBodyName(std::move(e), src);
      }
    };
    addNames(groups[0], Isometry3d::Identity(), -1);
    for (int i = 0; i < kArmJoints; ++i) {
      addNames(groups[static_cast<std::size_t>(i + 1)], X_GC(static_cast<std::size_t>(i + 1)), i);
    }
    if (with_hand) addNames(hand, hand.X_GC, kArmJoints);
    arm.hand_link = with_hand ? kArmJoints : -1;
    if (with_hand) {
      arm.watch = static_cast<int>(solver.watches.size());
      solver.watches.push_back({mb.get(), kArmJoints});
    }

    // Hard stops and brakes.
    for (int i = 0; i < kArmJoints; ++i) {
      auto limit = std::make_unique<HardStop>(mb.get(), i, info.q_min[i], info.q_max[i]);
      // A hard stop must hold whatever the motors do: bounded only far above tau_max * dt.
      limit->setMaxAppliedImpulse(1e3);
      world.addMultiBodyConstraint(limit.get());
      arm.limits[static_cast<std::size_t>(i)] = limit.get();
      arm.limit_listed[static_cast<std::size_t>(i)] = true;
      constraints.push_back(std::move(limit));
      auto cap = std::make_unique<VelocityCap>(mb.get(), i, info.dq_max[i],
                                               2.0 * info.tau_max[i] * kStepS);
      world.addMultiBodyConstraint(cap.get());
      arm.caps[static_cast<std::size_t>(i)] = cap.get();
      arm.cap_listed[static_cast<std::size_t>(i)] = true;
      constraints.push_back(std::move(cap));
      auto brake = std::make_unique<Brake>(mb.get(), i, 0.0, 0.0);
      world.addMultiBodyConstraint(brake.get());
      arm.brakes[static_cast<std::size_t>(i)] = brake.get();
      arm.brake_listed[static_cast<std::size_t>(i)] = true;
      constraints.push_back(std::move(brake));
    }

    // Initial joint positions.
    Vector7d q0 = pandaReadyPose();
    for (const auto& [prefix, q] : a.initial_q) {
      if (prefix == info.prefix) q0 = q;
    }
    for (int i = 0; i < kArmJoints; ++i) {
      mb->setJointPos(i, std::clamp(q0[i], info.q_min[i], info.q_max[i]));
      mb->setJointVel(i, 0.0);
    }
    arm.mb = mb.get();
    multibodies.push_back(std::move(mb));
    arms.push_back(std::move(arm));
    syncColliders(arms.back());
  }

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

  // --- objects ---

  /// A box with a centred through-hole along z: two walls along x (full length in y) and two
  /// between them along y. Its inertia about the centre is the walls' (each a solid box of the
  /// compound's density, moved by the parallel-axis term): Bullet's compound estimate would
  /// take the bounding box's.
  std::unique_ptr<btCollisionShape> holedBox(const ObjectDescription& o, const std::string& where,
                                             std::optional<btVector3>& inertia) {
    const Vector3d& s = o.size;
    const double hx = o.hole.x(), hy = o.hole.y();
    if (!(hx > 0.0 && hy > 0.0 && hx < s.x() && hy < s.y())) {
      throw WorldError(where + ": the hole must be positive and smaller than the box in x and y");
    }
    struct Wall {
      Vector3d size, centre;
    };
    const double wx = 0.5 * (s.x() - hx), wy = 0.5 * (s.y() - hy);
    const std::array<Wall, 4> walls{{
        {{wx, s.y(), s.z()}, {+0.5 * (hx + wx), 0, 0}},
        {{wx, s.y(), s.z()}, {-0.5 * (hx + wx), 0, 0}},
        {{hx, wy, s.z()}, {0, +0.5 * (hy + wy), 0}},
        {{hx, wy, s.z()}, {0, -0.5 * (hy + wy), 0}},
    }};
    auto compound = std::make_unique<btCompoundShape>(true, 4);
    const double volume = s.prod() - hx * hy * s.z();
    Vector3d I = Vector3d::Zero();
    for (const Wall& w : walls) {
      auto child = std::make_unique<btBoxShape>(toBt(Vector3d(w.size / 2)));
      child->setMargin(desc.solver.collision_margin);
      btTransform X;
      X.setIdentity();
      X.setOrigin(toBt(w.centre));
      compound->addChildShape(X, child.get());
      shapes.push_back(std::move(child));
      const double m = o.mass * w.size.prod() / volume;
      const Vector3d& a = w.size;
      const Vector3d& c = w.centre;
      I.x() += m / 12.0 * (a.y() * a.y() + a.z() * a.z()) + m * (c.y() * c.y() + c.z() * c.z());
      I.y() += m / 12.0 * (a.x() * a.x() + a.z() * a.z()) + m * (c.x() * c.x() + c.z() * c.z());
      I.z() += m / 12.0 * (a.x() * a.x() + a.y() * a.y()) + m * (c.x() * c.x() + c.y() * c.y());
    }
    inertia = toBt(I);
    return compound;
  }

  void addObject(const ObjectDescription& o) {
    const std::string where = desc.source + ": object '" + o.name + "'";
    std::unique_ptr<btCollisionShape> shape;
    std::optional<btVector3> inertia_of_walls;  // [kg m^2] a holed box's, worked out exactly
    switch (o.shape) {
      case ShapeKind::kBox:
        if (o.hole.x() > 0.0 || o.hole.y() > 0.0) {
          shape = holedBox(o, where, inertia_of_walls);
        } else {
          shape = std::make_unique<btBoxShape>(toBt(Vector3d(o.size / 2)));
        }
        break;
      case ShapeKind::kCylinder:
        shape = std::make_unique<btCylinderShapeZ>(btVector3(o.size.x(), o.size.x(), o.size.y() / 2));
        break;
      case ShapeKind::kSphere:
        shape = std::make_unique<btSphereShape>(o.size.x());
        break;
    }
    shape->setMargin(desc.solver.collision_margin);
    BodyEntry e;
    e.name = o.name;
    const bool movable = o.mass > 0.0 || o.kinematic || o.parked;
    e.kind = movable ? BodyKind::kObject : BodyKind::kStatic;
    e.X_WL_static = o.X_WB;
    if (movable) {
      btVector3 inertia(0, 0, 0);
      if (o.mass > 0.0) shape->calculateLocalInertia(o.mass, inertia);
      if (o.mass > 0.0 && inertia_of_walls) inertia = *inertia_of_walls;
      e.mass = o.mass;
      e.inertia = inertia;
      e.parked = o.parked;
      e.kinematic = o.mass <= 0.0 || o.parked;
      // A parked object waits kinematic (mass 0) far below the floor, each at its own spot.
      Isometry3d X_WB0 = o.X_WB;
      if (o.parked) {
        X_WB0 = Isometry3d::Identity();
        X_WB0.translation() = Vector3d(1000.0 + 10.0 * static_cast<double>(bodies.size()), 0, -100);
      }
      // A parked object that will turn dynamic gets its mass now: Bullet files a body built
      // with mass 0 as static (CF_STATIC_OBJECT) and leaves it out of the list of bodies it
      // integrates for good, so a spawned object built massless would never move (its velocity
      // would grow under contacts without ever reaching its pose). Kinematic while parked, the
      // mass is idle: Bullet neither integrates nor applies gravity to a kinematic body, and
      // nothing touches it down there.
      const bool has_mass = o.mass > 0.0 && (!e.kinematic || o.parked);
      btRigidBody::btRigidBodyConstructionInfo ci(has_mass ? o.mass : 0.0, nullptr, shape.get(),
                                                  has_mass ? inertia : btVector3(0, 0, 0));
      ci.m_startWorldTransform = toBt(X_WB0);
      ci.m_linearDamping = 0.0;
      ci.m_angularDamping = 0.0;
      auto rb = std::make_unique<btRigidBody>(ci);
      if (e.kinematic) {
        rb->setCollisionFlags(rb->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
      }
      setSurface(*rb, o.surface);
      if (!e.kinematic) allowSleep(*rb);
      if (o.parked && o.mass > 0.0) {
        // Will turn dynamic: give it a dynamic body's filter now (Bullet picks the static one
        // for a kinematic body), so that once spawned it rests on the table.
        world.addRigidBody(rb.get(), btBroadphaseProxy::DefaultFilter,
                           btBroadphaseProxy::AllFilter);
      } else {
        world.addRigidBody(rb.get());
      }
      e.rigid = rb.get();
      e.object = rb.get();
      objects.push_back(std::move(rb));
    } else {
      auto co = std::make_unique<btCollisionObject>();
      co->setCollisionShape(shape.get());
      co->setWorldTransform(toBt(o.X_WB));
      co->setCollisionFlags(co->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
      setSurface(*co, o.surface);
      staticAsleep(*co);
      world.addCollisionObject(co.get(), btBroadphaseProxy::StaticFilter,
                               btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
      e.object = co.get();
      objects.push_back(std::move(co));
    }
    shapes.push_back(std::move(shape));
    addBodyName(std::move(e), where);
  }

  /// Bullet's solver arrays grow to the most rows they have seen and never shrink. One
  /// throwaway step with every brake engaged and every hard stop active sizes them for the
  /// worst case (all arms in a reflex at their limits), so that a reflex later does not
  /// allocate on the loop. The world's state is put back afterwards; time stays 0.
  static constexpr int kReservedManifolds = 512;
  /// Contact points the solver's row arrays hold without growing, multibody and rigid each.
  static constexpr int kReservedContactPoints = 512;
  static constexpr int kReservedPairs = 512;

  /// The overlapping-pair cache grows (array and hash table) to the most pairs it ever held.
  /// Adding kReservedPairs more pairs than it has and removing them again, last first, sizes it
  /// without touching the pairs it holds or their order (the order the narrowphase runs in).
  void reservePairs() {
    btOverlappingPairCache* cache = world.getPairCache();
    const btCollisionObjectArray& all = world.getCollisionObjectArray();
    std::vector<std::pair<btBroadphaseProxy*, btBroadphaseProxy*>> added;
    for (int i = 0; i < all.size() && static_cast<int>(added.size()) < kReservedPairs; ++i) {
      for (int j = i + 1; j < all.size() && static_cast<int>(added.size()) < kReservedPairs;
           ++j) {
        btBroadphaseProxy* p0 = all[i]->getBroadphaseHandle();
        btBroadphaseProxy* p1 = all[j]->getBroadphaseHandle();
        if (!p0 || !p1 || cache->findPair(p0, p1) || !cache->needsBroadphaseCollision(p0, p1)) {
          continue;
        }
        if (cache->addOverlappingPair(p0, p1)) added.emplace_back(p0, p1);
      }
    }
    for (auto it = added.rbegin(); it != added.rend(); ++it) {
      cache->removeOverlappingPair(it->first, it->second, &dispatcher);
    }
  }

  /// The island manager's list of an island's bodies grows to the biggest island there ever was
  /// (an arm touching an object, two arms touching each other). Constraints without rows that
  /// join every arm and every dynamic object make one island of them all for the throwaway
  /// step; the caller removes them after it, last first.
  std::vector<std::unique_ptr<btMultiBodyConstraint>> joinIslands() {
    std::vector<std::unique_ptr<btMultiBodyConstraint>> joins;
    // The joins are multibody constraints and need an arm; a world of objects only (tests,
    // tools) keeps Bullet's growing arrays: no loop runs allocation-free over such a world.
    if (arms.empty()) return joins;
    std::vector<const btCollisionObject*> members;
    for (const ArmEntry& a : arms) {
      if (a.mb->getNumLinks() > 0 && a.mb->getLink(0).m_collider) {
        members.push_back(a.mb->getLink(0).m_collider);
      }
    }
    for (const BodyEntry& b : bodies) {
      if (b.rigid && b.mass > 0.0) members.push_back(b.rigid);  // parked ones are dynamic now
    }
    for (std::size_t i = 1; i < members.size(); ++i) {
      joins.push_back(std::make_unique<IslandJoin>(arms[0].mb, *members[0], *members[i]));
      world.addMultiBodyConstraint(joins.back().get());
    }
    return joins;
  }

  /// Empty manifolds for the throwaway step only (no contact, no rows). The lists of manifolds
  /// (the dispatcher's, the island manager's, the island callback's) only grow, to the most
  /// manifolds there ever were, and a link pair coming near makes a new one: these take them to
  /// kReservedManifolds in that step. The caller releases them after it.
  std::vector<btPersistentManifold*> addEmptyManifolds() {
    std::vector<btPersistentManifold*> out;
    if (arms.empty() || arms[0].mb->getNumLinks() < 2) return out;
    btCollisionObject* a = arms[0].mb->getLink(0).m_collider;
    btCollisionObject* b = arms[0].mb->getLink(1).m_collider;
    if (!a || !b) return out;
    for (int k = 0; k < kReservedManifolds; ++k) out.push_back(dispatcher.getNewManifold(a, b));
    return out;
  }

  void sizeSolverArrays() {
    struct Saved {
      std::array<double, kArmJoints> q, dq;
    };
    std::vector<Saved> saved(arms.size());
    for (std::size_t a = 0; a < arms.size(); ++a) {
      for (int i = 0; i < kArmJoints; ++i) {
        saved[a].q[static_cast<std::size_t>(i)] = arms[a].mb->getJointPos(i);
        saved[a].dq[static_cast<std::size_t>(i)] = arms[a].mb->getJointVel(i);
        arms[a].limits[static_cast<std::size_t>(i)]->near = true;
        arms[a].caps[static_cast<std::size_t>(i)]->near = true;
        arms[a].brakes[static_cast<std::size_t>(i)]->engaged = true;
      }
    }
    std::vector<std::pair<btRigidBody*, btTransform>> rigid;
    for (const BodyEntry& b : bodies) {
      if (b.rigid) rigid.emplace_back(b.rigid, b.rigid->getWorldTransform());
    }
    reservePairs();
    // Parked objects that will be dynamic once spawned count as dynamic for this step, so that
    // the island arrays (union-find elements included) already hold them.
    for (BodyEntry& b : bodies) {
      if (b.rigid && b.parked && b.mass > 0.0) setDynamic(b, true);
    }
    const auto joined = joinIslands();
    const std::vector<btPersistentManifold*> dummies = addEmptyManifolds();
    int max_dofs = 0;
    for (const ArmEntry& a : arms) max_dofs = std::max(max_dofs, a.mb->getNumDofs());
    solver.reserveRows(kReservedContactPoints, max_dofs + 6, static_cast<int>(arms.size()),
                       static_cast<int>(bodies.size() + objects.size()));
    world.stepSimulation(kStepS, 0, kStepS);
    for (auto it = joined.rbegin(); it != joined.rend(); ++it) {
      world.removeMultiBodyConstraint(it->get());
    }
    dispatcher.releaseKeepingOrder(dummies);
    for (std::size_t a = 0; a < arms.size(); ++a) {
      for (int i = 0; i < kArmJoints; ++i) {
        arms[a].mb->setJointPos(i, saved[a].q[static_cast<std::size_t>(i)]);
        arms[a].mb->setJointVel(i, saved[a].dq[static_cast<std::size_t>(i)]);
      }
      syncColliders(arms[a]);
    }
    for (BodyEntry& b : bodies) {
      if (b.rigid && b.parked && b.mass > 0.0) setDynamic(b, false);
    }
    for (auto& [rb, X] : rigid) {
      rb->setWorldTransform(X);
      rb->setInterpolationWorldTransform(X);
      rb->setLinearVelocity(btVector3(0, 0, 0));
      rb->setAngularVelocity(btVector3(0, 0, 0));
    }
    for (BodyEntry& b : bodies) {
      if (b.rigid && !b.kinematic) allowSleep(*b.rigid);  // the throwaway step does not count
    }
    // (Every box stays updated every step, sleeping or static ones too: a box Bullet stops
    // updating moves to the broadphase's static tree, which allocates a node.)
    world.updateAabbs();
  }

  /// Makes an object with mass dynamic (true) or kinematic (false); its mass properties follow.
  void setDynamic(BodyEntry& b, bool dynamic) {
    btRigidBody& rb = *b.rigid;
    if (dynamic) {
      rb.setCollisionFlags(rb.getCollisionFlags() & ~btCollisionObject::CF_KINEMATIC_OBJECT);
      rb.setMassProps(b.mass, b.inertia);
    } else {
      rb.setCollisionFlags(rb.getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
      rb.setMassProps(0.0, btVector3(0, 0, 0));
    }
    rb.updateInertiaTensor();
  }

  /// The hand's COM velocity and angular velocity in W, from Bullet's own link velocities.
  void handVelocity_W(const ArmEntry& arm, const Matrix3d& R_WH, Vector3d& v_W,
                      Vector3d& w_W) const noexcept {
    std::array<btVector3, kArmJoints + 2> omega, vel;  // base + 7 links + hand, in link frames
    arm.mb->compTreeLinkVelocities(omega.data(), vel.data());
    const auto i = static_cast<std::size_t>(arm.hand_link + 1);
    v_W = R_WH * toEigen(vel[i]);
    w_W = R_WH * toEigen(omega[i]);
  }

  void beginSensorStep(ArmEntry& a) noexcept {
    a.ext_f = a.ext_f_next;
    a.ext_m_O = a.ext_m_O_next;
    a.ext_f_next.setZero();
    a.ext_m_O_next.setZero();
    a.sensor_terms.valid = false;
    if (!a.sensor_wanted) return;
    a.X_WH0 = linkFrame_W(a, a.hand_link);
    handVelocity_W(a, a.X_WH0.linear(), a.v0_W, a.w0_W);
    SensingSolver::Watch& w = solver.watches[static_cast<std::size_t>(a.watch)];
    w.on = true;
    w.f.setZero();
    w.m_O.setZero();
    w.rows = 0;
    solver.any_on = true;
  }

  /// Newton-Euler of the hand over the step just taken (World::sensorWrench_W).
  void endSensorStep(ArmEntry& a) noexcept {
    SensingSolver::Watch& w = solver.watches[static_cast<std::size_t>(a.watch)];
    const bool wanted = a.sensor_wanted;
    a.sensor_wanted = false;
    w.on = false;
    if (!wanted) {
      a.sensor_W_F.setZero();
      return;
    }
    const Isometry3d X_WH1 = linkFrame_W(a, a.hand_link);
    Vector3d v1, w1;
    handVelocity_W(a, X_WH1.linear(), v1, w1);
    const double m = a.mb->getLinkMass(a.hand_link);
    const Matrix3d& R = a.X_WH0.linear();
    const Matrix3d I_W = R * toEigen(a.mb->getLinkInertia(a.hand_link)).asDiagonal() *
                         R.transpose();
    World::SensorWrenchTerms& t = a.sensor_terms;
    t.valid = true;
    t.mass = m;
    t.com_W = a.X_WH0.translation();
    t.sensor_W = (a.X_WH0 * a.X_HS).translation();
    t.a_com_W = (v1 - a.v0_W) / kStepS;
    t.omega_W = a.w0_W;
    t.alpha_W = (w1 - a.w0_W) / kStepS;
    const Vector3d& s = t.sensor_W;
    t.f_contact_W = toEigen(w.f) / kStepS;
    t.m_contact_W = toEigen(w.m_O) / kStepS - s.cross(t.f_contact_W);
    t.f_external_W = a.ext_f;
    t.m_external_W = a.ext_m_O - s.cross(a.ext_f);
    t.contact_rows = w.rows;
    // What acts on H: gravity at c, contacts, pushes, and the sensor's wrench (-F, -M about s).
    // Momentum: m a_c = m g + f_c + f_e - F; about s: (c - s) x m a_c + I alpha + w x I w =
    // (c - s) x m g + m_c + m_e - M.
    const Vector3d mg_minus_ma = m * (desc.gravity_W - t.a_com_W);
    a.sensor_W_F.head<3>() = mg_minus_ma + t.f_contact_W + t.f_external_W;
    a.sensor_W_F.tail<3>() = (t.com_W - s).cross(mg_minus_ma) + t.m_contact_W + t.m_external_W -
                             (I_W * t.alpha_W + t.omega_W.cross(I_W * t.omega_W));
  }

  [[nodiscard]] Isometry3d linkFrame_W(const ArmEntry& arm, int link) const noexcept {
    if (link < 0) return arm.info.X_WO;
    const btMultiBody& mb = *arm.mb;
    // The collider sits at the link frame and Bullet moves it after every step (and
    // setArmState does too): reading it saves walking the chain.
    if (const btMultiBodyLinkCollider* col = mb.getLink(link).m_collider) {
      return toEigen(col->getWorldTransform());
    }
    Isometry3d X = Isometry3d::Identity();
    X.linear() = toEigen(mb.localFrameToWorld(link, btMatrix3x3::getIdentity()));
    X.translation() = toEigen(mb.localPosToWorld(link, btVector3(0, 0, 0)));
    return X;
  }
};

// ---------------------------------------------------------------------------------------------

World::World(const WorldDescription& description) : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.desc = description;
  w.configureSolver();
  for (const AssemblyDescription& a : description.assemblies) w.addAssembly(a);
  for (const ObjectDescription& o : description.objects) w.addObject(o);
  w.hooks.reserve(16);
  // An arm no device drives is powered off: its brakes hold it where it is.
  for (std::size_t i = 0; i < w.arms.size(); ++i) {
    setArmBrakes(ArmId{static_cast<int>(i)}, 2.0 * w.arms[i].info.tau_max);
  }
  w.sizeSolverArrays();
}

World::~World() = default;

int World::armCount() const noexcept { return static_cast<int>(impl_->arms.size()); }

ArmId World::arm(std::string_view base_link) const {
  for (std::size_t i = 0; i < impl_->arms.size(); ++i) {
    const ArmInfo& info = impl_->arms[i].info;
    if (info.scope + info.base_link == base_link) return ArmId{static_cast<int>(i)};
  }
  throw WorldError("world: no arm with base link '" + std::string(base_link) + "'");
}

const ArmInfo& World::armInfo(ArmId arm) const {
  if (arm.index < 0 || arm.index >= armCount()) throw WorldError("world: invalid arm id");
  return impl_->arms[static_cast<std::size_t>(arm.index)].info;
}

BodyId World::body(std::string_view name) const {
  for (std::size_t i = 0; i < impl_->bodies.size(); ++i) {
    if (impl_->bodies[i].name == name) return BodyId{static_cast<int>(i)};
  }
  throw WorldError("world: no link or object named '" + std::string(name) + "'");
}

bool World::hasBody(std::string_view name) const noexcept {
  return std::any_of(impl_->bodies.begin(), impl_->bodies.end(),
                     [&](const Impl::BodyEntry& b) { return b.name == name; });
}

double World::massBeyondSensor(ArmId arm) const {
  (void)armInfo(arm);
  return impl_->arms[static_cast<std::size_t>(arm.index)].mass_beyond_sensor;
}

void World::addStepHook(StepHook& hook) {
  if (std::find(impl_->hooks.begin(), impl_->hooks.end(), &hook) == impl_->hooks.end()) {
    impl_->hooks.push_back(&hook);
  }
}

void World::removeStepHook(StepHook& hook) noexcept {
  auto& h = impl_->hooks;
  h.erase(std::remove(h.begin(), h.end(), &hook), h.end());
}

void World::setArmState(ArmId arm, const Vector7d& q, const Vector7d& dq) {
  (void)armInfo(arm);
  Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(arm.index)];
  for (int i = 0; i < kArmJoints; ++i) {
    a.mb->setJointPos(i, q[i]);
    a.mb->setJointVel(i, dq[i]);
  }
  impl_->syncColliders(a);
}

void World::setObjectPose(BodyId object, const Isometry3d& X_WB) {
  if (object.index < 0 || object.index >= static_cast<int>(impl_->bodies.size())) {
    throw WorldError("world: invalid body id");
  }
  Impl::BodyEntry& b = impl_->bodies[static_cast<std::size_t>(object.index)];
  if (!b.rigid) throw WorldError("world: '" + b.name + "' is not a dynamic object");
  b.rigid->setWorldTransform(toBt(X_WB));
  if (b.kinematic) return;  // Bullet derives its velocity from the displacement
  b.rigid->setLinearVelocity(btVector3(0, 0, 0));
  b.rigid->setAngularVelocity(btVector3(0, 0, 0));
  b.rigid->activate(true);  // a sleeping object would not be moved
}

void World::spawnObject(BodyId object, const Isometry3d& X_WB) noexcept {
  if (object.index < 0 || object.index >= static_cast<int>(impl_->bodies.size())) return;
  Impl::BodyEntry& b = impl_->bodies[static_cast<std::size_t>(object.index)];
  if (!b.rigid || !b.parked) return;
  b.parked = false;
  b.rigid->setWorldTransform(toBt(X_WB));
  b.rigid->setInterpolationWorldTransform(toBt(X_WB));  // no velocity from the jump
  b.rigid->setLinearVelocity(btVector3(0, 0, 0));
  b.rigid->setAngularVelocity(btVector3(0, 0, 0));
  if (b.mass > 0.0) {
    b.kinematic = false;
    b.rigid->setCollisionFlags(b.rigid->getCollisionFlags() &
                               ~btCollisionObject::CF_KINEMATIC_OBJECT);
    b.rigid->setMassProps(b.mass, b.inertia);
    b.rigid->updateInertiaTensor();
    b.rigid->setGravity(impl_->world.getGravity());  // Bullet skips kinematic bodies' gravity
    Impl::allowSleep(*b.rigid);
  }
}

void World::step() noexcept {
  Impl& w = *impl_;
  const TimeNs t_end = w.time + kStepNs;
  for (StepHook* h : w.hooks) h->beforeStep(t_end);
  for (Impl::ArmEntry& a : w.arms) {
    for (int i = 0; i < kArmJoints; ++i) {
      const double q = a.mb->getJointPos(i), dq = a.mb->getJointVel(i);
      // URDF <dynamics damping>: viscous loss inside the joint, before the link-side sensor.
      a.mb->addJointTorque(i, a.tau_next[i] - a.info.damping[i] * dq);
      // A stop can only act if this step could reach it: 20 mrad plus ten steps at this speed.
      const double margin = 0.02 + 10.0 * std::abs(dq) * kStepS;
      a.limits[static_cast<std::size_t>(i)]->near =
          q - a.info.q_min[i] < margin || a.info.q_max[i] - q < margin;
      a.caps[static_cast<std::size_t>(i)]->prepare(dq);
      const auto j = static_cast<std::size_t>(i);
      w.setListed(a.limits[j], a.limit_listed[j], a.limits[j]->near);
      w.setListed(a.caps[j], a.cap_listed[j], a.caps[j]->near);
      w.setListed(a.brakes[j], a.brake_listed[j], a.brakes[j]->engaged);
    }
    a.tau_next.setZero();
    // The sensor's Newton-Euler needs the hand's velocities before the step; only on steps a
    // sensor samples (it asks in its beforeStep).
    if (a.hand_link >= 0) w.beginSensorStep(a);
  }
  if (w.solver.pad_count > 0) w.solver.clearPads();
  // maxSubSteps = 0: exactly one step of kStepS, no interpolation, no accumulator.
  w.world.stepSimulation(kStepS, 0, kStepS);
  w.solver.any_on = false;
  for (Impl::ArmEntry& a : w.arms) {
    if (a.hand_link >= 0) w.endSensorStep(a);
  }
  w.time = t_end;
  ++w.steps;
  for (StepHook* h : w.hooks) h->afterStep(t_end);
}

TimeNs World::time() const noexcept { return impl_->time; }
std::uint64_t World::stepCount() const noexcept { return impl_->steps; }
const Vector3d& World::gravity_W() const noexcept { return impl_->desc.gravity_W; }

void World::armJointState(ArmId arm, Vector7d& q, Vector7d& dq) const noexcept {
  const btMultiBody& mb = *impl_->arms[static_cast<std::size_t>(arm.index)].mb;
  for (int i = 0; i < kArmJoints; ++i) {
    q[i] = mb.getJointPos(i);
    dq[i] = mb.getJointVel(i);
  }
}

void World::setArmJointTorque(ArmId arm, const Vector7d& tau) noexcept {
  impl_->arms[static_cast<std::size_t>(arm.index)].tau_next = tau;
}

void World::setArmBrakes(ArmId arm, const Vector7d& max_torque) noexcept {
  Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(arm.index)];
  for (int i = 0; i < kArmJoints; ++i) {
    Brake& b = *a.brakes[static_cast<std::size_t>(i)];
    b.setMaxAppliedImpulse(std::abs(max_torque[i]) * kStepS);
    b.engaged = max_torque[i] != 0.0;
  }
  a.brake_max = max_torque.cwiseAbs();
}

void World::armBrakeTorque(ArmId arm, Vector7d& tau_brake) const noexcept {
  const Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(arm.index)];
  for (int i = 0; i < kArmJoints; ++i) {
    tau_brake[i] = a.brake_max[i] > 0.0
                       ? a.brakes[static_cast<std::size_t>(i)]->getAppliedImpulse(0) / kStepS
                       : 0.0;
  }
}

void World::armVelocityCapTorque(ArmId arm, Vector7d& tau_cap) const noexcept {
  const Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(arm.index)];
  for (int i = 0; i < kArmJoints; ++i) {
    VelocityCap& c = *a.caps[static_cast<std::size_t>(i)];
    tau_cap[i] = c.near ? c.getAppliedImpulse(0) / kStepS : 0.0;
  }
}

void World::armLimitTorque(ArmId arm, Vector7d& tau_limit) const noexcept {
  const Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(arm.index)];
  for (int i = 0; i < kArmJoints; ++i) {
    // Row 0 pushes up from the lower stop, row 1 down from the upper one.
    HardStop& c = *a.limits[static_cast<std::size_t>(i)];
    tau_limit[i] = c.near ? (c.getAppliedImpulse(0) - c.getAppliedImpulse(1)) / kStepS : 0.0;
  }
}

Isometry3d World::pose(BodyId body) const noexcept {
  const Impl::BodyEntry& b = impl_->bodies[static_cast<std::size_t>(body.index)];
  switch (b.kind) {
    case Impl::BodyKind::kStatic: return b.X_WL_static;
    case Impl::BodyKind::kObject: return toEigen(b.rigid->getWorldTransform());
    case Impl::BodyKind::kArmLink: {
      const Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(b.arm)];
      // Composed in Bullet's 3x4 form and converted once (engine and devices ask every cycle).
      if (b.link >= 0) {
        if (const btMultiBodyLinkCollider* col = a.mb->getLink(b.link).m_collider) {
          return toEigen(col->getWorldTransform() * b.bt_X_CL);
        }
      }
      return impl_->linkFrame_W(a, b.link) * b.X_CL;
    }
  }
  return Isometry3d::Identity();
}

namespace {
/// Linear velocity of `point` on a body moving with (v_com, omega) about its COM `com`.
Vector3d pointVelocity(const Vector3d& v_com, const Vector3d& omega, const Vector3d& com,
                       const Vector3d& point) {
  return v_com + omega.cross(point - com);
}
}  // namespace

Vector3d World::velocity(BodyId body) const noexcept {
  const Impl::BodyEntry& b = impl_->bodies[static_cast<std::size_t>(body.index)];
  const Vector3d origin = pose(body).translation();
  if (b.kind == Impl::BodyKind::kObject) {
    return toEigen(b.rigid->getVelocityInLocalPoint(toBt(origin) - b.rigid->getCenterOfMassPosition()));
  }
  if (b.kind != Impl::BodyKind::kArmLink) return Vector3d::Zero();
  const Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(b.arm)];
  std::array<btVector3, kArmJoints + 2> omega, vel;  // base + links, in link frames
  if (a.mb->getNumLinks() + 1 > static_cast<int>(omega.size())) return Vector3d::Zero();
  a.mb->compTreeLinkVelocities(omega.data(), vel.data());
  const Isometry3d X_WC = impl_->linkFrame_W(a, b.link);  // the Bullet body frame at its COM
  const auto i = static_cast<std::size_t>(b.link + 1);
  return pointVelocity(X_WC.linear() * toEigen(vel[i]), X_WC.linear() * toEigen(omega[i]),
                       X_WC.translation(), origin);
}

Vector3d World::angularVelocity(BodyId body) const noexcept {
  const Impl::BodyEntry& b = impl_->bodies[static_cast<std::size_t>(body.index)];
  if (b.kind == Impl::BodyKind::kObject) return toEigen(b.rigid->getAngularVelocity());
  if (b.kind != Impl::BodyKind::kArmLink) return Vector3d::Zero();
  const Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(b.arm)];
  std::array<btVector3, kArmJoints + 2> omega, vel;
  if (a.mb->getNumLinks() + 1 > static_cast<int>(omega.size())) return Vector3d::Zero();
  a.mb->compTreeLinkVelocities(omega.data(), vel.data());
  return impl_->linkFrame_W(a, b.link).linear() * toEigen(omega[static_cast<std::size_t>(b.link + 1)]);
}

void World::applyExternalTorque(BodyId body, const Vector3d& m_W) noexcept {
  const Impl::BodyEntry& b = impl_->bodies[static_cast<std::size_t>(body.index)];
  if (b.kind == Impl::BodyKind::kObject) {
    b.rigid->applyTorque(toBt(m_W));
    b.rigid->activate(true);  // a sleeping object would ignore it
    return;
  }
  if (b.kind != Impl::BodyKind::kArmLink || b.link < 0) return;
  Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(b.arm)];
  a.mb->addLinkTorque(b.link, toBt(m_W));
  if (b.link == a.hand_link) a.ext_m_O_next += m_W;  // a pure moment: the same about any point
}

void World::applyExternalForce(BodyId body, const Vector3d& f_W, const Vector3d& p_W) noexcept {
  const Impl::BodyEntry& b = impl_->bodies[static_cast<std::size_t>(body.index)];
  if (b.kind == Impl::BodyKind::kObject) {
    const btVector3 com = b.rigid->getCenterOfMassPosition();
    b.rigid->applyForce(toBt(f_W), toBt(p_W) - com);
    b.rigid->activate(true);  // a sleeping object would ignore it
    return;
  }
  if (b.kind != Impl::BodyKind::kArmLink || b.link < 0) return;  // static: nothing moves
  Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(b.arm)];
  // btMultiBody takes a force at the link's COM (its frame origin) plus a torque, both in W.
  const Vector3d com_W = impl_->linkFrame_W(a, b.link).translation();
  a.mb->addLinkForce(b.link, toBt(f_W));
  a.mb->addLinkTorque(b.link, toBt(Vector3d((p_W - com_W).cross(f_W))));
  if (b.link == a.hand_link) {  // the sensor's Newton-Euler counts it
    a.ext_f_next += f_W;
    a.ext_m_O_next += p_W.cross(f_W);
  }
}

void World::sensorWrench_W(ArmId arm, Vector6d& W_F) const noexcept {
  const Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(arm.index)];
  if (a.hand_link < 0) {
    W_F.setZero();
    return;
  }
  W_F = a.sensor_W_F;  // zero unless a sensor asked for the last step (requestSensorWrench)
}

void World::sensorWrenchTerms(ArmId arm, SensorWrenchTerms& terms) const noexcept {
  terms = impl_->arms[static_cast<std::size_t>(arm.index)].sensor_terms;
}

void World::requestSensorWrench(ArmId arm) noexcept {
  Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(arm.index)];
  a.sensor_wanted = a.hand_link >= 0;
}

int World::contactCount() const noexcept {
  int n = 0;
  btCollisionDispatcher& d = impl_->dispatcher;
  for (int i = 0; i < d.getNumManifolds(); ++i) n += d.getManifoldByIndexInternal(i)->getNumContacts();
  return n;
}

btMultiBodyDynamicsWorld& World::bulletWorld() noexcept { return impl_->world; }

// --- shapes for rendering (hil/render): read-only ------------------------------------------

namespace {

/// Reports `shape` at X_WS, flattening compounds (arm links are compounds of their URDF
/// collision elements, in the link's COM frame).
void visitPrimitive(const btCollisionShape& shape, const btTransform& X_WS,
                    const ShapeOwner& owner, ShapeVisitor& visitor,
                    std::vector<Vector3d>& scratch) {
  ShapePrimitive p;
  p.X_WP = toEigen(X_WS);
  switch (shape.getShapeType()) {
    case COMPOUND_SHAPE_PROXYTYPE: {
      const auto& c = static_cast<const btCompoundShape&>(shape);
      for (int i = 0; i < c.getNumChildShapes(); ++i) {
        visitPrimitive(*c.getChildShape(i), X_WS * c.getChildTransform(i), owner, visitor,
                       scratch);
      }
      return;
    }
    case BOX_SHAPE_PROXYTYPE:
      // With margin: setMargin keeps the outer extents the box was made with.
      p.kind = ShapePrimitive::Kind::kBox;
      p.half_extents = toEigen(static_cast<const btBoxShape&>(shape).getHalfExtentsWithMargin());
      break;
    case CYLINDER_SHAPE_PROXYTYPE: {
      const auto& c = static_cast<const btCylinderShape&>(shape);
      const Vector3d he = toEigen(c.getHalfExtentsWithMargin());
      p.kind = ShapePrimitive::Kind::kCylinder;
      p.axis = c.getUpAxis();
      p.half_length = he[p.axis];
      p.radius = he[(p.axis + 1) % 3];
      break;
    }
    case SPHERE_SHAPE_PROXYTYPE:
      p.kind = ShapePrimitive::Kind::kSphere;
      p.radius = static_cast<const btSphereShape&>(shape).getRadius();
      break;
    case CAPSULE_SHAPE_PROXYTYPE: {
      const auto& c = static_cast<const btCapsuleShape&>(shape);
      p.kind = ShapePrimitive::Kind::kCapsule;
      p.axis = c.getUpAxis();
      p.radius = c.getRadius();
      p.half_length = c.getHalfHeight();
      break;
    }
    default:
      if (shape.isConvex()) {
        // Any other convex shape (hulls, convex meshes): its hull, triangulated by Bullet.
        btShapeHull hull(static_cast<const btConvexShape*>(&shape));
        hull.buildHull(shape.getMargin());
        scratch.clear();
        for (int i = 0; i < hull.numIndices(); ++i) {
          scratch.push_back(toEigen(hull.getVertexPointer()[hull.getIndexPointer()[i]]));
        }
        p.kind = ShapePrimitive::Kind::kConvexMesh;
        p.triangles = scratch;
      } else {
        btVector3 lo, hi;
        shape.getAabb(btTransform::getIdentity(), lo, hi);
        p.kind = ShapePrimitive::Kind::kOther;
        p.X_WP = toEigen(X_WS * btTransform(btMatrix3x3::getIdentity(), (lo + hi) * 0.5));
        p.half_extents = toEigen((hi - lo) * 0.5);
      }
      break;
  }
  visitor.shape(owner, p);
}

}  // namespace

void World::visitShapes(ShapeVisitor& visitor) const {
  const Impl& w = *impl_;
  // Collision object -> the first body entry that names it (an arm link's group by its first
  // URDF link, the order they were added in).
  std::vector<std::pair<const btCollisionObject*, const Impl::BodyEntry*>> named;
  for (const Impl::BodyEntry& b : w.bodies) {
    const btCollisionObject* o = b.object;
    if (b.kind == Impl::BodyKind::kArmLink) {
      const btMultiBody& mb = *w.arms[static_cast<std::size_t>(b.arm)].mb;
      o = b.link < 0 ? mb.getBaseCollider() : mb.getLink(b.link).m_collider;
    }
    if (!o) continue;
    const bool known = std::any_of(named.begin(), named.end(),
                                   [o](const auto& n) { return n.first == o; });
    if (!known) named.emplace_back(o, &b);
  }
  std::vector<Vector3d> scratch;
  const btCollisionObjectArray& all = w.world.getCollisionObjectArray();
  for (int i = 0; i < all.size(); ++i) {
    const btCollisionObject* o = all[i];
    if (!o->getCollisionShape()) continue;
    ShapeOwner owner;
    const auto it = std::find_if(named.begin(), named.end(),
                                 [o](const auto& n) { return n.first == o; });
    if (it != named.end()) {
      const Impl::BodyEntry& b = *it->second;
      owner.name = b.name;
      owner.arm = b.arm;
      owner.link = b.link;
      owner.parked = b.parked;
      owner.kind = b.kind == Impl::BodyKind::kArmLink ? ShapeOwner::Kind::kArmLink
                   : b.kind == Impl::BodyKind::kObject ? ShapeOwner::Kind::kObject
                                                       : ShapeOwner::Kind::kStatic;
    } else {
      const btBroadphaseProxy* proxy = o->getBroadphaseHandle();
      const bool finger =
          proxy && (proxy->m_collisionFilterGroup & kFingerSensorFilterGroup) != 0;
      owner.kind = finger || !o->hasContactResponse() ? ShapeOwner::Kind::kSensing
                                                      : ShapeOwner::Kind::kOther;
    }
    visitPrimitive(*o->getCollisionShape(), o->getWorldTransform(), owner, visitor, scratch);
  }
}

// --- hands' contact sensing (SimHand): finger pads ---
PadId World::registerPad(btRigidBody& body) {
  SensingSolver& solver = impl_->solver;
  std::size_t slot = 0;
  while (slot < solver.pads.size() && solver.pads[slot].body) ++slot;
  if (slot == solver.pads.size()) solver.pads.emplace_back();
  solver.pads[slot] = {&body, {0, 0, 0}, {0, 0, 0}};
  body.setUserIndex3(static_cast<int>(slot) + 1);
  ++solver.pad_count;
  return PadId{static_cast<int>(slot)};
}

void World::unregisterPad(PadId pad) noexcept {
  SensingSolver& solver = impl_->solver;
  if (!pad.valid() || pad.index >= static_cast<int>(solver.pads.size())) return;
  SensingSolver::PadSum& s = solver.pads[static_cast<std::size_t>(pad.index)];
  if (!s.body) return;
  s.body->setUserIndex3(-1);
  s = {};
  --solver.pad_count;
}

void World::padImpulse(PadId pad, Vector3d& p_W, Vector3d& L_W) const noexcept {
  const SensingSolver& solver = impl_->solver;
  if (!pad.valid() || pad.index >= static_cast<int>(solver.pads.size())) {
    p_W.setZero();
    L_W.setZero();
    return;
  }
  const SensingSolver::PadSum& s = solver.pads[static_cast<std::size_t>(pad.index)];
  p_W = toEigen(s.p);
  L_W = toEigen(s.L);
}
// --- end hands' contact sensing ---

void World::visitContacts(ContactVisitor& visitor) const {
  const btCollisionDispatcher& d = impl_->dispatcher;
  for (int i = 0; i < d.getNumManifolds(); ++i) {
    const btPersistentManifold& m = *d.getManifoldByIndexInternal(i);
    const bool sensing = !m.getBody0()->hasContactResponse() || !m.getBody1()->hasContactResponse();
    for (int k = 0; k < m.getNumContacts(); ++k) {
      const btManifoldPoint& pt = m.getContactPoint(k);
      ContactPointInfo c;
      c.p_W = toEigen(pt.getPositionWorldOnB());
      c.n_W = toEigen(pt.m_normalWorldOnB);
      c.normal_force = sensing ? 0.0 : pt.getAppliedImpulse() / kStepS;
      c.distance = pt.getDistance();
      c.sensing = sensing;
      visitor.contact(c);
    }
  }
}
// --- end shapes for rendering ----------------------------------------------------------------

}  // namespace hil::sim
