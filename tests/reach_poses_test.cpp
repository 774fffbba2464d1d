// The reach study's generated pose set (hil reach, Table I) has the properties its
// documentation states, checked here independently of how it is drawn.
#include <gtest/gtest.h>

#include "hil/cli/reach_command.hpp"

namespace hil::cli {
namespace {

TEST(ReachPoses, TheSetIsTheDocumentedMixOfSeatedLeftHandPoses) {
  const std::vector<ReachPose> poses = reachPoses(2959, 1);
  ASSERT_EQ(poses.size(), 2959U);
  const controllers::Vector3d shoulder(0.0, 0.19, 0.45 + 0.58);  // world frame [m]
  std::size_t extended = 0;
  controllers::Vector3d mean = controllers::Vector3d::Zero();
  for (const ReachPose& p : poses) {
    const double d = (p.X_WH.translation() - shoulder).norm();
    EXPECT_LE(d, 0.62 + 1e-12);
    const Eigen::Matrix3d R = p.X_WH.linear();
    EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-9);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-9);
    if (p.extended) {
      ++extended;
      EXPECT_GE(d, 0.55);
      // Fingers along the arm: hand x within a degree of the shoulder -> palm direction.
      EXPECT_GT(R.col(0).dot((p.X_WH.translation() - shoulder).normalized()), 0.9998);
    } else {
      mean += p.X_WH.translation();
    }
  }
  // 3 in every 20: 147 full blocks of 20 and 3 of the last 19.
  EXPECT_EQ(extended, 147U * 3U + 3U);
  mean /= static_cast<double>(poses.size() - extended);
  // About (0.38, 0.15, 0.30) above the seat; the 0.62 m sphere trims the far tail a little.
  EXPECT_NEAR(mean.x(), 0.38, 0.02);
  EXPECT_NEAR(mean.y(), 0.15, 0.02);
  EXPECT_NEAR(mean.z(), 0.45 + 0.30, 0.02);
}

TEST(ReachPoses, TheSeedDecidesTheSet) {
  const auto a = reachPoses(50, 1), b = reachPoses(50, 1), c = reachPoses(50, 2);
  EXPECT_TRUE(a[17].X_WH.isApprox(b[17].X_WH, 0.0));
  EXPECT_FALSE(a[17].X_WH.isApprox(c[17].X_WH, 1e-6));
}

}  // namespace
}  // namespace hil::cli
