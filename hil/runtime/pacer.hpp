// Wall-clock pacing with absolute deadlines, for --realtime runs and for real devices that the
// bench clocks.
//
// Deadlines are absolute (start + k * period / factor on CLOCK_MONOTONIC, slept to with
// clock_nanosleep(TIMER_ABSTIME)), so a late wake-up shortens the next wait instead of
// shifting every later cycle: the error never accumulates. Each wake-up's lateness is recorded
// in fixed storage (no allocation per cycle); a cycle that wakes after its successor's
// deadline counts as an overrun.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "controllers/device_types.hpp"

namespace hil::runtime {

using controllers::TimeNs;

/// Lateness statistics of a paced loop [ns]. Histogram buckets are powers of two of
/// microseconds: bucket 0 is < 1 us, bucket k is [2^(k-1), 2^k) us, the last one is open.
struct JitterStats {
  static constexpr std::size_t kBuckets = 16;
  std::uint64_t cycles{0};
  std::uint64_t overruns{0};  ///< woke up after the next cycle's deadline
  TimeNs max_late{0};
  double mean_late{0.0};
  double sum_sq_late{0.0};
  std::array<std::uint64_t, kBuckets> histogram{};

  void record(TimeNs late, TimeNs period) noexcept;
  [[nodiscard]] double rmsLate() const noexcept;
  /// Lateness below which `fraction` of cycles woke (bucket upper edge) [ns].
  [[nodiscard]] TimeNs percentileUpperBound(double fraction) const noexcept;
};

/// Monotonic wall time [ns].
[[nodiscard]] TimeNs monotonicNow() noexcept;

class Pacer {
 public:
  /// @param period cycle period in simulated/device time [ns]
  /// @param factor wall seconds per simulated second are 1/factor (2 = twice as fast as real
  ///        time); must be positive.
  explicit Pacer(TimeNs period, double factor = 1.0);

  /// Starts the deadline sequence now (the first cycle is due immediately).
  void start() noexcept;
  /// Real-time (it blocks by design: this is the loop's clock). Sleeps until the next absolute
  /// deadline, records the lateness and returns it [ns]. If a cycle overran by more than one
  /// period, the following deadlines stay on the original grid (cycles are skipped, counted as
  /// overruns) instead of bunching up to catch up.
  TimeNs waitNext() noexcept;

  [[nodiscard]] const JitterStats& stats() const noexcept { return stats_; }
  [[nodiscard]] TimeNs wallPeriod() const noexcept { return wall_period_; }

 private:
  TimeNs wall_period_;
  TimeNs start_{0};
  std::uint64_t k_{0};  // index of the next deadline
  JitterStats stats_;
};

}  // namespace hil::runtime
