// Stand-in for libfranka 0.9's <franka/model.h> (see robot.h here for what the stand-in is).
// The subset the FCI driver uses, with libfranka 0.9.2's declarations: Frame, Model(Network&)
// (what Robot::loadModel() builds), Model::zeroJacobian and Model::coriolis with 0.9.2's
// signatures (coriolis(const RobotState&) and coriolis(q, dq, I_total, m_total, F_x_Ctotal); the
// load-argument overload of older releases is gone), and the private ModelLibrary it holds.
// Behind it, by the robot's connection (robot.h):
//  - over the wire: the served model library itself (hil/devices/franka_model/), fetched with
//    LoadModelLibrary and dlopen()ed as libfranka does, called with the state's q, F_T_EE and
//    total load (O_J_J1..O_J_J9, c_NE); so the driver's model is the robot's by construction;
//  - in-process: the simulated arm's own model (SimArm::model(): the Panda plus its mounted
//    hand, end effector = flange), evaluated with the Model's own data; the load arguments are
//    accepted and not used, because that model already carries its load. Test support only.
#pragma once

#include <array>
#include <memory>

#include <franka/robot_state.h>

namespace franka {

class Network;
class ModelLibrary;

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
  /// @throw ModelException if the model library cannot be loaded.
  explicit Model(franka::Network& network);
  Model(Model&& model) noexcept;
  Model& operator=(Model&& model) noexcept;
  ~Model() noexcept;

  /// 6x7, column-major, reference point at the frame's origin, base frame axes.
  std::array<double, 42> zeroJacobian(Frame frame, const franka::RobotState& robot_state) const;
  /// c = C(q, dq) dq [Nm], with the total load the state reports (libfranka 0.9's).
  std::array<double, 7> coriolis(const franka::RobotState& robot_state) const noexcept;
  /// The same at explicit q, dq and total load (libfranka 0.9's second overload).
  std::array<double, 7> coriolis(const std::array<double, 7>& q, const std::array<double, 7>& dq,
                                 const std::array<double, 9>& I_total,                     // NOLINT
                                 double m_total, const std::array<double, 3>& F_x_Ctotal)  // NOLINT
      const noexcept;

  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

 private:
  std::unique_ptr<ModelLibrary> library_;
};

}  // namespace franka
