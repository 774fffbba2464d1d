// The arm bench's arithmetic, kept apart from the routine so it can be checked by hand
// (tests/arm_bench_test.cpp): the Panda's documented joint limits, the margin of a joint to
// the nearer limit, statistics of the state's time stamps, and the gentle move's profile.
// Everything here is real-time: noexcept, fixed-size, no allocation.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "controllers/device_types.hpp"

namespace hil::bench {

/// [any unit] the start of a running minimum (its negative: of a maximum).
inline constexpr double kInf = std::numeric_limits<double>::infinity();

using controllers::TimeNs;

// The Panda's joint limits as FCI documents them (docs: control-parameters-joint-panda.csv,
// "Limits for Panda"; also libfranka.md, section 5). The bench checks a device against these,
// not against a URDF: a wrong URDF is one of the things a bench should catch.
inline constexpr std::array<double, 7> kPandaQMin{-2.8973, -1.7628, -2.8973, -3.0718,
                                                  -2.8973, -0.0175, -2.8973};  ///< [rad]
inline constexpr std::array<double, 7> kPandaQMax{2.8973, 1.7628, 2.8973, -0.0698,
                                                  2.8973, 3.7525, 2.8973};  ///< [rad]
inline constexpr std::array<double, 7> kPandaDqMax{2.175, 2.175, 2.175, 2.175,
                                                   2.61,  2.61,  2.61};           ///< [rad/s]
inline constexpr std::array<double, 7> kPandaTauMax{87, 87, 87, 87, 12, 12, 12};  ///< [Nm]
inline constexpr double kPandaTauRateMax = 1000.0;  ///< |dtau_d/dt|, FCI's one hard rule [Nm/s]
inline constexpr TimeNs kFciPeriodNs = 1'000'000;   ///< FCI's state period, 1 kHz [ns]

enum class LimitStatus : std::uint8_t { kOk, kNear, kBeyond };

[[nodiscard]] constexpr const char* toString(LimitStatus s) noexcept {
  switch (s) {
    case LimitStatus::kOk: return "ok";
    case LimitStatus::kNear: return "near";
    case LimitStatus::kBeyond: return "beyond";
  }
  return "?";
}

/// Where one joint stands between its limits.
struct JointLimitMargin {
  double to_lower_rad{0};     ///< q - q_min [rad] (negative: below the lower limit)
  double to_upper_rad{0};     ///< q_max - q [rad] (negative: above the upper limit)
  double margin_rad{0};       ///< the smaller of the two [rad]
  double margin_fraction{0};  ///< margin_rad / (q_max - q_min) [-]
  bool nearer_is_upper{false};
  LimitStatus status{LimitStatus::kOk};
};

/// kBeyond when q is outside [q_min, q_max]; kNear when it is within `near_fraction` of the
/// range (q_max - q_min) of the nearer limit; else kOk. Needs q_max > q_min.
[[nodiscard]] inline JointLimitMargin jointLimitMargin(double q, double q_min, double q_max,
                                                       double near_fraction) noexcept {
  JointLimitMargin m;
  m.to_lower_rad = q - q_min;
  m.to_upper_rad = q_max - q;
  m.nearer_is_upper = m.to_upper_rad < m.to_lower_rad;
  m.margin_rad = std::min(m.to_lower_rad, m.to_upper_rad);
  m.margin_fraction = m.margin_rad / (q_max - q_min);
  if (m.margin_rad < 0.0) {
    m.status = LimitStatus::kBeyond;
  } else if (m.margin_fraction < near_fraction) {
    m.status = LimitStatus::kNear;
  } else {
    m.status = LimitStatus::kOk;
  }
  return m;
}

/// Running mean and sample standard deviation (Welford), with min, max and max |x|: a long
/// stream keeps no samples.
struct RunningStats {
  std::uint64_t n{0};
  double mean{0};
  double m2{0};
  double min{kInf};
  double max{-kInf};
  double max_abs{0};
  void add(double x) noexcept {
    ++n;
    const double d = x - mean;
    mean += d / static_cast<double>(n);
    m2 += d * (x - mean);
    min = std::min(min, x);
    max = std::max(max, x);
    max_abs = std::max(max_abs, std::fabs(x));
  }
  [[nodiscard]] double stddev() const noexcept {
    return n > 1 ? std::sqrt(m2 / static_cast<double>(n - 1)) : 0.0;
  }
};

/// Statistics of a stream of time stamps [ns] against a nominal period: the intervals between
/// consecutive stamps (mean, jitter = their standard deviation, max), the rate over the span,
/// and the stamps missing on the nominal grid (an interval of k periods hides k - 1 of them:
/// FCI's stamps count milliseconds, so a lost packet shows as a 2 ms step).
class StampStatistics {
 public:
  explicit constexpr StampStatistics(TimeNs period_ns) noexcept : period_ns_(period_ns) {}

  /// A stamp equal to the last one is a state seen twice and is not counted; an earlier one
  /// is counted as out of order (a device bug) and otherwise ignored.
  void add(TimeNs t) noexcept {
    if (count_ > 0) {
      if (t == last_) return;
      if (t < last_) {
        ++out_of_order_;
        return;
      }
      const TimeNs dt = t - last_;
      interval_ms_.add(static_cast<double>(dt) * 1e-6);
      const std::int64_t periods = (dt + period_ns_ / 2) / period_ns_;  // rounded
      if (periods > 1) missing_ += static_cast<std::uint64_t>(periods - 1);
    } else {
      first_ = t;
    }
    last_ = t;
    ++count_;
  }

  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  [[nodiscard]] std::uint64_t missing() const noexcept { return missing_; }
  [[nodiscard]] std::uint64_t outOfOrder() const noexcept { return out_of_order_; }
  [[nodiscard]] const RunningStats& intervalMs() const noexcept { return interval_ms_; }
  /// Intervals per second of span: (count - 1) / (last - first) [Hz]; 0 with fewer than 2.
  [[nodiscard]] double rateHz() const noexcept {
    return count_ > 1
               ? static_cast<double>(count_ - 1) / (static_cast<double>(last_ - first_) * 1e-9)
               : 0.0;
  }

 private:
  TimeNs period_ns_;
  std::uint64_t count_{0};
  std::uint64_t missing_{0};
  std::uint64_t out_of_order_{0};
  TimeNs first_{0};
  TimeNs last_{0};
  RunningStats interval_ms_;
};

/// The quintic blend s(u) = 10 u^3 - 15 u^4 + 6 u^5 on u in [0, 1] and ds/du: zero velocity
/// and acceleration at both ends, so a move made of such segments starts and stops smoothly
/// (and a joint impedance law following it starts from zero torque). Peak ds/du = 15/8 at u = 1/2.
struct Blend {
  double s{0};
  double ds_du{0};
};
[[nodiscard]] inline Blend quinticBlend(double u) noexcept {
  u = std::clamp(u, 0.0, 1.0);
  const double u2 = u * u;
  const double u3 = u2 * u;
  return {u3 * (10.0 - 15.0 * u + 6.0 * u2), 30.0 * u2 * (1.0 - 2.0 * u + u2)};
}

/// The gentle move of one joint: offset 0 -> +A in T, +A -> -A in 2 T, -A -> 0 in T, then held
/// at 0 for `hold_s`. Every segment's peak speed is 15/8 A / T (the middle one covers 2 A in
/// 2 T), so the plan's peak speed is known before it runs.
struct SwingProfile {
  double amplitude_rad{0.05};  ///< A [rad]
  double segment_s{1.0};       ///< T [s]
  double hold_s{0.5};          ///< held at the start position after the swing [s]

  [[nodiscard]] double durationS() const noexcept { return 4.0 * segment_s + hold_s; }
  [[nodiscard]] double peakVelocity() const noexcept { return 1.875 * amplitude_rad / segment_s; }

  /// Offset from the start [rad] and its rate [rad/s] at `t_s` [s] since the move began.
  void sample(double t_s, double& offset_rad, double& velocity_rad_s) const noexcept {
    const double T = segment_s;
    const double A = amplitude_rad;
    double from = 0, to = 0, t0 = 0, len = T;
    if (t_s < T) {
      from = 0, to = A, t0 = 0, len = T;
    } else if (t_s < 3.0 * T) {
      from = A, to = -A, t0 = T, len = 2.0 * T;
    } else if (t_s < 4.0 * T) {
      from = -A, to = 0, t0 = 3.0 * T, len = T;
    } else {
      offset_rad = 0.0;
      velocity_rad_s = 0.0;
      return;
    }
    const Blend b = quinticBlend((t_s - t0) / len);
    offset_rad = from + (to - from) * b.s;
    velocity_rad_s = (to - from) * b.ds_du / len;
  }
};

}  // namespace hil::bench
