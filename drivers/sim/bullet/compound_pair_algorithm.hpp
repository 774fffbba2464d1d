// Collision of compound shapes without touching the heap (World registers it for every pair
// with a compound, CreateFunc). Private to hil::sim.
#pragma once

#include <array>

#include <BulletCollision/CollisionDispatch/btActivatingCollisionAlgorithm.h>
#include <BulletCollision/CollisionDispatch/btCompoundCollisionAlgorithm.h>
#include <BulletCollision/CollisionDispatch/btCompoundCompoundCollisionAlgorithm.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>

namespace hil::sim::bullet {

/// Collision of compound shapes (URDF links are compounds of their collision elements) without
/// touching the heap. Bullet's btCompoundCollisionAlgorithm and btCompoundCompoundCollision-
/// Algorithm allocate whenever a pair appears or goes (an array of child algorithms, a hashed
/// child-pair cache freed and regrown, a manifold array), i.e. whenever two links come near each
/// other on the loop. This one keeps its child algorithms in a fixed array inside itself (the
/// dispatcher's pool holds it) and otherwise does what Bullet's pair of algorithms does for
/// compounds without a dynamic AABB tree, in the same order: refresh the children's manifolds;
/// for a compound against a convex shape, each child whose box overlaps the other's is run
/// against it (child first) and children that stopped overlapping lose their algorithm; for two
/// compounds A, B, each child a of A overlapping B's box runs B's children b whose boxes overlap
/// a's (b first, then a), as Bullet's nested compound algorithm does. So the contacts are those
/// Bullet's own algorithms make, without one level of recursion and without the allocations.
/// A compound with an AABB tree over its children (a holed box's four walls) is taken as a list
/// too: Bullet would first cull children whose local boxes miss the other shape's, which with
/// so few children only decides which separated child pairs get a narrowphase run. Compounds
/// with more children than fit fall back to Bullet's algorithms.
class CompoundPairAlgorithm final : public btActivatingCollisionAlgorithm {
 public:
  static constexpr int kMaxChildPairs = 16;

  CompoundPairAlgorithm(const btCollisionAlgorithmConstructionInfo& ci,
                        const btCollisionObjectWrapper* w0, const btCollisionObjectWrapper* w1);
  ~CompoundPairAlgorithm() override;
  CompoundPairAlgorithm(const CompoundPairAlgorithm&) = delete;
  CompoundPairAlgorithm& operator=(const CompoundPairAlgorithm&) = delete;

  /// Children of `shape` as this algorithm counts them (a convex shape is one).
  static int childCount(const btCollisionShape* shape) {
    return shape->isCompound() ? static_cast<const btCompoundShape*>(shape)->getNumChildShapes()
                               : 1;
  }
  static bool fits(const btCollisionShape* s0, const btCollisionShape* s1) {
    return childCount(s0) * childCount(s1) <= kMaxChildPairs;
  }

  void processCollision(const btCollisionObjectWrapper* w0, const btCollisionObjectWrapper* w1,
                        const btDispatcherInfo& info, btManifoldResult* out) override;
  btScalar calculateTimeOfImpact(btCollisionObject*, btCollisionObject*, const btDispatcherInfo&,
                                 btManifoldResult*) override;
  void getAllContactManifolds(btManifoldArray& manifolds) override;

  /// Ours for a pair whose children fit, Bullet's compound algorithms otherwise.
  struct CreateFunc final : btCollisionAlgorithmCreateFunc {
    btCompoundCollisionAlgorithm::CreateFunc bullet_compound;
    btCompoundCollisionAlgorithm::SwappedCreateFunc bullet_swapped;
    btCompoundCompoundCollisionAlgorithm::CreateFunc bullet_compound_compound;
    btCollisionAlgorithm* CreateCollisionAlgorithm(btCollisionAlgorithmConstructionInfo& ci,
                                                   const btCollisionObjectWrapper* w0,
                                                   const btCollisionObjectWrapper* w1) override;
  };

 private:
  btCollisionAlgorithm*& child(int i0, int i1);
  void destroy(btCollisionAlgorithm*& a);
  btCollisionAlgorithm* create(const btCollisionObjectWrapper* first,
                               const btCollisionObjectWrapper* second);
  void removeAll();
  void processCompoundConvex(const btCollisionObjectWrapper* cw, const btCollisionObjectWrapper* ow,
                             bool compound_is_0, const btDispatcherInfo& info,
                             btManifoldResult* out);
  void processCompoundCompound(const btCollisionObjectWrapper* wa,
                               const btCollisionObjectWrapper* wb, const btDispatcherInfo& info,
                               btManifoldResult* out);

  std::array<btCollisionAlgorithm*, kMaxChildPairs> children_{};
  int n1_{1};
  int live_{0};  // child algorithms in children_
  int revision0_{0}, revision1_{0};
};

}  // namespace hil::sim::bullet
