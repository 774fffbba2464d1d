#include "controllers/avatar_arm_controller.hpp"

#include <Eigen/Cholesky>

#include <cmath>

#include <utility>

#include "controllers/pose_math.hpp"

namespace hil::controllers {

std::string_view toString(AvatarArmMode mode) noexcept {
  switch (mode) {
    case AvatarArmMode::kHold: return "hold";
    case AvatarArmMode::kInit: return "init";
    case AvatarArmMode::kTeleop: return "teleop";
    case AvatarArmMode::kStopped: return "stopped";
    case AvatarArmMode::kRecovering: return "recovering";
  }
  return "?";
}

AvatarArmController::AvatarArmController(std::shared_ptr<const ArmModel> model,
                                         std::string_view hand_link, AvatarArmConfig config)
    : model_(std::move(model)),
      data_(model_->makeData()),
      hand_(model_->frame(hand_link)),
      config_(std::move(config)) {
  O_J_H_.setZero();
}

void AvatarArmController::enter(AvatarArmMode to, TimeNs now, const char* reason) noexcept {
  log_.push({now, static_cast<std::uint8_t>(out_.mode), static_cast<std::uint8_t>(to), reason});
  out_.mode = to;
  mode_since_ = now;
}

bool commandFresh(const AvatarArmConfig& config, const AvatarArmCommandInput& input) noexcept {
  // Written so that a NaN age or arrival time is not fresh.
  return input.received && input.since_arrival <= config.stale_timeout &&
         input.age <= config.max_command_age;
}

namespace {
bool armStopped(RobotMode m) noexcept {
  return m == RobotMode::kReflex || m == RobotMode::kUserStopped ||
         m == RobotMode::kAutomaticErrorRecovery || m == RobotMode::kOther;
}
}  // namespace

const AvatarArmOutput& AvatarArmController::step(const ArmState& state,
                                                 const AvatarArmCommandInput& input) noexcept {
  const TimeNs now = state.time;
  const Vector7d q = toVector(state.q);
  const Vector7d dq = toVector(state.dq);
  out_.request_recovery = false;
  const bool state_ok = q.allFinite() && dq.allFinite();
  const bool goal_ok = input.X_OH_goal.matrix().allFinite() && std::isfinite(input.age) &&
                       std::isfinite(input.since_arrival);
  out_.input_fault = !state_ok || !goal_ok;
  if (!state_ok) {
    // No model evaluation on garbage: command nothing and let FCI's gravity compensation hold
    // the arm; the state machine resumes with the next finite state.
    out_.command.tau_J.fill(0.0);
    out_.terms.tau_cmd.setZero();
    out_.terms.tau_init.setZero();
    out_.terms.tau_na.setZero();
    out_.terms.tau_ca.setZero();
    return out_;
  }
  out_.X_OH = model_->pose(data_, q, hand_);

  if (first_step_) {
    // Start safe: hold where the arm is (paper: "after the initial start, the controller keeps
    // commanding the current arm pose").
    first_step_ = false;
    X_OH_hold_ = out_.X_OH;
    mode_since_ = now;
  }

  const bool fresh = goal_ok && commandFresh(config_, input);
  // The pose at the cut: the last cycle a command arrived in (see the header, "Stale commands").
  if (input.received && input.since_arrival <= 0.0) {
    X_OH_arrival_ = out_.X_OH;
    have_arrival_ = true;
  }
  const bool stopped = armStopped(state.robot_mode);

  // --- transitions ---------------------------------------------------------------------------
  switch (out_.mode) {
    case AvatarArmMode::kHold:
    case AvatarArmMode::kInit:
    case AvatarArmMode::kTeleop:
      if (stopped) {
        enter(AvatarArmMode::kStopped, now,
              state.robot_mode == RobotMode::kUserStopped ? "user stop" : "arm reflex");
      } else if (out_.mode == AvatarArmMode::kHold && fresh) {
        X_OH_start_ = X_OH_hold_;  // fade from the equilibrium we hold: no torque step
        enter(AvatarArmMode::kInit, now, "command received");
      } else if (out_.mode != AvatarArmMode::kHold && !fresh) {
        // Stop where the arm was when the last command arrived: not where it was told to go,
        // nor where it has got to since.
        X_OH_hold_ = have_arrival_ ? X_OH_arrival_ : out_.X_OH;
        enter(AvatarArmMode::kHold, now, input.received ? "command stale" : "no command");
      }
      break;
    case AvatarArmMode::kStopped:
      if (state.robot_mode != RobotMode::kUserStopped &&
          toSeconds(now - mode_since_) >= config_.recovery_delay) {
        out_.request_recovery = true;
        last_request_ = now;
        enter(AvatarArmMode::kRecovering, now, "recovery requested");
      }
      break;
    case AvatarArmMode::kRecovering:
      if (!stopped) {
        X_OH_hold_ = out_.X_OH;
        enter(AvatarArmMode::kHold, now, "arm recovered");
      } else if (state.robot_mode != RobotMode::kUserStopped &&
                 state.robot_mode != RobotMode::kAutomaticErrorRecovery &&
                 toSeconds(now - last_request_) >= config_.recovery_retry) {
        out_.request_recovery = true;
        last_request_ = now;
      }
      break;
  }
  // kInit can also complete in this cycle.
  double s = 1.0;
  if (out_.mode == AvatarArmMode::kInit) {
    s = config_.init_duration > 0.0 ? toSeconds(now - mode_since_) / config_.init_duration : 1.0;
    if (s >= 1.0) {
      s = 1.0;
      enter(AvatarArmMode::kTeleop, now, "init fade done");
    }
  }
  out_.init_progress =
      out_.mode == AvatarArmMode::kInit ? s : (out_.mode == AvatarArmMode::kTeleop ? 1.0 : 0.0);
  out_.stopped = out_.mode == AvatarArmMode::kStopped || out_.mode == AvatarArmMode::kRecovering;

  // --- torques -------------------------------------------------------------------------------
  out_.terms.tau_cmd.setZero();
  out_.terms.tau_init.setZero();
  out_.terms.tau_na.setZero();
  out_.terms.tau_ca.setZero();
  if (out_.stopped) {
    // The arm refuses commands while stopped; send zero so the first accepted command after
    // recovery starts from rest (libfranka's advice: tau_d = 0 at start).
    out_.X_OH_d = out_.X_OH;
    out_.command.tau_J.fill(0.0);
    return out_;
  }

  switch (out_.mode) {
    case AvatarArmMode::kHold: out_.X_OH_d = X_OH_hold_; break;
    case AvatarArmMode::kInit: out_.X_OH_d = interpolate(X_OH_start_, input.X_OH_goal, s); break;
    default: out_.X_OH_d = input.X_OH_goal; break;
  }

  model_->zeroJacobian(data_, q, hand_, O_J_H_);
  const Vector6d dx = O_J_H_ * dq;  // hand twist in O
  const Vector6d delta_p = poseError(out_.X_OH, out_.X_OH_d);
  // eq. tau_cmd: J^T (-S Delta p - D (J dq)); the same law toward the fading pose is tau_init.
  const Vector7d tau_spring = O_J_H_.transpose() * (-(config_.stiffness.asDiagonal() * delta_p) -
                                                    config_.damping.asDiagonal() * dx);
  if (out_.mode == AvatarArmMode::kTeleop) {
    out_.terms.tau_cmd = tau_spring;
  } else {
    out_.terms.tau_init = tau_spring;
  }

  // tau_na: elbow pull toward the convenient pose, in the null space of J.
  const Vector7d tau_0 =
      config_.nullspace_stiffness * (config_.q_nullspace - q) - config_.nullspace_damping * dq;
  out_.terms.tau_na = projectToNullspace(O_J_H_, tau_0, config_.singularity_damping);

  // tau_ca: Coriolis from the model.
  model_->coriolis(data_, q, dq, out_.terms.tau_ca);

  const Vector7d tau_a = out_.terms.tau_cmd + out_.terms.tau_init + out_.terms.tau_na +
                         out_.terms.tau_ca;  // eq. tau_a
  out_.command.tau_J = toArray(tau_a);
  out_.command.motion_finished = false;
  return out_;
}

}  // namespace hil::controllers
