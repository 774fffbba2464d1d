// Stand-in for libfranka 0.9's <franka/model.h> (see robot.h here for what the stand-in is).
// The subset the FCI driver uses: Frame, Robot::loadModel(), Model::zeroJacobian and
// Model::coriolis with libfranka 0.9.2's signatures (include/franka/model.h of the 0.9.2 tag:
// coriolis(const RobotState&) and coriolis(q, dq, I_total, m_total, F_x_Ctotal); the
// load-argument overload of older releases is gone). Behind it, the simulated arm's own model
// (SimArm::model(): the Panda plus its mounted hand, end effector = flange), evaluated with the
// Model's own data: the load arguments are accepted and not used, because the simulated arm's
// model already carries its load. Test support only.
//
// Not (yet) the served model library (hil/devices/franka_model/, what a real libfranka loads
// from the FCI server): backing this Model by dlopen() of that file would need the stand-in's
// RobotState to carry what libfranka's does and this one leaves out (F_T_EE, and m_total,
// F_x_Ctotal, I_total = the URDF's parts beyond the flange, plus setLoad's), so that c_NE and
// O_J_J9 get the load and the EE the simulated arm folds into its own model. When the stand-in
// talks FCI over the wire (issue 16, item 6), Robot::loadModel() should fetch the library with
// LoadModelLibrary as libfranka does, which makes the driver's model the served one by
// construction; tests/served_fci_model_test.cpp already shows the library on the served state
// agreeing with the served arm's model at 1e-9.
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
  std::unique_ptr<franka_shim::ModelWorkspace> workspace_;  // the arm's model and our data
};

}  // namespace franka
