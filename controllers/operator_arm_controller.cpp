#include "controllers/operator_arm_controller.hpp"

#include <Eigen/Cholesky>

#include <limits>
#include <utility>

#include "controllers/pose_math.hpp"

namespace hil::controllers {

Vector6d wrenchToFrame(const Vector6d& S_F, const Isometry3d& X_SH) noexcept {
  const Eigen::Matrix3d R_HS = X_SH.linear().transpose();
  const Vector3d p_SH = X_SH.translation();
  Vector6d H_F;
  H_F.head<3>() = R_HS * S_F.head<3>();
  H_F.tail<3>() = R_HS * (S_F.tail<3>() - p_SH.cross(S_F.head<3>()));
  return H_F;
}

OperatorArmController::OperatorArmController(std::shared_ptr<const ArmModel> operator_model,
                                             std::string_view operator_sensor_link,
                                             std::string_view operator_hand_link,
                                             std::shared_ptr<const ArmModel> avatar_model,
                                             std::string_view avatar_hand_link,
                                             OperatorArmConfig config)
    : op_model_(std::move(operator_model)),
      op_data_(op_model_->makeData()),
      av_model_(std::move(avatar_model)),
      av_data_(av_model_->makeData()),
      op_sensor_(op_model_->frame(operator_sensor_link)),
      op_hand_(op_model_->frame(operator_hand_link)),
      av_hand_(av_model_->frame(avatar_hand_link)),
      config_(std::move(config)) {
  H_J_O_.setZero();
  H_J_A_.setZero();
}

const OperatorArmOutput& OperatorArmController::step(const OperatorArmInput& in) noexcept {
  const Vector7d q = toVector(in.arm.q);
  const Vector7d dq = toVector(in.arm.dq);
  const Vector6d S_F_raw = Eigen::Map<const Vector6d>(in.ft.S_F.data());
  const bool ft_ok = in.ft_valid && S_F_raw.allFinite();
  const bool wrench_ok = in.avatar_wrench_valid && in.H_F_avatar.allFinite();
  const bool q_avatar_ok = in.q_avatar_valid && in.q_avatar.allFinite();
  out_.input_fault = (in.ft_valid && !ft_ok) || (in.avatar_wrench_valid && !wrench_ok) ||
                     (in.q_avatar_valid && !q_avatar_ok);
  if (q_avatar_ok) {
    out_.terms.q_avatar = in.q_avatar;
  } else {
    out_.terms.q_avatar.setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  if (!q.allFinite() || !dq.allFinite()) {
    // Nothing sensible can be computed from a garbage state: command nothing (FCI's gravity
    // compensation holds the arm) and keep the last commanded pose for the avatar.
    out_.input_fault = true;
    out_.command.tau_J.fill(0.0);
    out_.terms.tau_cmd.setZero();
    out_.terms.tau_h.setZero();
    out_.terms.tau_lo.setZero();
    out_.terms.tau_la.setZero();
    out_.terms.tau_no.setZero();
    out_.terms.tau_co.setZero();
    out_.terms.alpha.setOnes();
    out_.terms.q_avatar_pred.setConstant(std::numeric_limits<double>::quiet_NaN());
    return out_;
  }
  const Isometry3d X_OH = op_model_->pose(op_data_, q, op_hand_);
  op_model_->bodyJacobian(op_data_, q, op_hand_, H_J_O_);

  // The commanded hand pose for the avatar: the operator's hand in R.
  out_.X_RH_d = config_.X_RO * X_OH;

  // tau_cmd = J^T F: sensor reading minus bias and mounted weight, moved into H.
  out_.terms.tau_cmd.setZero();
  out_.H_F_human.setZero();
  if (ft_ok) {
    const Isometry3d X_OS = op_model_->pose(op_data_, q, op_sensor_);
    const Vector3d g_S = X_OS.linear().transpose() * op_model_->gravity_O();
    const Vector6d S_F = config_.ft_calibration.compensate(S_F_raw, g_S);
    out_.H_F_human = wrenchToFrame(S_F, X_OS.inverse() * X_OH);
    out_.terms.tau_cmd = config_.force_gain * (H_J_O_.transpose() * out_.H_F_human);
  }

  // tau_h: the avatar's wrench, already in H.
  out_.terms.tau_h.setZero();
  if (wrench_ok) {
    out_.terms.tau_h = config_.feedback_gain * (H_J_O_.transpose() * in.H_F_avatar);
  }

  // tau_lo and alpha on the operator's own joints.
  const LimitAvoidanceResult lo =
      limitAvoidance(q, dq, op_model_->limits(), config_.operator_limits);
  out_.terms.tau_lo = lo.tau_lo;
  out_.terms.alpha = lo.alpha;

  // tau_la: predictive avatar model.
  out_.terms.tau_la.setZero();
  out_.tau_la_model.setZero();
  if (config_.predictive_model && q_avatar_ok) {
    // The commanded pose in the avatar arm's base: X_AH = X_RA^-1 X_RH.
    const Isometry3d X_AH_d = config_.X_RA.inverse() * out_.X_RH_d;
    Vector7d q_pred = in.q_avatar;  // model updated with the measured avatar joints
    for (int k = 0; k < config_.ik_iterations; ++k) {
      q_pred += av_model_->ikStep(av_data_, q_pred, X_AH_d, av_hand_, config_.ik_lambda);
    }
    out_.terms.q_avatar_pred = q_pred;
    // The avatar's joint velocity that following the operator's hand asks for: the hand's body
    // twist in H (the common hand frame, so the same twist for both hands) through the avatar
    // model's damped pseudo-inverse at the predicted joints, dq_A = J_A^T (J_A J_A^T +
    // lambda^2 I)^-1 J_O dq_O. Not the time derivative of q_avatar_pred: that one also carries
    // how fast the IK's answer moves as the avatar lags behind (up to 3 rad/s where the avatar
    // moved at 1 rad/s, scenarios/ci/operator-limit-avoidance), and its low-pass added the lag
    // that let the velocity term, a steep damper near the limit, drive the operator's wrist
    // into oscillation until FCI stopped it (joint_velocity_violation on 3 of seeds 1-10).
    av_model_->bodyJacobian(av_data_, q_pred, av_hand_, H_J_A_);
    const Matrix6d JJt = H_J_A_ * H_J_A_.transpose() +
                         config_.pinv_lambda * config_.pinv_lambda * Matrix6d::Identity();
    const Vector6d H_V_hand = H_J_O_ * dq;
    out_.dq_avatar_pred = H_J_A_.transpose() * JJt.ldlt().solve(H_V_hand);
    const LimitAvoidanceResult la =
        limitAvoidance(q_pred, out_.dq_avatar_pred, av_model_->limits(), config_.avatar_limits);
    out_.tau_la_model = la.tau_lo;
    if (!out_.tau_la_model.isZero()) {
      // (J_A^T)^+ tau = (J_A J_A^T + lambda^2 I)^-1 J_A tau: the hand-frame wrench that best
      // produces the avatar model's avoidance torque; J_O^T maps it onto the operator arm.
      const Vector6d H_F_la = JJt.ldlt().solve(H_J_A_ * out_.tau_la_model);
      out_.terms.tau_la = H_J_O_.transpose() * H_F_la;  // eq. tau_la
    }
  } else {
    out_.dq_avatar_pred.setZero();
    out_.terms.q_avatar_pred.setConstant(std::numeric_limits<double>::quiet_NaN());
  }

  // tau_no: elbow pull in the null space of the hand Jacobian (body Jacobian: same null space
  // as the zero Jacobian).
  const Vector7d tau_0 =
      config_.nullspace_stiffness * (config_.q_nullspace - q) - config_.nullspace_damping * dq;
  out_.terms.tau_no = projectToNullspace(H_J_O_, tau_0, config_.nullspace_lambda);

  // tau_co.
  op_model_->coriolis(op_data_, q, dq, out_.terms.tau_co);

  const Vector7d tau_o = out_.terms.alpha.cwiseProduct(out_.terms.tau_cmd) + out_.terms.tau_h +
                         out_.terms.tau_lo + out_.terms.tau_la + out_.terms.tau_no +
                         out_.terms.tau_co;  // eq. tau_o
  out_.command.tau_J = toArray(tau_o);
  out_.command.motion_finished = false;
  return out_;
}

}  // namespace hil::controllers
