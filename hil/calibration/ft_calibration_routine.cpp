#include "hil/calibration/ft_calibration_routine.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "controllers/pose_math.hpp"

namespace hil::calibration {

using controllers::toSeconds;

std::vector<Vector7d> defaultCalibrationPoses() {
  // Joint 5 in five steps over +-2 rad, joint 6 in four steps over 0.4..2.5 rad, joint 7
  // alternating by 1.2 rad: the sensor's z axis points down, sideways, forward and up across
  // the set, and rotates about itself, so gravity takes many directions in the sensor frame.
  std::vector<Vector7d> poses;
  const double q5[5] = {-2.0, -1.0, 0.0, 1.0, 2.0};
  const double q6[4] = {0.4, 1.1, 1.8, 2.5};
  for (int j = 0; j < 4; ++j) {
    for (int i = 0; i < 5; ++i) {
      Vector7d q;
      q << 0.0, -0.3, 0.0, -2.0, q5[i], q6[j], ((i + j) % 2 == 0 ? -0.4 : 0.8) + 0.3 * j;
      poses.push_back(q);
    }
  }
  return poses;
}

FtCalibrationRoutine::FtCalibrationRoutine(std::shared_ptr<const controllers::ArmModel> model,
                                           std::string_view sensor_link,
                                           FtCalibrationRoutineConfig config)
    : model_(std::move(model)),
      data_(model_->makeData()),
      sensor_(model_->frame(sensor_link)),
      config_(std::move(config)) {
  if (config_.poses.empty()) config_.poses = defaultCalibrationPoses();
  samples_.reserve(config_.poses.size());
}

void FtCalibrationRoutine::startMove(const Vector7d& from, controllers::TimeNs now) noexcept {
  q_from_ = from;
  move_start_ = now;
  const double distance = (config_.poses[pose_] - from).cwiseAbs().maxCoeff();
  // Minimum-jerk peak speed is 1.875 distance / T.
  move_duration_ = std::max(config_.min_move_time, 1.875 * distance / config_.max_joint_speed);
  phase_ = Phase::kMoving;
  phase_start_ = now;
}

ArmCommand FtCalibrationRoutine::step(const ArmState& state, const WrenchSample& sample,
                                      bool sample_is_new) noexcept {
  const Vector7d q = controllers::toVector(state.q);
  const Vector7d dq = controllers::toVector(state.dq);
  const controllers::TimeNs now = state.time;
  if (!started_) {
    started_ = true;
    startMove(q, now);
  }

  // Desired joint position and velocity along the minimum-jerk path of the current move:
  // s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5.
  const Vector7d& q_goal = config_.poses[std::min(pose_, config_.poses.size() - 1)];
  Vector7d q_d = q_goal, dq_d = Vector7d::Zero();
  if (phase_ == Phase::kMoving) {
    const double tau = std::clamp(toSeconds(now - move_start_) / move_duration_, 0.0, 1.0);
    const double s = tau * tau * tau * (10 - 15 * tau + 6 * tau * tau);
    const double ds = 30 * tau * tau * (1 - 2 * tau + tau * tau) / move_duration_;
    q_d = q_from_ + s * (q_goal - q_from_);
    dq_d = ds * (q_goal - q_from_);
    if (tau >= 1.0) {
      phase_ = Phase::kSettling;
      phase_start_ = now;
    }
  } else if (phase_ == Phase::kSettling) {
    if (toSeconds(now - phase_start_) >= config_.settle_time &&
        dq.cwiseAbs().maxCoeff() < config_.settle_speed) {
      phase_ = Phase::kSampling;
      sum_F_.setZero();
      sum_g_.setZero();
      count_ = 0;
    }
  } else if (phase_ == Phase::kSampling && sample_is_new) {
    const controllers::Isometry3d X_OS = model_->pose(data_, q, sensor_);
    sum_F_ += Eigen::Map<const Vector6d>(sample.S_F.data());
    sum_g_ += X_OS.linear().transpose() * model_->gravity_O();
    if (++count_ >= config_.samples_per_pose) {
      samples_.push_back({sum_g_ / count_, sum_F_ / count_});
      ++pose_;
      if (pose_ >= config_.poses.size()) {
        phase_ = Phase::kDone;
      } else {
        startMove(q, now);
      }
    }
  }

  ArmCommand command;
  Vector7d c;
  model_->coriolis(data_, q, dq, c);
  const Vector7d tau = config_.kp.cwiseProduct(q_d - q) + config_.kd.cwiseProduct(dq_d - dq) + c;
  command.tau_J = controllers::toArray(tau);
  return command;
}

}  // namespace hil::calibration
