// `hil calibrate-ft` in simulation: the procedure must recover the simulated sensor's bias and
// the mass and centre of mass of what the URDF mounts after the sensor frame (summed here
// straight from the URDF with urdfdom, independently of the arm model and of Bullet).
#include "hil/calibration/calibrate_sim.hpp"

#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <functional>

namespace hil::calibration {
namespace {

const char* const kUrdf = HIL_SOURCE_DIR "/fixtures/urdf/panda_ft_hand.urdf";

// Mass [kg] and centre of mass [m] in the frame of `root` of every link below it.
std::pair<double, Eigen::Vector3d> subtreeMass(const urdf::ModelInterface& model,
                                               const std::string& root) {
  double mass = 0.0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  std::function<void(const urdf::Link&, const Eigen::Isometry3d&)> walk =
      [&](const urdf::Link& link, const Eigen::Isometry3d& X_RL) {
        if (link.inertial) {
          const auto& p = link.inertial->origin.position;
          mass += link.inertial->mass;
          moment += link.inertial->mass * (X_RL * Eigen::Vector3d(p.x, p.y, p.z));
        }
        for (const auto& joint : link.child_joints) {
          const auto& o = joint->parent_to_joint_origin_transform;
          Eigen::Isometry3d X_LC = Eigen::Isometry3d::Identity();
          X_LC.translation() << o.position.x, o.position.y, o.position.z;
          X_LC.linear() = Eigen::Quaterniond(o.rotation.w, o.rotation.x, o.rotation.y, o.rotation.z)
                              .toRotationMatrix();
          walk(*model.getLink(joint->child_link_name), X_RL * X_LC);
        }
      };
  walk(*model.getLink(root), Eigen::Isometry3d::Identity());
  return {mass, moment / mass};
}

TEST(CalibrateSim, RecoversBiasAndMountedLoad) {
  const auto model = urdf::parseURDFFile(kUrdf);
  ASSERT_TRUE(model);
  const auto [mass, com_S] = subtreeMass(*model, "ft_sensor_frame");
  ASSERT_GT(mass, 0.5);  // the fixture mounts a hand after the sensor

  SimCalibrationOptions options;
  options.urdf_path = kUrdf;
  options.sensor_bias = {2.5, -1.2, 4.0, 0.08, -0.05, 0.02};
  options.seed = 3;
  const SimCalibrationRun run = calibrateSimulatedSensor(options);
  const controllers::FtCalibration& c = run.result.calibration;
  EXPECT_EQ(run.poses, 20);
  EXPECT_NEAR(c.mass, mass, 0.02 * mass);             // the 2 %
  EXPECT_NEAR((c.com_S - com_S).norm(), 0.0, 0.005);  // 5 mm
  EXPECT_NEAR(c.force_bias.x(), 2.5, 0.05);
  EXPECT_NEAR(c.force_bias.y(), -1.2, 0.05);
  EXPECT_NEAR(c.force_bias.z(), 4.0, 0.05);
  EXPECT_NEAR(c.torque_bias.x(), 0.08, 0.005);
  EXPECT_NEAR(c.torque_bias.y(), -0.05, 0.005);
  EXPECT_NEAR(c.torque_bias.z(), 0.02, 0.005);
  // Static poses, averaged: residuals at the level of the sensor noise (0.05 N per sample).
  EXPECT_LT(run.result.rms_force_residual, 0.1);
  RecordProperty("simulated_seconds", std::to_string(run.simulated_s));
}

}  // namespace
}  // namespace hil::calibration
