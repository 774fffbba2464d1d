// Operator arm control (paper, section "Operator Arm Control"):
//
//   tau_o = alpha tau_cmd + tau_h + tau_lo + tau_la + tau_no + tau_co            (eq. tau_o)
//
//  tau_cmd = J^T F          J the body Jacobian at the hand frame H, F the operator's wrench
//                           from the wrist F/T sensor with bias and mounted weight removed,
//                           moved into H                                          (eq. tau_cmd)
//  tau_h   = J^T F_avatar   the avatar's measured wrench, already in H, same mapping
//  tau_lo  = limit avoidance on the operator arm's own joints (limit_avoidance.hpp); alpha
//            scales tau_cmd per joint near a limit so the arm does not oscillate
//  tau_la  = J_O^T (J_A^T)^+ tau_la-model                                           (eq. tau_la)
//            the predictive avatar model: a model of the avatar arm, reset each cycle to the
//            measured avatar joint positions, is moved by IK toward the commanded hand pose;
//            its velocities are a low-pass filtered derivative; the same limit avoidance on
//            that prediction, mapped through the hand frame, warns the operator of avatar
//            limits before the delayed avatar reaches them
//  tau_no  = null-space pull of the elbow toward a convenient pose
//  tau_co  = Coriolis from the operator arm's model
//
// Gravity is not here: FCI adds it. Also produced: the commanded hand pose for the avatar, in
// the station's reference frame R (the same frame on both sides, so poses map 1:1).
//
// Bad input: non-finite inputs never reach the torque; see OperatorArmOutput::input_fault.
//
// Real-time: step() is noexcept and allocation-free.
#pragma once

#include <limits>
#include <memory>
#include <string_view>

#include "controllers/arm_model.hpp"
#include "controllers/device_types.hpp"
#include "controllers/ft_calibration.hpp"
#include "controllers/limit_avoidance.hpp"
#include "controllers/types.hpp"

namespace hil::controllers {

struct OperatorArmConfig {
  FtCalibration ft_calibration;  ///< of the operator's wrist sensor (glove + adapter mounted)
  double force_gain{1.0};        ///< scale of tau_cmd (1 = the paper's J^T F)
  double feedback_gain{1.0};     ///< scale of tau_h
  LimitAvoidanceConfig operator_limits;
  LimitAvoidanceConfig avatar_limits;
  bool predictive_model{true};    ///< tau_la on or off (off: the scenario that shows why it's on)
  int ik_iterations{3};           ///< DLS steps from the measured avatar q toward the command
  double ik_lambda{0.05};         ///< DLS damping
  double pinv_lambda{0.05};       ///< damping of (J_A^T)^+ near singularities
  double nullspace_lambda{0.01};  ///< damping of the null-space projector (see avatar's)
  /// Convenient operator elbow pose for the null-space pull [rad].
  Vector7d q_nullspace{(Vector7d() << 0.0, -0.3, 0.0, -1.8, 0.0, 1.6, 0.785).finished()};
  double nullspace_stiffness{3.0};          ///< [Nm/rad]
  double nullspace_damping{0.5};            ///< [Nm s/rad]
  Isometry3d X_RO{Isometry3d::Identity()};  ///< operator arm base O in the reference frame R
  Isometry3d X_RA{Isometry3d::Identity()};  ///< avatar arm base A in the avatar's frame R
  double dt{0.001};                         ///< [s] loop period
};

struct OperatorArmInput {
  ArmState arm;                           ///< the operator arm
  WrenchSample ft;                        ///< the operator wrist sensor, raw, in its frame S
  bool ft_valid{false};                   ///< false (stale or disconnected sensor): tau_cmd = 0
  Vector6d H_F_avatar{Vector6d::Zero()};  ///< avatar's external wrench in H [N, Nm]
  bool avatar_wrench_valid{false};
  Vector7d q_avatar{Vector7d::Zero()};  ///< measured avatar joints, as last received [rad]
  bool q_avatar_valid{false};
};

/// The terms of eq. tau_o as one cycle computed them (the signals operator/<side>/ctrl/*):
/// tau_o = alpha tau_cmd + tau_h + tau_lo + tau_la + tau_no + tau_co, element-wise in alpha.
struct OperatorArmTerms {
  Vector7d tau_cmd{Vector7d::Zero()};  ///< J^T F, before alpha [Nm]
  Vector7d alpha{Vector7d::Ones()};    ///< per-joint scale of tau_cmd, in [0, 1]
  Vector7d tau_h{Vector7d::Zero()};    ///< rendered avatar wrench [Nm]
  Vector7d tau_lo{Vector7d::Zero()};   ///< the operator arm's own limit avoidance [Nm]
  Vector7d tau_la{Vector7d::Zero()};   ///< the predictive avatar model's avoidance [Nm]
  Vector7d tau_no{Vector7d::Zero()};   ///< null-space pull [Nm]
  Vector7d tau_co{Vector7d::Zero()};   ///< Coriolis [Nm]
  /// Predicted next avatar joints [rad]; NaN in a cycle without a prediction (model off, no
  /// avatar joints received).
  Vector7d q_avatar_pred{Vector7d::Constant(std::numeric_limits<double>::quiet_NaN())};
  /// The measured avatar joints the model was updated with this cycle, as received over the
  /// link (its input, not a term) [rad]; NaN without fresh finite avatar joints. Beside
  /// q_avatar_pred it shows how far the prediction runs ahead of the measurement (Fig. 6).
  Vector7d q_avatar{Vector7d::Constant(std::numeric_limits<double>::quiet_NaN())};
};

struct OperatorArmOutput {
  ArmCommand command;                         ///< tau_o, to the arm (gravity excluded)
  Isometry3d X_RH_d{Isometry3d::Identity()};  ///< commanded hand pose for the avatar, in R
  Vector6d H_F_human{Vector6d::Zero()};       ///< operator's compensated wrench in H [N, Nm]
  OperatorArmTerms terms;
  Vector7d tau_la_model{Vector7d::Zero()};  ///< avoidance torque on the avatar model [Nm]
  /// The avatar's joint velocity the operator's hand motion asks for, at q_avatar_pred [rad/s]
  Vector7d dq_avatar_pred{Vector7d::Zero()};
  /// Some input was not finite this cycle and was left out: the arm state (then the command is
  /// zero torque and X_RH_d keeps its last value), the F/T sample (no tau_cmd), the avatar's
  /// wrench (no tau_h) or joints (no tau_la).
  bool input_fault{false};
};

class OperatorArmController {
 public:
  /// Both models are shared and not null (the bench passes the avatar arm's model, the one
  /// that arm's own controller uses); the controller makes its own data for each.
  /// @param operator_model the operator arm, chain base -> hand frame (sensor on the chain)
  /// @param avatar_model the avatar arm of the same side, chain base -> hand frame
  /// @throws ModelError if a named link is not on its chain.
  OperatorArmController(std::shared_ptr<const ArmModel> operator_model,
                        std::string_view operator_sensor_link, std::string_view operator_hand_link,
                        std::shared_ptr<const ArmModel> avatar_model,
                        std::string_view avatar_hand_link, OperatorArmConfig config = {});

  /// Real-time. One 1 kHz cycle.
  const OperatorArmOutput& step(const OperatorArmInput& input) noexcept;

  [[nodiscard]] const OperatorArmConfig& config() const noexcept { return config_; }
  OperatorArmConfig& config() noexcept { return config_; }

 private:
  std::shared_ptr<const ArmModel> op_model_;
  ArmData op_data_;  // workspace for op_model_
  std::shared_ptr<const ArmModel> av_model_;
  ArmData av_data_;  // workspace for av_model_: the predictive avatar model's IK
  FrameId op_sensor_;
  FrameId op_hand_;
  FrameId av_hand_;
  OperatorArmConfig config_;
  OperatorArmOutput out_;
  Jacobian H_J_O_;  // operator body Jacobian at H
  Jacobian H_J_A_;  // avatar model body Jacobian at H
};

/// Real-time. Moves a wrench measured at the sensor origin, expressed in S, to the origin of
/// H, expressed in H: f_H = R_SH^T f_S, t_H = R_SH^T (t_S - p_SH x f_S).
[[nodiscard]] Vector6d wrenchToFrame(const Vector6d& S_F, const Isometry3d& X_SH) noexcept;

}  // namespace hil::controllers
