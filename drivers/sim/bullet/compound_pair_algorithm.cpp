#include "drivers/sim/bullet/compound_pair_algorithm.hpp"

#include <cstddef>

#include <BulletCollision/BroadphaseCollision/btBroadphaseProxy.h>
#include <BulletCollision/BroadphaseCollision/btDispatcher.h>
#include <BulletCollision/CollisionDispatch/btCollisionObject.h>
#include <BulletCollision/CollisionDispatch/btCollisionObjectWrapper.h>
#include <BulletCollision/CollisionDispatch/btManifoldResult.h>
#include <BulletCollision/NarrowPhaseCollision/btPersistentManifold.h>
#include <LinearMath/btAabbUtil2.h>

namespace hil::sim::bullet {

namespace {

// File-local and inline, as they were as members defined in the class when it lived in
// world.cpp's anonymous namespace: the compiler inlines them as it did then.

/// A box holding w's shape: the broadphase's (World keeps every box updated each step, at
/// the shape's box grown by the contact threshold, or more for a moving rigid body) with
/// that threshold taken off again, or the shape's own for a child shape or a stale one.
inline void outerBox(const btCollisionObjectWrapper* w, btVector3& lo, btVector3& hi) {
  const btCollisionObject* o = w->getCollisionObject();
  const btBroadphaseProxy* proxy = o->getBroadphaseHandle();
  if (proxy && &w->getWorldTransform() == &o->getWorldTransform() &&
      w->getCollisionShape() == o->getCollisionShape()) {
    const btVector3 grown(gContactBreakingThreshold, gContactBreakingThreshold,
                          gContactBreakingThreshold);
    lo = proxy->m_aabbMin + grown;
    hi = proxy->m_aabbMax - grown;
    return;
  }
  w->getCollisionShape()->getAabb(w->getWorldTransform(), lo, hi);
}

/// True if no child of w0 (grown by thr) can overlap w1.
inline bool apart(const btCollisionObjectWrapper* w0, const btCollisionObjectWrapper* w1,
                  const btVector3& thr) {
  btVector3 lo0, hi0, lo1, hi1;
  outerBox(w0, lo0, hi0);
  outerBox(w1, lo1, hi1);
  return !TestAabbAgainstAabb2(lo0 - thr, hi0 + thr, lo1, hi1);
}

inline int revision(const btCollisionShape* s) {
  return s->isCompound() ? static_cast<const btCompoundShape*>(s)->getUpdateRevision() : 0;
}

inline void childWorld(const btCollisionObjectWrapper* w, int i, btTransform& X,
                       const btCollisionShape*& shape) {
  const auto* c = static_cast<const btCompoundShape*>(w->getCollisionShape());
  X = w->getWorldTransform() * c->getChildTransform(i);
  shape = c->getChildShape(i);
}

using ChildAlgorithms = std::array<btCollisionAlgorithm*, CompoundPairAlgorithm::kMaxChildPairs>;

/// Bullet's compound algorithms refresh every child manifold with contacts before the
/// children run (btManifoldResult::refreshContactPoints), so points of a child pair that is
/// not run this step still follow the bodies and break off.
inline void refreshManifolds(const ChildAlgorithms& children, int live, btManifoldResult* out) {
  if (live == 0) return;
  btPersistentManifold* buffer[4];
  btManifoldArray manifolds;
  manifolds.initializeFromBuffer(buffer, 0, 4);
  for (btCollisionAlgorithm* a : children) {
    if (!a) continue;
    a->getAllContactManifolds(manifolds);
    for (int m = 0; m < manifolds.size(); ++m) {
      if (manifolds[m]->getNumContacts()) {
        out->setPersistentManifold(manifolds[m]);
        out->refreshContactPoints();
        out->setPersistentManifold(nullptr);
      }
    }
    manifolds.resize(0);
  }
}

/// Runs `a` on (first, second) with the result's wrapper of `child`'s object replaced by
/// `child` (and its child index recorded), as btCompoundLeafCallback::ProcessChildShape does.
inline void run(btCollisionAlgorithm* a, const btCollisionObjectWrapper* first,
                const btCollisionObjectWrapper* second, const btCollisionObjectWrapper* child,
                int index, const btDispatcherInfo& info, btManifoldResult* out) {
  const btCollisionObjectWrapper* saved = nullptr;
  const bool is0 = out->getBody0Internal() == child->getCollisionObject();
  if (is0) {
    saved = out->getBody0Wrap();
    out->setBody0Wrap(child);
    out->setShapeIdentifiersA(-1, index);
  } else {
    saved = out->getBody1Wrap();
    out->setBody1Wrap(child);
    out->setShapeIdentifiersB(-1, index);
  }
  a->processCollision(first, second, info, out);
  if (is0) {
    out->setBody0Wrap(saved);
  } else {
    out->setBody1Wrap(saved);
  }
}

}  // namespace

// The constructor and the private members are `inline` as they were when defined in the class:
// the compiler inlines them into the collision callbacks as it did then.

inline CompoundPairAlgorithm::CompoundPairAlgorithm(const btCollisionAlgorithmConstructionInfo& ci,
                                                    const btCollisionObjectWrapper* w0,
                                                    const btCollisionObjectWrapper* w1)
    : btActivatingCollisionAlgorithm(ci, w0, w1) {
  children_.fill(nullptr);
  revision0_ = revision(w0->getCollisionShape());
  revision1_ = revision(w1->getCollisionShape());
}

CompoundPairAlgorithm::~CompoundPairAlgorithm() { removeAll(); }

void CompoundPairAlgorithm::processCollision(const btCollisionObjectWrapper* w0,
                                             const btCollisionObjectWrapper* w1,
                                             const btDispatcherInfo& info, btManifoldResult* out) {
  const btCollisionShape* s0 = w0->getCollisionShape();
  const btCollisionShape* s1 = w1->getCollisionShape();
  if (revision(s0) != revision0_ || revision(s1) != revision1_) {
    removeAll();  // a compound changed its children: start again, as Bullet does
    revision0_ = revision(s0);
    revision1_ = revision(s1);
  }
  const int n0 = childCount(s0), n1 = childCount(s1);
  if (n0 * n1 > kMaxChildPairs) return;  // cannot happen: fits() was asked first
  n1_ = n1;
  refreshManifolds(children_, live_, out);
  if (s0->isCompound() && s1->isCompound()) {
    processCompoundCompound(w0, w1, info, out);
  } else if (s0->isCompound()) {
    processCompoundConvex(w0, w1, /*compound_is_0=*/true, info, out);
  } else {
    processCompoundConvex(w1, w0, /*compound_is_0=*/false, info, out);
  }
}

btScalar CompoundPairAlgorithm::calculateTimeOfImpact(btCollisionObject*, btCollisionObject*,
                                                      const btDispatcherInfo&, btManifoldResult*) {
  return 1.0;  // no continuous collision detection in this world
}

void CompoundPairAlgorithm::getAllContactManifolds(btManifoldArray& manifolds) {
  for (btCollisionAlgorithm* a : children_) {
    if (a) a->getAllContactManifolds(manifolds);
  }
}

btCollisionAlgorithm* CompoundPairAlgorithm::CreateFunc::CreateCollisionAlgorithm(
    btCollisionAlgorithmConstructionInfo& ci, const btCollisionObjectWrapper* w0,
    const btCollisionObjectWrapper* w1) {
  const btCollisionShape* s0 = w0->getCollisionShape();
  const btCollisionShape* s1 = w1->getCollisionShape();
  if (!fits(s0, s1)) {
    if (s0->isCompound() && s1->isCompound()) {
      return bullet_compound_compound.CreateCollisionAlgorithm(ci, w0, w1);
    }
    return s0->isCompound() ? bullet_compound.CreateCollisionAlgorithm(ci, w0, w1)
                            : bullet_swapped.CreateCollisionAlgorithm(ci, w0, w1);
  }
  void* mem = ci.m_dispatcher1->allocateCollisionAlgorithm(sizeof(CompoundPairAlgorithm));
  return new (mem) CompoundPairAlgorithm(ci, w0, w1);
}

inline btCollisionAlgorithm*& CompoundPairAlgorithm::child(int i0, int i1) {
  return children_[static_cast<std::size_t>(i0 * n1_ + i1)];
}

inline void CompoundPairAlgorithm::destroy(btCollisionAlgorithm*& a) {
  if (!a) return;
  a->~btCollisionAlgorithm();
  m_dispatcher->freeCollisionAlgorithm(a);
  a = nullptr;
  --live_;
}

inline btCollisionAlgorithm* CompoundPairAlgorithm::create(const btCollisionObjectWrapper* first,
                                                           const btCollisionObjectWrapper* second) {
  ++live_;
  return m_dispatcher->findAlgorithm(first, second, nullptr, BT_CONTACT_POINT_ALGORITHMS);
}

inline void CompoundPairAlgorithm::removeAll() {
  if (live_ == 0) return;
  for (btCollisionAlgorithm*& a : children_) destroy(a);
}

inline void CompoundPairAlgorithm::processCompoundConvex(const btCollisionObjectWrapper* cw,
                                                         const btCollisionObjectWrapper* ow,
                                                         bool compound_is_0,
                                                         const btDispatcherInfo& info,
                                                         btManifoldResult* out) {
  const int n = childCount(cw->getCollisionShape());
  const btVector3 thr(out->m_closestPointDistanceThreshold, out->m_closestPointDistanceThreshold,
                      out->m_closestPointDistanceThreshold);
  if (apart(cw, ow, thr)) {  // as in processCompoundCompound
    removeAll();
    return;
  }
  btVector3 o_min, o_max;
  ow->getCollisionShape()->getAabb(ow->getWorldTransform(), o_min, o_max);
  std::array<btVector3, kMaxChildPairs> c_min, c_max;
  for (int i = 0; i < n; ++i) {
    btTransform X;
    const btCollisionShape* shape = nullptr;
    childWorld(cw, i, X, shape);
    const auto iu = static_cast<std::size_t>(i);
    shape->getAabb(X, c_min[iu], c_max[iu]);
    if (!TestAabbAgainstAabb2(c_min[iu] - thr, c_max[iu] + thr, o_min, o_max)) continue;
    btCollisionObjectWrapper cwrap(cw, shape, cw->getCollisionObject(), X, -1, i);
    btCollisionAlgorithm*& a = compound_is_0 ? child(i, 0) : child(0, i);
    if (!a) a = create(&cwrap, ow);
    run(a, &cwrap, ow, &cwrap, i, info, out);
  }
  for (int i = 0; i < n; ++i) {
    btCollisionAlgorithm*& a = compound_is_0 ? child(i, 0) : child(0, i);
    const auto iu = static_cast<std::size_t>(i);
    if (a && !TestAabbAgainstAabb2(c_min[iu], c_max[iu], o_min, o_max)) destroy(a);
  }
}

inline void CompoundPairAlgorithm::processCompoundCompound(const btCollisionObjectWrapper* wa,
                                                           const btCollisionObjectWrapper* wb,
                                                           const btDispatcherInfo& info,
                                                           btManifoldResult* out) {
  const int na = childCount(wa->getCollisionShape());
  const int nb = childCount(wb->getCollisionShape());
  const btVector3 thr(out->m_closestPointDistanceThreshold, out->m_closestPointDistanceThreshold,
                      out->m_closestPointDistanceThreshold);
  // A compound's box holds every child's box, so with the two boxes apart no child pair
  // overlaps: Bullet would run none of them and drop the ones it has. Most pairs the
  // broadphase reports (its boxes are grown by the contact threshold) end here.
  if (apart(wa, wb, thr)) {
    removeAll();
    return;
  }
  btVector3 b_min, b_max;  // B as a whole
  wb->getCollisionShape()->getAabb(wb->getWorldTransform(), b_min, b_max);
  std::array<btTransform, kMaxChildPairs> Xb;
  std::array<const btCollisionShape*, kMaxChildPairs> sb{};
  std::array<btVector3, kMaxChildPairs> bmin, bmax;
  for (int j = 0; j < nb; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    childWorld(wb, j, Xb[ju], sb[ju]);
    sb[ju]->getAabb(Xb[ju], bmin[ju], bmax[ju]);
  }
  std::array<bool, kMaxChildPairs> a_near{};
  for (int i = 0; i < na; ++i) {
    btTransform Xa;
    const btCollisionShape* sa = nullptr;
    childWorld(wa, i, Xa, sa);
    btVector3 amin, amax;
    sa->getAabb(Xa, amin, amax);
    const auto iu = static_cast<std::size_t>(i);
    a_near[iu] = TestAabbAgainstAabb2(amin - thr, amax + thr, b_min, b_max);
    if (!a_near[iu]) continue;
    // Bullet: a's child algorithm is a (swapped) compound algorithm of B against a.
    btCollisionObjectWrapper awrap(wa, sa, wa->getCollisionObject(), Xa, -1, i);
    const btCollisionObjectWrapper* saved = nullptr;
    const bool a_is0 = out->getBody0Internal() == wa->getCollisionObject();
    if (a_is0) {
      saved = out->getBody0Wrap();
      out->setBody0Wrap(&awrap);
      out->setShapeIdentifiersA(-1, i);
    } else {
      saved = out->getBody1Wrap();
      out->setBody1Wrap(&awrap);
      out->setShapeIdentifiersB(-1, i);
    }
    for (int j = 0; j < nb; ++j) {
      const auto ju = static_cast<std::size_t>(j);
      if (!TestAabbAgainstAabb2(bmin[ju] - thr, bmax[ju] + thr, amin, amax)) continue;
      btCollisionObjectWrapper bwrap(wb, sb[ju], wb->getCollisionObject(), Xb[ju], -1, j);
      btCollisionAlgorithm*& a = child(i, j);
      if (!a) a = create(&bwrap, &awrap);
      run(a, &bwrap, &awrap, &bwrap, j, info, out);
    }
    for (int j = 0; j < nb; ++j) {
      const auto ju = static_cast<std::size_t>(j);
      btCollisionAlgorithm*& a = child(i, j);
      if (a && !TestAabbAgainstAabb2(bmin[ju], bmax[ju], amin, amax)) destroy(a);
    }
    if (a_is0) {
      out->setBody0Wrap(saved);
    } else {
      out->setBody1Wrap(saved);
    }
  }
  for (int i = 0; i < na; ++i) {
    if (a_near[static_cast<std::size_t>(i)]) continue;
    for (int j = 0; j < nb; ++j) destroy(child(i, j));
  }
}

}  // namespace hil::sim::bullet
