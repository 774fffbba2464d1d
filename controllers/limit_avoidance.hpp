// Joint limit avoidance (paper, "Operator Arm Control"):
//
//   tau_lo-position^i = beta_p (1/d_p^i - 1/t_p)  if d_p^i < t_p, else 0
//   tau_lo-velocity^i = beta_v (1/d_v^i - 1/t_v)  if d_v^i < t_v, else 0
//   tau_lo = tau_lo-position + tau_lo-velocity                                    (eq. avoidance)
//   alpha  = max(0, min(1, 2 min(d_p / t_p, d_v / t_v) - 1))                        (eq. alpha)
//
// d_p is joint i's distance to its closer position limit, d_v the distance of |dq| to the
// velocity limit; t_p = 10 deg and t_v = 40 deg/s are the activation thresholds. The position
// torque pushes away from the closer limit, the velocity torque against the motion. The
// hyperbola grows without bound as d -> 0, so each joint's torque is saturated at tau_sat (and
// a joint already past its limit gets tau_sat, pushing back).
//
// Real-time: noexcept, fixed-size.
#pragma once

#include "controllers/arm_model.hpp"
#include "controllers/types.hpp"

namespace hil::controllers {

struct LimitAvoidanceConfig {
  double t_p{0.17453292519943295};  ///< [rad] 10 deg
  double t_v{0.6981317007977318};   ///< [rad/s] 40 deg/s
  double beta_p{1.0};               ///< [Nm rad]
  double beta_v{2.0};               ///< [Nm rad/s]
  /// Per-joint saturation of each term [Nm]: a quarter of the Panda's torque limits.
  Vector7d tau_sat{(Vector7d() << 20, 20, 20, 20, 3, 3, 3).finished()};
};

struct LimitAvoidanceResult {
  Vector7d tau_lo{Vector7d::Zero()};  ///< [Nm]
  Vector7d alpha{Vector7d::Ones()};   ///< scale of tau_cmd per joint, in [0, 1]
  Vector7d d_p{Vector7d::Zero()};     ///< [rad] distance to the closer position limit
  Vector7d d_v{Vector7d::Zero()};     ///< [rad/s] distance of |dq| to its limit
};

/// Real-time.
[[nodiscard]] LimitAvoidanceResult limitAvoidance(const Vector7d& q, const Vector7d& dq,
                                                  const JointLimits& limits,
                                                  const LimitAvoidanceConfig& config) noexcept;

}  // namespace hil::controllers
