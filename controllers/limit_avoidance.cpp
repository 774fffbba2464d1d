#include "controllers/limit_avoidance.hpp"

#include <algorithm>
#include <cmath>

namespace hil::controllers {

namespace {
// beta (1/d - 1/t) for 0 < d < t, saturated; 0 for d >= t; the saturation for d <= 0.
double hyperbolic(double d, double t, double beta, double sat) noexcept {
  if (d >= t) return 0.0;
  if (d <= 0.0) return sat;
  return std::min(beta * (1.0 / d - 1.0 / t), sat);
}
}  // namespace

LimitAvoidanceResult limitAvoidance(const Vector7d& q, const Vector7d& dq,
                                    const JointLimits& limits,
                                    const LimitAvoidanceConfig& config) noexcept {
  LimitAvoidanceResult r;
  for (int i = 0; i < kArmDof; ++i) {
    const double to_upper = limits.q_max[i] - q[i];
    const double to_lower = q[i] - limits.q_min[i];
    const bool upper_closer = to_upper < to_lower;
    r.d_p[i] = upper_closer ? to_upper : to_lower;
    r.d_v[i] = limits.dq_max[i] - std::abs(dq[i]);

    const double push_p = hyperbolic(r.d_p[i], config.t_p, config.beta_p, config.tau_sat[i]);
    const double push_v = hyperbolic(r.d_v[i], config.t_v, config.beta_v, config.tau_sat[i]);
    // Position: away from the closer limit. Velocity: against the motion.
    const double tau_p = upper_closer ? -push_p : push_p;
    const double tau_v = dq[i] > 0.0 ? -push_v : (dq[i] < 0.0 ? push_v : 0.0);
    r.tau_lo[i] = tau_p + tau_v;

    const double ratio = std::min(r.d_p[i] / config.t_p, r.d_v[i] / config.t_v);
    r.alpha[i] = std::clamp(2.0 * ratio - 1.0, 0.0, 1.0);  // eq. alpha
  }
  return r;
}

}  // namespace hil::controllers
