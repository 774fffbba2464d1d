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

/// A holed box (a 60 mm square plate, 20 mm thick, with a 20 mm square hole) lying flat, and
/// a peg (cylinder r 8 mm, upright) dropped onto it from 5 cm: centred it falls through the
/// hole onto the floor; 15 mm off-centre (more than the 2 mm clearance) it rests on the plate.
double dropPeg(double offset_x) {
  WorldDescription d;
  ObjectDescription floor;
  floor.name = "floor";
  floor.size = Vector3d(1.0, 1.0, 0.1);  // top at z = 0.05
  d.objects.push_back(floor);
  ObjectDescription plate;
  plate.name = "plate";
  plate.size = Vector3d(0.06, 0.06, 0.02);
  plate.hole = Eigen::Vector2d(0.02, 0.02);
  plate.X_WB.translation() = Vector3d(0, 0, 0.20);  // static, top at 0.21, in the air
  d.objects.push_back(plate);
  ObjectDescription peg;
  peg.name = "peg";
  peg.shape = ShapeKind::kCylinder;
  peg.size = Vector3d(0.008, 0.05, 0);
  peg.mass = 0.05;
  peg.X_WB.translation() = Vector3d(offset_x, 0, 0.21 + 0.025 + 0.05);
  d.objects.push_back(peg);
  World w(d);
  for (int k = 0; k < 1500; ++k) w.step();
  return w.pose(w.body("peg")).translation().z();
}

TEST(SimSpawn, APegFallsThroughTheHoleOnlyWhenItIsAligned) {
  EXPECT_NEAR(dropPeg(0.0), 0.05 + 0.025, 2e-3);    // on the floor: top 0.05 + half its length
  EXPECT_NEAR(dropPeg(0.015), 0.21 + 0.025, 2e-3);  // on the plate: top 0.21 + half its length
}

TEST(SimSpawn, AHoledBoxHasTheInertiaOfItsWalls) {
  // Plate 60 x 60 x 20 mm with a 20 x 20 mm hole, 0.16 kg: density 0.16 / (72e-6 - 8e-6)
  // = 2500 kg/m^3. I_zz of the solid minus the hole's: rho t (a^4 - b^4) / 6 with a = 0.06,
  // b = 0.02: 2500 x 0.02 x (12.96e-6 - 0.16e-6) / 6 = 1.0667e-4 kg m^2. Spun about z by a
  // 1 mN m torque for 0.1 s it turns at 0.1e-3 / 1.0667e-4 = 0.9375 rad/s.
  WorldDescription d;
  d.gravity_W.setZero();
  ObjectDescription plate;
  plate.name = "plate";
  plate.size = Vector3d(0.06, 0.06, 0.02);
  plate.hole = Eigen::Vector2d(0.02, 0.02);
  plate.mass = 0.16;
  d.objects.push_back(plate);
  World w(d);
  const BodyId id = w.body("plate");
  for (int k = 0; k < 100; ++k) {
    w.applyExternalTorque(id, Vector3d(0, 0, 1e-3));
    w.step();
  }
  EXPECT_NEAR(w.angularVelocity(id).z(), 0.9375, 0.9375 * 0.01);
}

}  // namespace
}  // namespace hil::sim
