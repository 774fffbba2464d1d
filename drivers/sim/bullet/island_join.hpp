// A constraint that joins two islands and adds no rows (World sizes Bullet's island arrays with
// it at construction). Private to hil::sim.
#pragma once

#include <BulletCollision/CollisionDispatch/btCollisionObject.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraint.h>

namespace hil::sim::bullet {

/// Joins the islands of two collision objects and adds no rows: World's constructor uses it to
/// size Bullet's island arrays (sizeSolverArrays).
class IslandJoin final : public btMultiBodyConstraint {
 public:
  IslandJoin(btMultiBody* mb, const btCollisionObject& a, const btCollisionObject& b)
      : btMultiBodyConstraint(mb, nullptr, -1, -1, 0, false, MULTIBODY_CONSTRAINT_FIXED),
        a_(a),
        b_(b) {}
  void finalizeMultiDof() override {}
  int getIslandIdA() const override { return a_.getIslandTag(); }
  int getIslandIdB() const override { return b_.getIslandTag(); }
  void createConstraintRows(btMultiBodyConstraintArray&, btMultiBodyJacobianData&,
                            const btContactSolverInfo&) override {}
  void debugDraw(btIDebugDraw*) override {}

 private:
  const btCollisionObject& a_;
  const btCollisionObject& b_;
};

}  // namespace hil::sim::bullet
