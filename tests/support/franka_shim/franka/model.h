// Stand-in for libfranka 0.9's <franka/model.h> (see robot.h here for what the stand-in is).
// The subset the FCI driver uses: Frame, Robot::loadModel(), Model::zeroJacobian and
// Model::coriolis with libfranka's signatures. Behind it, the simulated arm's own model
// (SimArm::model(): the Panda plus its mounted hand, end effector = flange), evaluated with the
// Model's own data: the load arguments of coriolis() are accepted and not used, because the
// simulated arm's model already carries its load. Test support only.
#pragma once

#include <array>
#include <memory>

#include <franka/robot_state.h>

namespace franka_shim {
class SimRobot;
struct ModelWorkspace;
}  // namespace franka_shim

namespace franka {

enum class Frame {
  kJoint1,
  kJoint2,
  kJoint3,
  kJoint4,
  kJoint5,
  kJoint6,
  kJoint7,
  kFlange,
  kEndEffector
};

class Model {
 public:
  explicit Model(franka_shim::SimRobot& robot);
  Model(Model&& model) noexcept;
  Model& operator=(Model&& model) noexcept;
  ~Model() noexcept;

  /// 6x7, column-major, reference point at the frame's origin, base frame axes.
  std::array<double, 42> zeroJacobian(Frame frame, const franka::RobotState& robot_state) const;
  /// c = C(q, dq) dq [Nm].
  std::array<double, 7> coriolis(const franka::RobotState& robot_state,
                                 const std::array<double, 9>& load_inertia, double load_mass,
                                 const std::array<double, 3>& F_x_Cload)  // NOLINT
      const noexcept;

  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

 private:
  std::unique_ptr<franka_shim::ModelWorkspace> workspace_;  // the arm's model and our data
};

}  // namespace franka
