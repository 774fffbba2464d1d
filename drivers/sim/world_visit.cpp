// World: what a renderer, a sensor or a hand reads of the last step. Shapes and contact points
// for rendering (hil/render), the F/T sensors' wrench, the finger pads' impulses.
#include <algorithm>
#include <utility>
#include <vector>

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCapsuleShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btShapeHull.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include "drivers/sim/bullet/convert.hpp"
#include "drivers/sim/world_impl.hpp"

namespace hil::sim {

namespace {
using bullet::SensingSolver;
using bullet::toEigen;
}  // namespace

// --- sensors ---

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
  for (int i = 0; i < d.getNumManifolds(); ++i)
    n += d.getManifoldByIndexInternal(i)->getNumContacts();
  return n;
}

// --- shapes for rendering (hil/render): read-only ------------------------------------------

namespace {

/// Reports `shape` at X_WS, flattening compounds (arm links are compounds of their URDF
/// collision elements, in the link's COM frame).
void visitPrimitive(const btCollisionShape& shape, const btTransform& X_WS, const ShapeOwner& owner,
                    ShapeVisitor& visitor, std::vector<Vector3d>& scratch) {
  ShapePrimitive p;
  p.X_WP = toEigen(X_WS);
  switch (shape.getShapeType()) {
    case COMPOUND_SHAPE_PROXYTYPE: {
      const auto& c = static_cast<const btCompoundShape&>(shape);
      for (int i = 0; i < c.getNumChildShapes(); ++i) {
        visitPrimitive(*c.getChildShape(i), X_WS * c.getChildTransform(i), owner, visitor, scratch);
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

void World::visitShapes(ShapeVisitor& visitor) const { impl_->visitShapes(visitor, 0); }

void World::Impl::visitShapes(ShapeVisitor& visitor, int first_object) const {
  const Impl& w = *this;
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
    const bool known =
        std::any_of(named.begin(), named.end(), [o](const auto& n) { return n.first == o; });
    if (!known) named.emplace_back(o, &b);
  }
  std::vector<Vector3d> scratch;
  const btCollisionObjectArray& all = w.world.getCollisionObjectArray();
  for (int i = 0; i < all.size(); ++i) {
    const btCollisionObject* o = all[i];
    if (!o->getCollisionShape()) continue;
    ShapeOwner owner;
    owner.object = first_object + i;
    const auto it =
        std::find_if(named.begin(), named.end(), [o](const auto& n) { return n.first == o; });
    if (it != named.end()) {
      const Impl::BodyEntry& b = *it->second;
      owner.name = b.name;
      owner.arm = b.arm;
      owner.link = b.link;
      owner.parked = b.parked;
      owner.kind = b.kind == Impl::BodyKind::kArmLink  ? ShapeOwner::Kind::kArmLink
                   : b.kind == Impl::BodyKind::kObject ? ShapeOwner::Kind::kObject
                                                       : ShapeOwner::Kind::kStatic;
    } else {
      const btBroadphaseProxy* proxy = o->getBroadphaseHandle();
      const bool finger = proxy && (proxy->m_collisionFilterGroup & kFingerSensorFilterGroup) != 0;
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

namespace {
ContactPointInfo contactInfo(const btPersistentManifold& m, int k) noexcept {
  const bool sensing = !m.getBody0()->hasContactResponse() || !m.getBody1()->hasContactResponse();
  const btManifoldPoint& pt = m.getContactPoint(k);
  ContactPointInfo c;
  c.p_W = toEigen(pt.getPositionWorldOnB());
  c.n_W = toEigen(pt.m_normalWorldOnB);
  c.normal_force = sensing ? 0.0 : pt.getAppliedImpulse() / kStepS;
  c.distance = pt.getDistance();
  c.sensing = sensing;
  return c;
}
}  // namespace

void World::visitContacts(ContactVisitor& visitor) const {
  const btCollisionDispatcher& d = impl_->dispatcher;
  for (int i = 0; i < d.getNumManifolds(); ++i) {
    const btPersistentManifold& m = *d.getManifoldByIndexInternal(i);
    for (int k = 0; k < m.getNumContacts(); ++k) visitor.contact(contactInfo(m, k));
  }
}
void World::preparePoseSample(PoseSample& sample, std::size_t max_contacts) const {
  WorldView(*this).preparePoseSample(sample, max_contacts);
}

void World::samplePoses(PoseSample& sample) const noexcept {
  sample.valid = impl_->collisionObjectCount() == sample.X_WO.size();
  sample.contact_count = 0;
  if (sample.valid) impl_->samplePoses(sample, 0);
}

void World::Impl::samplePoses(PoseSample& sample, std::size_t first_object) const noexcept {
  const btCollisionObjectArray& all = world.getCollisionObjectArray();
  for (int i = 0; i < all.size(); ++i) {
    const std::size_t o = first_object + static_cast<std::size_t>(i);
    sample.X_WO[o] = toEigen(all[i]->getWorldTransform());
    sample.parked[o] = 0;
  }
  for (const BodyEntry& b : bodies) {
    if (!b.parked || !b.object) continue;
    const int index = b.object->getWorldArrayIndex();
    if (index >= 0 && index < all.size()) {
      sample.parked[first_object + static_cast<std::size_t>(index)] = 1;
    }
  }
  const btCollisionDispatcher& d = dispatcher;
  for (int i = 0; i < d.getNumManifolds(); ++i) {
    const btPersistentManifold& m = *d.getManifoldByIndexInternal(i);
    for (int k = 0; k < m.getNumContacts(); ++k) {
      if (sample.contact_count == sample.contacts.size()) return;
      sample.contacts[sample.contact_count++] = contactInfo(m, k);
    }
  }
}

std::vector<BodyAnchor> World::bodyAnchors() const {
  std::vector<BodyAnchor> out;
  out.reserve(impl_->bodies.size());
  for (std::size_t i = 0; i < impl_->bodies.size(); ++i) {
    const Impl::BodyEntry& b = impl_->bodies[i];
    const btCollisionObject* o = b.object;
    if (b.kind == Impl::BodyKind::kArmLink) {
      const btMultiBody& mb = *impl_->arms[static_cast<std::size_t>(b.arm)].mb;
      o = b.link < 0 ? mb.getBaseCollider() : mb.getLink(b.link).m_collider;
    }
    BodyAnchor a;
    a.name = b.name;
    a.X_WB = pose(BodyId{static_cast<int>(i)});
    a.moving = b.kind != Impl::BodyKind::kStatic;
    if (o && o->getWorldArrayIndex() >= 0) {
      a.object = o->getWorldArrayIndex();
      a.X_OB = toEigen(o->getWorldTransform()).inverse() * a.X_WB;
    }
    out.push_back(std::move(a));
  }
  return out;
}

// --- several worlds as one scene ---

void WorldView::visitShapes(ShapeVisitor& visitor) const {
  int first = 0;
  for (const World* w : worlds_) {
    w->impl_->visitShapes(visitor, first);
    first += static_cast<int>(w->impl_->collisionObjectCount());
  }
}

void WorldView::visitContacts(ContactVisitor& visitor) const {
  for (const World* w : worlds_) w->visitContacts(visitor);
}

void WorldView::preparePoseSample(PoseSample& sample, std::size_t max_contacts) const {
  std::size_t n = 0;
  for (const World* w : worlds_) n += w->impl_->collisionObjectCount();
  sample.X_WO.assign(n, Isometry3d::Identity());
  sample.parked.assign(n, 0);
  sample.contacts.assign(max_contacts, ContactPointInfo{});
  sample.contact_count = 0;
  sample.valid = false;
}

std::vector<BodyAnchor> WorldView::bodyAnchors() const {
  std::vector<BodyAnchor> out;
  int first = 0;
  for (const World* w : worlds_) {
    for (BodyAnchor& a : w->bodyAnchors()) {
      if (a.object >= 0) a.object += first;
      out.push_back(std::move(a));
    }
    first += static_cast<int>(w->impl_->collisionObjectCount());
  }
  return out;
}

void WorldView::samplePoses(PoseSample& sample) const noexcept {
  std::size_t n = 0;
  for (const World* w : worlds_) n += w->impl_->collisionObjectCount();
  sample.valid = n == sample.X_WO.size();
  sample.contact_count = 0;
  if (!sample.valid) return;
  std::size_t first = 0;
  for (const World* w : worlds_) {
    w->impl_->samplePoses(sample, first);
    first += w->impl_->collisionObjectCount();
  }
}
// --- end shapes for rendering ----------------------------------------------------------------

}  // namespace hil::sim
