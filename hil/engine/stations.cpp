#include "hil/engine/stations.hpp"

#include <cmath>
#include <limits>

#include "controllers/pose_math.hpp"

namespace hil::engine {
namespace {

using controllers::Isometry3d;
using controllers::Vector6d;
using controllers::Vector7d;

constexpr double kDt = 1e-3;  // [s] the arm loops' period

bool finite(const std::array<double, 6>& v) noexcept {
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

double ageOf(TimeNs now, TimeNs sent) noexcept { return static_cast<double>(now - sent) * 1e-9; }

/// libfranka rate-limits the commanded torque on the client side (limitRate); the bench does
/// the same for every arm, so a simulated arm sees what the real one would. The last value
/// follows what the arm actually got.
Vector7d rateLimited(const std::array<double, 7>& tau_d, Vector7d& tau_last) noexcept {
  // (rate_limit_from_state: tau_last was just set from the arm's state; see the configs.)
  const Vector7d tau = controllers::limitTorqueRate(controllers::toVector(tau_d), tau_last, kDt);
  tau_last = tau;
  return tau;
}

/// What the arm got last cycle, as it reports it (FCI's tau_J_d); zero outside a motion.
Vector7d receivedTorque(const controllers::ArmState& arm) noexcept {
  return arm.robot_mode == controllers::RobotMode::kMove ? controllers::toVector(arm.tau_J_d)
                                                         : Vector7d::Zero();
}

}  // namespace

bool fresh(SampleWatch& watch, std::uint32_t sequence, TimeNs now, double timeout_s) noexcept {
  if (watch.last_change < 0 || sequence != watch.last_sequence) {
    watch.last_sequence = sequence;
    watch.last_change = now;
  }
  return ageOf(now, watch.last_change) <= timeout_s;
}

// --- operator ----------------------------------------------------------------------------------

OperatorSideStation::OperatorSideStation(
    drivers::Arm& arm, drivers::FtSensor& ft, drivers::Glove* glove,
    std::shared_ptr<const controllers::ArmModel> operator_model,
    std::shared_ptr<const controllers::ArmModel> avatar_model, OperatorSideConfig config)
    : arm_(arm),
      ft_(ft),
      glove_(glove),
      config_(std::move(config)),
      controller_(std::move(operator_model), config_.sensor_link, config_.hand_link, avatar_model,
                  config_.avatar_hand_link, config_.arm),
      mapping_(config_.hand_mapping),
      brakes_(config_.hand_mapping.brakes),
      out_(&idle_out_),
      vr_(config_.vr_open, config_.vr_closed),
      avatar_model_(std::move(avatar_model)) {
  cycle_.down_age = std::numeric_limits<double>::infinity();
  if (config_.vr_controller) {
    avatar_data_.emplace(avatar_model_->makeData());
    avatar_hand_frame_ = avatar_model_->frame(config_.avatar_hand_link);
  }
}

bool OperatorSideStation::stepVr(TimeNs now, link::UpMessage& up) noexcept {
  // Mode 3: nothing is rendered (no tau_h, no brakes) and the arm is never written, so it stays
  // idle on its brakes; the controller starts from the avatar hand's measured pose.
  OperatorCycle& c = cycle_;
  c.glove_ok = false;
  c.rendering = false;
  c.brakes = controllers::GloveCommand{};
  c.terms = controllers::OperatorArmTerms{};
  if (!vr_.started()) {
    if (!c.avatar_fresh) return false;  // the avatar holds until its pose is known
    const Isometry3d X_OH =
        avatar_model_->pose(*avatar_data_, controllers::toVector(down_->q), avatar_hand_frame_);
    vr_.start(config_.arm.X_RA * X_OH);
  }
  const Isometry3d& X_RH_d = vr_.update(vr_in_);
  c.vr_following = vr_.following();
  c.vr_closed = vr_.closed();
  hand_ = vr_.handCommand();
  up.seq = ++seq_;
  up.sent = now;
  up.X_RH_d = controllers::toColumnMajor(X_RH_d);
  up.hand = hand_;
  up.hand_valid = true;
  return true;
}

bool OperatorSideStation::step(TimeNs now, const std::optional<link::DownMessage>& down,
                               link::UpMessage& up) noexcept {
  OperatorCycle& c = cycle_;
  c.arm_ok = arm_.read(now, c.arm).ok();
  const drivers::Status ft_status = ft_.read(now, c.ft);
  c.ft_ok = ft_status.ok() && fresh(ft_watch_, c.ft.sequence, now, config_.ft_timeout) &&
            finite(c.ft.S_F);
  if (down) {
    down_ = down;
    down_arrived_ = now;
  }
  c.down_age = down_ ? ageOf(now, down_->sent) : std::numeric_limits<double>::infinity();
  // Judged on arrival, as the avatar judges its commands (controllers/avatar_arm_controller.hpp,
  // "Stale commands"): latency is not an outage, a gap of stale_timeout is.
  c.down_since_arrival =
      down_ ? ageOf(now, down_arrived_) : std::numeric_limits<double>::infinity();
  c.avatar_fresh = down_.has_value() && c.down_since_arrival <= config_.stale_timeout &&
                   c.down_age <= config_.max_data_age;

  if (config_.vr_controller) return stepVr(now, up);

  // Glove -> hand command; finger currents -> brakes. Without fresh avatar data no brake
  // stays engaged: a brake that cannot be released by the avatar would trap the finger.
  c.glove_ok = glove_ != nullptr && glove_->read(now, c.glove).ok();
  if (c.glove_ok) {
    hand_ = mapping_.map(c.glove);
    hand_valid_ = true;
  } else {
    hand_valid_ = false;
  }
  if (c.avatar_fresh && config_.hand_feedback) {
    c.brakes = brakes_.update(down_->fingers);
  } else {
    brakes_.releaseAll();
    c.brakes = brakes_.command();
  }
  if (glove_ != nullptr) (void)glove_->write(now, c.brakes);

  if (!c.arm_ok) return false;  // nothing to command; FCI stops an arm that is not written

  controllers::OperatorArmInput in;
  in.arm = c.arm;
  in.ft = c.ft;
  in.ft_valid = c.ft_ok;
  if (c.avatar_fresh) {
    in.H_F_avatar = Eigen::Map<const Vector6d>(down_->H_F.data());
    in.avatar_wrench_valid = down_->wrench_valid && !down_->arm_stopped;
    in.q_avatar = controllers::toVector(down_->q);
    in.q_avatar_valid = true;
  }
  c.rendering = in.avatar_wrench_valid;
  c.H_F_avatar = in.H_F_avatar;
  out_ = &controller_.step(in);
  c.terms = out_->terms;
  c.command = out_->command;
  if (config_.rate_limit_from_state) tau_last_ = receivedTorque(c.arm);
  c.command.tau_J = controllers::toArray(rateLimited(out_->command.tau_J, tau_last_));
  if (!arm_.write(now, c.command).ok()) tau_last_.setZero();  // see the avatar's

  up.seq = ++seq_;
  up.sent = now;
  up.X_RH_d = controllers::toColumnMajor(out_->X_RH_d);
  up.hand = hand_;
  up.hand_valid = hand_valid_;
  return true;
}

// --- avatar ------------------------------------------------------------------------------------

AvatarSideStation::AvatarSideStation(drivers::Arm& arm, drivers::FtSensor& ft, drivers::Hand* hand,
                                     std::shared_ptr<const controllers::ArmModel> model,
                                     AvatarSideConfig config)
    : arm_(arm),
      ft_(ft),
      hand_(hand),
      config_(std::move(config)),
      model_(std::move(model)),
      data_(model_->makeData()),
      controller_(model_, config_.hand_link, config_.arm),
      mapping_(config_.hand_mapping),
      out_(&idle_out_) {
  const controllers::ArmModel& m = *model_;
  sensor_frame_ = m.frame(config_.sensor_link);
  const controllers::FrameId hand_frame = m.frame(config_.hand_link);
  // Everything beyond the sensor is rigid, so X_SH is the same in every configuration.
  const Vector7d q0 = Vector7d::Zero();
  X_SH_ = m.pose(data_, q0, sensor_frame_).inverse() * m.pose(data_, q0, hand_frame);
}

bool AvatarSideStation::step(TimeNs now, const std::optional<link::UpMessage>& up,
                             link::DownMessage& down) noexcept {
  AvatarCycle& c = cycle_;
  c.arm_ok = arm_.read(now, c.arm).ok();
  if (up) {
    up_ = up;
    up_arrived_ = now;
  }
  c.command_received = up_.has_value();
  c.command_age = up_ ? ageOf(now, up_->sent) : std::numeric_limits<double>::infinity();
  c.command_since_arrival = up_ ? ageOf(now, up_arrived_) : std::numeric_limits<double>::infinity();
  controllers::AvatarArmCommandInput in;
  in.received = c.command_received;
  in.age = c.command_age;
  in.since_arrival = c.command_since_arrival;
  const bool command_fresh = controllers::commandFresh(config_.arm, in);
  if (up_) c.X_RH_d = controllers::toIsometry(up_->X_RH_d);

  // Wrist F/T: bias and hand weight removed (gravity in S from the measured pose), then the
  // wrench moved to the hand frame H, where the operator renders it (paper: common hand frame).
  const drivers::Status ft_status = ft_.read(now, c.ft);
  c.ft_ok = ft_status.ok() && fresh(ft_watch_, c.ft.sequence, now, config_.ft_timeout) &&
            finite(c.ft.S_F) && c.arm_ok;
  if (c.ft_ok) {
    const controllers::ArmModel& m = *model_;
    const Isometry3d X_OS = m.pose(data_, controllers::toVector(c.arm.q), sensor_frame_);
    const controllers::Vector3d g_S = X_OS.linear().transpose() * m.gravity_O();
    const Vector6d S_F =
        config_.ft_calibration.compensate(Eigen::Map<const Vector6d>(c.ft.S_F.data()), g_S);
    c.H_F = controllers::wrenchToFrame(S_F, X_SH_);
  } else {
    c.H_F.setZero();
  }

  // Hand at its own rate: newest command from the operator, then the state for the feedback.
  if (hand_ != nullptr && now >= next_hand_) {
    next_hand_ = now + config_.hand_period;
    if (up_ && up_->hand_valid && command_fresh) {
      c.hand_command = up_->hand;
      (void)hand_->write(now, c.hand_command);
    }
    c.hand_ok = hand_->read(now, c.hand).ok();
  }

  if (c.arm_ok) {
    in.X_OH_goal = config_.X_RA.inverse() * c.X_RH_d;
    out_ = &controller_.step(c.arm, in);
    c.terms = out_->terms;
    if (out_->request_recovery) (void)arm_.requestAutomaticErrorRecovery();
    c.command = out_->command;
    if (config_.rate_limit_from_state) tau_last_ = receivedTorque(c.arm);
    c.command.tau_J = controllers::toArray(rateLimited(out_->command.tau_J, tau_last_));
    c.wrote = arm_.write(now, c.command).ok();
    // A refused command (reflex, user stop) did not reach the arm: the next one starts from
    // zero, as the arm's own torque after a restart does.
    if (!c.wrote) tau_last_.setZero();
  } else {
    c.wrote = false;
  }

  down.seq = ++seq_;
  down.sent = now;
  for (int i = 0; i < 6; ++i) down.H_F[static_cast<std::size_t>(i)] = c.H_F[i];
  down.wrench_valid = c.ft_ok;
  down.q = c.arm.q;
  down.fingers = c.hand_ok ? mapping_.feedback(c.hand) : controllers::FingerFeedback{};
  down.avatar_mode = static_cast<std::uint8_t>(out_->mode);
  down.arm_stopped = out_->stopped || !c.arm_ok;
  return true;
}

}  // namespace hil::engine
