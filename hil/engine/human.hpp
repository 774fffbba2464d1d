// The modelled human of one operator side (SCENARIOS.md "The modelled human"): the scripted
// palm trajectory and finger flexion, and the spring-damper by which the hand pulls the
// operator arm's handle toward that trajectory. The operator's wrist F/T sensor measures that
// pull, so the operator controller sees what it would see with a person in the loop.
//
//   f = K (p_d - p) - D v                     [N]   (S: station frame)
//   m = K_r log(R_d R^T) - D_r omega          [Nm]
//
// Trajectory: keyframes in S, linear in position and slerp in rotation between them; held
// before the first and after the last. `pose: start` is the palm's pose at t = 0; an `offset` is
// relative to the start position and keeps the orientation of the keyframe before it (the start
// orientation for the first). A first keyframe later than t = 0 is reached from the start pose.
// A recorded motion (CSV: t, x, y, z, qx, qy, qz, qw, 5 flexions; `#` comments and a header line
// allowed) is the same thing with a keyframe per row, absolute in S.
//
// Real-time: sample() and wrench() are noexcept and allocation-free.
#pragma once

#include <array>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "controllers/types.hpp"
#include "hil/scenario/scenario.hpp"

namespace hil::engine {

using controllers::Isometry3d;
using controllers::Vector3d;

/// A recorded motion file with a mistake: the message names file and line.
class MotionFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PalmKeyframe {
  double t{0.0};                            ///< [s]
  Isometry3d X_SH{Isometry3d::Identity()};  ///< palm pose in the station frame S
};

struct FlexionKeyframe {
  double t{0.0};                    ///< [s]
  std::array<double, 5> flexion{};  ///< 0 open .. 1 closed, thumb .. pinky
};

/// What the human wants at one instant.
struct HumanTarget {
  Isometry3d X_SH_d{Isometry3d::Identity()};  ///< palm target in S
  std::array<double, 5> flexion{};            ///< 0 .. 1
};

/// The spring-damper's output, in S.
struct HumanWrench {
  Vector3d S_f{Vector3d::Zero()};  ///< [N] on the handle, at the palm centre
  Vector3d S_m{Vector3d::Zero()};  ///< [Nm]
};

class ModelledHuman {
 public:
  /// Not real-time. `X_SH_start` is the operator palm at t = 0.
  /// @throws MotionFileError for a recorded motion that cannot be read.
  ModelledHuman(const scenario::OperatorSide& script, const Isometry3d& X_SH_start);

  /// Real-time. The target at time t [s].
  [[nodiscard]] HumanTarget sample(double t) const noexcept;

  /// Real-time. The spring-damper toward `target` from the palm's pose `X_SH` and its velocities
  /// `S_v` [m/s], `S_omega` [rad/s] (all in S).
  [[nodiscard]] HumanWrench wrench(const HumanTarget& target, const Isometry3d& X_SH,
                                   const Vector3d& S_v, const Vector3d& S_omega) const noexcept;

  /// Real-time. A VR controller's trigger at t: held within one of the script's intervals.
  [[nodiscard]] bool triggerHeld(double t) const noexcept;
  /// Real-time. Its hand-pose button at t: held for kButtonHoldS after each press.
  [[nodiscard]] bool buttonHeld(double t) const noexcept;
  static constexpr double kButtonHoldS = 0.1;  ///< [s] a thumb's press

  [[nodiscard]] const std::vector<PalmKeyframe>& palmKeyframes() const noexcept { return palm_; }

 private:
  std::vector<PalmKeyframe> palm_;
  std::vector<FlexionKeyframe> fingers_;
  double k_, d_, k_r_, d_r_;
  std::vector<std::array<double, 2>> trigger_;
  std::vector<double> button_;
};

/// Reads a recorded motion (CSV) into keyframes. Not real-time.
/// @throws MotionFileError "<file>:<line>: <what>".
void readMotionFile(const std::filesystem::path& file, std::vector<PalmKeyframe>& palm,
                    std::vector<FlexionKeyframe>& fingers);

}  // namespace hil::engine
