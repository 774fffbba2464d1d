// Resting dynamic objects go to sleep (they then cost the step nothing), and everything that
// should move them still does: a push (applyExternalForce), a scripted move (setObjectPose) and
// a body that hits them. A sleeping body that ignored any of these would behave as if it were
// welded to the table, which no criterion about the object's pose would forgive.
#include <gtest/gtest.h>

#include <algorithm>

#include "drivers/sim/world.hpp"

namespace hil::sim {
namespace {

/// A 1 m floor (top at z = 0), a 0.5 kg, 50 mm cube resting on it at the origin, and a parked
/// 0.1 kg ball. Floor friction `mu_floor` (Bullet multiplies it with the cube's 0.8).
struct RestingCube {
  /// Steps `rest_steps` (default 4 s: longer than Bullet's 2 s deactivation time after the
  /// cube has settled, so it sleeps).
  explicit RestingCube(double mu_floor, int rest_steps = 4000) : world(describe(mu_floor)) {
    cube = world.body("cube");
    ball = world.body("ball");
    for (int k = 0; k < rest_steps; ++k) world.step();
  }
  static WorldDescription describe(double mu_floor) {
    WorldDescription d;
    ObjectDescription floor;
    floor.name = "floor";
    floor.size = Vector3d(1.0, 1.0, 0.1);
    floor.X_WB.translation() = Vector3d(0, 0, -0.05);
    floor.surface.friction = mu_floor;
    d.objects.push_back(floor);
    ObjectDescription cube;
    cube.name = "cube";
    cube.size = Vector3d(0.05, 0.05, 0.05);
    cube.mass = 0.5;
    cube.X_WB.translation() = Vector3d(0, 0, 0.025);
    d.objects.push_back(cube);
    ObjectDescription ball;
    ball.name = "ball";
    ball.shape = ShapeKind::kSphere;
    ball.size = Vector3d(0.01, 0, 0);
    ball.mass = 0.1;
    ball.parked = true;
    d.objects.push_back(ball);
    return d;
  }
  World world;
  BodyId cube{}, ball{};
};

TEST(SimSleep, ARestingCubeIsAtRestWhereItWasPut) {
  RestingCube s(0.8);
  // Asleep, Bullet zeroes its velocity; awake or asleep it must sit on the floor.
  EXPECT_EQ(s.world.velocity(s.cube).norm(), 0.0);
  EXPECT_NEAR(s.world.pose(s.cube).translation().z(), 0.025, 1.5e-3);
}

TEST(SimSleep, APushMovesASleepingCube) {
  // Frictionless floor: F = 1 N on 0.5 kg for 0.5 s. Semi-implicit Euler at h = 1 ms gives
  // x_n = h^2 (F/m) n (n+1) / 2 = 0.2505 m after n = 500 steps (F t^2 / 2m = 0.25 m).
  RestingCube s(0.0);
  const Vector3d p0 = s.world.pose(s.cube).translation();
  for (int k = 0; k < 500; ++k) {
    s.world.applyExternalForce(s.cube, Vector3d(1.0, 0, 0), s.world.pose(s.cube).translation());
    s.world.step();
  }
  EXPECT_NEAR(s.world.pose(s.cube).translation().x() - p0.x(), 0.2505, 2e-3);
  EXPECT_NEAR(s.world.velocity(s.cube).x(), 1.0, 1e-2);  // a t = 2 m/s^2 * 0.5 s
}

TEST(SimSleep, AScriptedMoveLiftsASleepingCubeAndItFalls) {
  RestingCube s(0.8);
  Isometry3d X = s.world.pose(s.cube);
  X.translation().z() = 0.025 + 0.1;  // 0.1 m above the floor
  s.world.setObjectPose(s.cube, X);
  // Free fall for 0.1 s: g t^2 / 2 = 49 mm (semi-implicit Euler: 49.5 mm).
  for (int k = 0; k < 100; ++k) s.world.step();
  EXPECT_NEAR(s.world.pose(s.cube).translation().z(), 0.125 - 0.0495, 1e-3);
}

/// Drops the ball from 0.2 m (2 m/s at impact) so that it lands 5 mm inside the cube's top
/// edge, and returns the cube's peak speed over the next second [m/s].
double dropBallOnCube(RestingCube& s) {
  Isometry3d X = Isometry3d::Identity();
  X.translation() = Vector3d(0.02, 0.0, 0.05 + 0.2 + 0.01);
  s.world.spawnObject(s.ball, X);
  double v_cube_max = 0.0;
  for (int k = 0; k < 1000; ++k) {
    s.world.step();
    v_cube_max = std::max(v_cube_max, s.world.velocity(s.cube).norm());
  }
  return v_cube_max;
}

TEST(SimSleep, ABallDroppedOnASleepingCubeJoltsItAsItWouldAnAwakeOne) {
  // The reference: the same drop 0.3 s after the start, before the cube can have slept.
  // A cube left asleep would be an immovable wall and keep exactly zero velocity.
  RestingCube asleep(0.8);
  const double v_asleep = dropBallOnCube(asleep);
  RestingCube awake(0.8, 300);
  const double v_awake = dropBallOnCube(awake);
  EXPECT_GT(v_awake, 1e-4);  // the drop does jolt a cube
  EXPECT_GT(v_asleep, 0.5 * v_awake);
  EXPECT_LT(v_asleep, 2.0 * v_awake);
  EXPECT_NEAR(asleep.world.pose(asleep.cube).translation().z(), 0.025, 2e-3);
}

}  // namespace
}  // namespace hil::sim
