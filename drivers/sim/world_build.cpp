// World: construction. The solver's settings, the world file's objects (static, dynamic,
// kinematic, parked until spawned) and spawning them, and the throwaway step that sizes
// Bullet's growing arrays so that the loop never allocates. Assemblies: world_urdf.cpp.
#include <algorithm>
#include <optional>
#include <utility>

#include <BulletCollision/BroadphaseCollision/btOverlappingPairCache.h>
#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include "drivers/sim/bullet/convert.hpp"
#include "drivers/sim/bullet/island_join.hpp"
#include "drivers/sim/world_impl.hpp"

namespace hil::sim {

namespace {
using bullet::IslandJoin;
using bullet::toBt;
}  // namespace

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

void World::Impl::configureSolver() {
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

void World::Impl::setSurface(btCollisionObject& o, const SurfaceParameters& s) {
  o.setFriction(s.friction);
  o.setRestitution(s.restitution);
  o.setRollingFriction(s.rolling_friction);
  o.setSpinningFriction(s.spinning_friction);
  if (s.contact_stiffness > 0.0)
    o.setContactStiffnessAndDamping(s.contact_stiffness, s.contact_damping);
  // Arm links and kinematic bodies never sleep (a multibody whose base collider slept would
  // stop being simulated; a kinematic body is moved by us). Static parts and dynamic objects
  // are set apart below (allowSleep, staticAsleep).
  o.setActivationState(DISABLE_DEACTIVATION);
}

void World::Impl::allowSleep(btRigidBody& rb) {
  rb.setSleepingThresholds(kSleepLinear, kSleepAngular);
  rb.setDeactivationTime(0.0);
  rb.forceActivationState(ACTIVE_TAG);
}

void World::Impl::staticAsleep(btCollisionObject& o) { o.forceActivationState(ISLAND_SLEEPING); }

void World::Impl::addBodyName(BodyEntry e, std::string_view src) {
  for (const BodyEntry& b : bodies) {
    if (b.name == e.name) {
      throw WorldError(std::string(src) + ": body name '" + e.name +
                       "' is used twice (give assemblies distinct prefixes)");
    }
  }
  bodies.push_back(std::move(e));
}

btCollisionObject* World::Impl::addStaticObject(btCollisionShape* shape, const Isometry3d& X_WB,
                                                const SurfaceParameters& surface) {
  auto o = std::make_unique<btCollisionObject>();
  o->setCollisionShape(shape);
  o->setWorldTransform(toBt(X_WB));
  o->setCollisionFlags(o->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
  setSurface(*o, surface);
  staticAsleep(*o);
  world.addCollisionObject(o.get(), btBroadphaseProxy::StaticFilter,
                           btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
  objects.push_back(std::move(o));
  return objects.back().get();
}

// --- objects ---

std::unique_ptr<btCollisionShape> World::Impl::holedBox(const ObjectDescription& o,
                                                        const std::string& where,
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

void World::Impl::addObject(const ObjectDescription& o) {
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
    case ShapeKind::kSphere: shape = std::make_unique<btSphereShape>(o.size.x()); break;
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
      world.addRigidBody(rb.get(), btBroadphaseProxy::DefaultFilter, btBroadphaseProxy::AllFilter);
    } else {
      world.addRigidBody(rb.get());
    }
    e.rigid = rb.get();
    e.object = rb.get();
    objects.push_back(std::move(rb));
  } else {
    e.object = addStaticObject(shape.get(), o.X_WB, o.surface);
  }
  shapes.push_back(std::move(shape));
  addBodyName(std::move(e), where);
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

// --- sizing Bullet's arrays for the loop ---

/// The overlapping-pair cache grows (array and hash table) to the most pairs it ever held.
/// Adding kReservedPairs more pairs than it has and removing them again, last first, sizes it
/// without touching the pairs it holds or their order (the order the narrowphase runs in).
void World::Impl::reservePairs() {
  btOverlappingPairCache* cache = world.getPairCache();
  const btCollisionObjectArray& all = world.getCollisionObjectArray();
  std::vector<std::pair<btBroadphaseProxy*, btBroadphaseProxy*>> added;
  for (int i = 0; i < all.size() && static_cast<int>(added.size()) < kReservedPairs; ++i) {
    for (int j = i + 1; j < all.size() && static_cast<int>(added.size()) < kReservedPairs; ++j) {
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
std::vector<std::unique_ptr<btMultiBodyConstraint>> World::Impl::joinIslands() {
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
std::vector<btPersistentManifold*> World::Impl::addEmptyManifolds() {
  std::vector<btPersistentManifold*> out;
  if (arms.empty() || arms[0].mb->getNumLinks() < 2) return out;
  btCollisionObject* a = arms[0].mb->getLink(0).m_collider;
  btCollisionObject* b = arms[0].mb->getLink(1).m_collider;
  if (!a || !b) return out;
  for (int k = 0; k < kReservedManifolds; ++k) out.push_back(dispatcher.getNewManifold(a, b));
  return out;
}

void World::Impl::sizeSolverArrays() {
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

void World::Impl::setDynamic(BodyEntry& b, bool dynamic) {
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

}  // namespace hil::sim
