#include "hil/runtime/pacer.hpp"

#include <cmath>
#include <stdexcept>

#include "drivers/monotonic_clock.hpp"

namespace hil::runtime {

void JitterStats::record(TimeNs late, TimeNs period) noexcept {
  if (late < 0) late = 0;
  ++cycles;
  if (late > period) ++overruns;
  if (late > max_late) max_late = late;
  const double x = static_cast<double>(late);
  mean_late += (x - mean_late) / static_cast<double>(cycles);  // running mean, no overflow
  sum_sq_late += x * x;
  std::size_t bucket = 0;
  for (TimeNs edge = 1000; bucket + 1 < kBuckets && late >= edge; edge *= 2) ++bucket;
  ++histogram[bucket];
}

double JitterStats::rmsLate() const noexcept {
  return cycles == 0 ? 0.0 : std::sqrt(sum_sq_late / static_cast<double>(cycles));
}

TimeNs JitterStats::percentileUpperBound(double fraction) const noexcept {
  if (cycles == 0) return 0;
  const double wanted = fraction * static_cast<double>(cycles);
  std::uint64_t seen = 0;
  TimeNs edge = 1000;
  for (std::size_t b = 0; b < kBuckets; ++b, edge *= 2) {
    seen += histogram[b];
    if (static_cast<double>(seen) >= wanted) return b + 1 == kBuckets ? max_late : edge;
  }
  return max_late;
}

// The drivers' clock: the pacer's deadlines and the drivers' timeouts and sample stamps are on
// the same CLOCK_MONOTONIC.
TimeNs monotonicNow() noexcept { return drivers::monotonicNs(); }

Pacer::Pacer(TimeNs period, double factor) : wall_period_(0) {
  if (period <= 0) throw std::invalid_argument("Pacer: period must be positive");
  if (!(factor > 0.0)) throw std::invalid_argument("Pacer: real-time factor must be positive");
  wall_period_ = static_cast<TimeNs>(std::llround(static_cast<double>(period) / factor));
  if (wall_period_ <= 0) wall_period_ = 1;
}

void Pacer::start() noexcept {
  start_ = monotonicNow();
  k_ = 0;
  stats_ = JitterStats{};
}

TimeNs Pacer::waitNext() noexcept {
  const TimeNs deadline = start_ + static_cast<TimeNs>(k_) * wall_period_;
  drivers::sleepUntilNs(deadline);
  const TimeNs woke = monotonicNow();
  const TimeNs late = woke - deadline;
  stats_.record(late, wall_period_);
  // Next deadline on the original grid; skip the ones already in the past.
  ++k_;
  if (late > wall_period_) k_ += static_cast<std::uint64_t>(late / wall_period_);
  return late;
}

}  // namespace hil::runtime
