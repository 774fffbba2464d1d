#include "drivers/sim/bullet/dispatch.hpp"

#include <algorithm>
#include <cstdlib>

#include <BulletCollision/BroadphaseCollision/btCollisionAlgorithm.h>
#include <BulletCollision/CollisionDispatch/btCollisionObject.h>
#include <BulletCollision/CollisionShapes/btCollisionShape.h>
#include <BulletCollision/NarrowPhaseCollision/btPersistentManifold.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <LinearMath/btAabbUtil2.h>

#include "drivers/sim/world.hpp"  // kFingerSensorFilterGroup

namespace hil::sim::bullet {

namespace {

// File-local and inline, as it was as a member defined in the class when the dispatcher lived
// in world.cpp's anonymous namespace: the compiler inlines it into padNearCallback as then.
inline bool padApart(btBroadphasePair& pair, btCollisionDispatcher& dispatcher) {
  const btBroadphaseProxy* p0 = pair.m_pProxy0;
  const btBroadphaseProxy* p1 = pair.m_pProxy1;
  const bool pad0 = (p0->m_collisionFilterGroup & kFingerSensorFilterGroup) != 0;
  const bool pad1 = (p1->m_collisionFilterGroup & kFingerSensorFilterGroup) != 0;
  if (pad0 == pad1) return false;
  const auto* o0 = static_cast<const btCollisionObject*>(p0->m_clientObject);
  const auto* o1 = static_cast<const btCollisionObject*>(p1->m_clientObject);
  const btCollisionShape* pad_shape = (pad0 ? o0 : o1)->getCollisionShape();
  const int other = (pad0 ? o1 : o0)->getCollisionShape()->getShapeType();
  if (pad_shape->getShapeType() != CAPSULE_SHAPE_PROXYTYPE ||
      (other != BOX_SHAPE_PROXYTYPE && other != CYLINDER_SHAPE_PROXYTYPE &&
       other != SPHERE_SHAPE_PROXYTYPE)) {
    return false;
  }
  if (!dispatcher.needsCollision(o0, o1)) return true;  // Bullet would do nothing either
  btPersistentManifold* buffer[2];
  btManifoldArray manifolds;
  manifolds.initializeFromBuffer(buffer, 0, 2);
  pair.m_algorithm->getAllContactManifolds(manifolds);
  if (manifolds.size() != 1) return false;
  btPersistentManifold* m = manifolds[0];
  constexpr btScalar kSlack = 1e-3;  // [m]
  const btScalar thr = m->getContactBreakingThreshold() + kSlack;
  btVector3 lo0, hi0, lo1, hi1;
  o0->getCollisionShape()->getAabb(o0->getWorldTransform(), lo0, hi0);
  o1->getCollisionShape()->getAabb(o1->getWorldTransform(), lo1, hi1);
  const btVector3 grown(thr, thr, thr);
  if (TestAabbAgainstAabb2(lo0 - grown, hi0 + grown, lo1, hi1)) return false;
  if (m->getNumContacts() > 0) {
    m->refreshContactPoints(m->getBody0()->getWorldTransform(), m->getBody1()->getWorldTransform());
  }
  return true;
}

}  // namespace

void Dispatcher::padNearCallback(btBroadphasePair& pair, btCollisionDispatcher& dispatcher,
                                 const btDispatcherInfo& info) {
  if (pair.m_algorithm && info.m_dispatchFunc == btDispatcherInfo::DISPATCH_DISCRETE &&
      padApart(pair, dispatcher)) {
    return;
  }
  btCollisionDispatcher::defaultNearCallback(pair, dispatcher, info);
}

void Dispatcher::releaseKeepingOrder(const std::vector<btPersistentManifold*>& drop) {
  btPersistentManifold** first = getInternalManifoldPointer();
  if (first == nullptr) return;
  const auto dropped = [&](const btPersistentManifold* m) {
    return std::find(drop.begin(), drop.end(), m) != drop.end();
  };
  // The kept ones first, in their order, then the dropped ones, which go from the back: a
  // release at the end swaps nothing.
  std::stable_partition(first, first + getNumManifolds(),
                        [&](const btPersistentManifold* m) { return !dropped(m); });
  for (int i = 0; i < getNumManifolds(); ++i) m_manifoldsPtr[i]->m_index1a = i;
  while (getNumManifolds() > 0 && dropped(m_manifoldsPtr[getNumManifolds() - 1])) {
    releaseManifold(m_manifoldsPtr[getNumManifolds() - 1]);
  }
}

bool ArmPairFilter::needBroadphaseCollision(btBroadphaseProxy* p0, btBroadphaseProxy* p1) const {
  if (!(p0->m_collisionFilterGroup & p1->m_collisionFilterMask) ||
      !(p1->m_collisionFilterGroup & p0->m_collisionFilterMask)) {
    return false;
  }
  const auto* c0 =
      btMultiBodyLinkCollider::upcast(static_cast<const btCollisionObject*>(p0->m_clientObject));
  const auto* c1 =
      btMultiBodyLinkCollider::upcast(static_cast<const btCollisionObject*>(p1->m_clientObject));
  // --- hands' contact sensing (SimHand): finger sensing shapes never pair with arm links ---
  if ((c0 && (p1->m_collisionFilterGroup & kFingerSensorFilterGroup)) ||
      (c1 && (p0->m_collisionFilterGroup & kFingerSensorFilterGroup))) {
    return false;
  }
  // --- end hands' contact sensing ---
  if (!c0 || !c1 || c0->m_multiBody != c1->m_multiBody) return true;
  if (!c0->m_multiBody->hasSelfCollision()) return false;
  return std::abs(c0->m_link - c1->m_link) >= 3;
}

}  // namespace hil::sim::bullet
