// Which pairs reach the narrowphase and how: the collision dispatcher with its near callback for
// finger pads, and the broadphase pair filter for arm links. Private to hil::sim.
#pragma once

#include <vector>

#include <BulletCollision/BroadphaseCollision/btOverlappingPairCache.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>

namespace hil::sim::bullet {

/// The collision dispatcher, able to drop a set of manifolds without reordering the others (its
/// releaseManifold moves the last manifold into the freed slot). Used at construction only.
/// Its near callback (padNearCallback) skips the closest-point query of finger-pad pairs whose
/// boxes are apart.
class Dispatcher final : public btCollisionDispatcher {
 public:
  explicit Dispatcher(btCollisionConfiguration* config) : btCollisionDispatcher(config) {
    setNearCallback(&padNearCallback);
  }

  /// Bullet's defaultNearCallback, except for a SimHand finger pad (a capsule of group
  /// kFingerSensorFilterGroup) against a box, cylinder or sphere (btConvexConvexAlgorithm),
  /// once its algorithm and manifold exist: if the two shapes' boxes are further apart than the
  /// manifold's contact-breaking threshold (+1 mm), the closest-point query is not run, only
  /// the manifold's refresh. That is exactly what the query would have done: GJK's distance
  /// never undercuts the true one, which is at least the boxes' gap, and btManifoldResult drops
  /// every point beyond the threshold; after the query the algorithm refreshes the manifold
  /// (points follow the bodies and break off), as here. The pair cache, the algorithms and the
  /// manifolds stay as they were, so no other contact changes order. The broadphase pairs a pad
  /// with everything within several centimetres (its boxes are grown by the contact threshold
  /// and the tree's margin), most of all with the table under the hand: most of those queries
  /// (a GJK each, every step) end here.
  static void padNearCallback(btBroadphasePair& pair, btCollisionDispatcher& dispatcher,
                              const btDispatcherInfo& info);

  void releaseKeepingOrder(const std::vector<btPersistentManifold*>& drop);
};

/// Broadphase filter: the usual group/mask test, and within one arm only links at least three
/// joints apart may collide. Closer pairs either touch by construction (adjacent links overlap
/// at the joint) or cannot reach each other (franka_description's SRDF marks them Adjacent or
/// Never); dropping them here keeps their overlapping boxes out of the narrowphase entirely.
class ArmPairFilter final : public btOverlapFilterCallback {
 public:
  bool needBroadphaseCollision(btBroadphaseProxy* p0, btBroadphaseProxy* p1) const override;
};

}  // namespace hil::sim::bullet
