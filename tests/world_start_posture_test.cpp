// The bimanual world's start posture (fixtures/worlds/bimanual.yaml initial_q): every palm is
// where the file's comments say, palm down with the fingers forward, so both stations start in
// the same hand orientation and the operator's offsets map 1:1 onto the avatar.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <string>

#include "drivers/sim/world.hpp"

namespace {

using hil::sim::World;

struct Palm {
  const char* link;
  double x, y, z;  // [m] in the world (the operator station's origin is at x = -3)
};

TEST(WorldStartPosture, PalmsDownFingersForwardAtTheStatedPoints) {
  World world(
      hil::sim::loadWorldFile(std::string(HIL_SOURCE_DIR) + "/fixtures/worlds/bimanual.yaml"));
  const Palm palms[] = {{"avatar/right_hand_frame", 0.55, -0.25, 0.92},
                        {"avatar/left_hand_frame", 0.55, 0.25, 0.92},
                        {"operator/right_hand_frame", -3.0 + 0.30, -0.20, 0.85},
                        {"operator/left_hand_frame", -3.0 + 0.30, 0.20, 0.85}};
  // Palm down, fingers forward: hand x = world x, hand z (palm normal) = -world z.
  const Eigen::Matrix3d R_expected = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  for (const Palm& p : palms) {
    const auto X = world.pose(world.body(p.link));
    EXPECT_NEAR(X.translation().x(), p.x, 1e-3) << p.link;
    EXPECT_NEAR(X.translation().y(), p.y, 1e-3) << p.link;
    EXPECT_NEAR(X.translation().z(), p.z, 1e-3) << p.link;
    const double angle = Eigen::AngleAxisd(X.linear() * R_expected.transpose()).angle();
    EXPECT_LT(angle, 2e-3) << p.link;
  }
}

}  // namespace
