// Bullet's multibody world without the multibody transform prediction nothing here reads.
// Private to hil::sim.
#pragma once

#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>

namespace hil::sim::bullet {

/// Bullet's multibody world without one pass per step that nothing here reads: predicting the
/// multibodies' link transforms for the step ahead (btMultiBodyDynamicsWorld::
/// predictMultiBodyTransforms, a full position integration and collider update per arm). They
/// only go to the colliders' interpolation transforms, which continuous collision detection
/// uses (this world runs the discrete one; the broadphase grows boxes by them for rigid bodies
/// only). Rigid bodies are still predicted as Bullet does.
class MultiBodyWorld final : public btMultiBodyDynamicsWorld {
 public:
  using btMultiBodyDynamicsWorld::btMultiBodyDynamicsWorld;

 protected:
  void predictUnconstraintMotion(btScalar time_step) override {
    btDiscreteDynamicsWorld::predictUnconstraintMotion(time_step);
  }
};

}  // namespace hil::sim::bullet
