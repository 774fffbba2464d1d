// World::spawnObject: a parked dynamic object, once spawned, is a full dynamic body: it falls
// under gravity and comes to rest on what is below it (regression: Bullet files a body built
// massless as static and never integrates it, so spawned objects used to hang where spawned).
#include <gtest/gtest.h>

#include "drivers/sim/world.hpp"

namespace hil::sim {
namespace {

TEST(SimSpawn, ASpawnedBallFallsOntoTheBoxBelowIt) {
  WorldDescription d;
  ObjectDescription floor;
  floor.name = "floor";
  floor.shape = ShapeKind::kBox;
  floor.size = Vector3d(1.0, 1.0, 0.1);  // top at z = 0.05
  d.objects.push_back(floor);
  ObjectDescription ball;
  ball.name = "ball";
  ball.shape = ShapeKind::kSphere;
  ball.size = Vector3d(0.02, 0, 0);
  ball.mass = 0.1;
  ball.parked = true;
  d.objects.push_back(ball);
  World w(d);
  const BodyId id = w.body("ball");
  Isometry3d X = Isometry3d::Identity();
  X.translation() = Vector3d(0.1, 0.0, 0.25);  // 0.18 m of free fall to the floor
  w.spawnObject(id, X);
  // Free fall: after 0.1 s it has dropped g t^2 / 2 = 49 mm (explicit Euler: 49.5 mm).
  for (int k = 0; k < 100; ++k) w.step();
  EXPECT_NEAR(w.pose(id).translation().z(), 0.25 - 0.5 * 9.81 * 0.01, 1e-3);
  // Resting on the floor after 2 s: centre one radius above the top.
  for (int k = 0; k < 1900; ++k) w.step();
  EXPECT_NEAR(w.pose(id).translation().z(), 0.05 + 0.02, 1.5e-3);
  EXPECT_NEAR(w.pose(id).translation().x(), 0.1, 1e-3);
}

}  // namespace
}  // namespace hil::sim
