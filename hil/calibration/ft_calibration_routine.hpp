// The F/T calibration procedure (paper, "Force-Torque Sensor Calibration"): move the arm through
// static poses, and in each, once it has settled, average the sensor's samples and note gravity
// in the sensor frame. calibrateFt() then estimates bias, mass and centre of mass.
//
// The routine is a loop step like a controller: it maps the arm state and the newest F/T sample
// to a joint torque command (a joint-space PD along a minimum-jerk path; gravity is the
// device's), so the same object runs against the simulated arm on the bench's clock or against
// a real arm on its own. Real-time: step() is noexcept and allocation-free (samples are
// reserved at construction).
#pragma once

#include <memory>
#include <string_view>
#include <vector>

#include "controllers/arm_model.hpp"
#include "controllers/device_types.hpp"
#include "controllers/ft_calibration.hpp"

namespace hil::calibration {

using controllers::ArmCommand;
using controllers::ArmState;
using controllers::Vector6d;
using controllers::Vector7d;
using controllers::WrenchSample;

struct FtCalibrationRoutineConfig {
  std::vector<Vector7d> poses;  ///< the static poses [rad]; defaultPoses() if empty
  double max_joint_speed{0.5};  ///< [rad/s] peak speed of the minimum-jerk moves
  double min_move_time{1.5};    ///< [s]
  double settle_time{1.0};      ///< [s] wait after arriving before sampling (sensor filter, sway)
  double settle_speed{0.005};   ///< [rad/s] every |dq| below this before sampling starts
  int samples_per_pose{100};    ///< averaged sensor samples (the paper: 100)
  /// Joint PD gains [Nm/rad], [Nm s/rad]. libfranka's joint impedance example uses
  /// {600, 600, 600, 600, 250, 150, 50} / {50, 50, 50, 50, 30, 25, 15}, which relies on the
  /// real joints' reflected rotor inertia; on link inertia alone (joint 7: about 0.006 kg m^2)
  /// kd = 15 is unstable at 1 kHz (kd dt / I = 2.5 > 2). These keep kd dt / I below 0.2 and
  /// the damping ratio above 1 on every joint of the URDF model.
  Vector7d kp{(Vector7d() << 600, 600, 600, 600, 100, 100, 20).finished()};
  Vector7d kd{(Vector7d() << 50, 50, 50, 50, 8, 8, 1).finished()};
};

/// 20 poses that turn the sensor through many orientations while the arm stays in front of
/// its base: joints 1-4 hold a comfortable posture, joints 5-7 sweep the wrist.
[[nodiscard]] std::vector<Vector7d> defaultCalibrationPoses();

class FtCalibrationRoutine {
 public:
  enum class Phase { kMoving, kSettling, kSampling, kDone };

  /// @param model the arm with the sensor frame on its chain (gravity in O from the mount); not
  ///   null, shared: the routine makes its own data
  /// @throws controllers::ModelError if `sensor_link` is not on the chain
  FtCalibrationRoutine(std::shared_ptr<const controllers::ArmModel> model,
                       std::string_view sensor_link, FtCalibrationRoutineConfig config = {});

  /// Real-time. One arm cycle: `sample` is the sensor's newest sample, `sample_is_new` whether
  /// it arrived since the last cycle (the sensor runs at 500 Hz, the arm at 1 kHz).
  [[nodiscard]] ArmCommand step(const ArmState& state, const WrenchSample& sample,
                                bool sample_is_new) noexcept;

  [[nodiscard]] bool done() const noexcept { return phase_ == Phase::kDone; }
  [[nodiscard]] Phase phase() const noexcept { return phase_; }
  [[nodiscard]] std::size_t poseIndex() const noexcept { return pose_; }
  [[nodiscard]] const std::vector<controllers::FtCalibrationSample>& samples() const noexcept {
    return samples_;
  }

 private:
  void startMove(const Vector7d& from, controllers::TimeNs now) noexcept;

  std::shared_ptr<const controllers::ArmModel> model_;
  controllers::ArmData data_;  // the routine's workspace for model_
  controllers::FrameId sensor_;
  FtCalibrationRoutineConfig config_;
  std::vector<controllers::FtCalibrationSample> samples_;
  Phase phase_{Phase::kMoving};
  std::size_t pose_{0};
  bool started_{false};
  Vector7d q_from_{Vector7d::Zero()};
  controllers::TimeNs move_start_{0};
  double move_duration_{1.0};
  controllers::TimeNs phase_start_{0};
  Vector6d sum_F_{Vector6d::Zero()};
  controllers::Vector3d sum_g_{controllers::Vector3d::Zero()};
  int count_{0};
};

}  // namespace hil::calibration
