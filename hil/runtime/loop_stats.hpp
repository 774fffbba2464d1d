// What a real-time loop reports about itself: how late each wake-up was against its absolute
// deadline, how long each cycle's work took, and how many cycles overran. Percentiles come from
// a fixed histogram (no allocation per cycle): 1 us bins below 1 ms, 100 us bins up to 100 ms,
// one open bin above; the maximum is kept exactly.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "controllers/device_types.hpp"

namespace hil::runtime {

using controllers::TimeNs;

class LatencyHistogram {
 public:
  static constexpr std::size_t kFineBins = 1000;   // [0, 1 ms) by 1 us
  static constexpr std::size_t kCoarseBins = 990;  // [1 ms, 100 ms) by 100 us
  static constexpr std::size_t kBins = kFineBins + kCoarseBins + 1;

  void record(TimeNs x) noexcept {
    if (x < 0) x = 0;
    ++count_;
    if (x > max_) max_ = x;
    const std::int64_t us = x / 1000;
    std::size_t bin = kBins - 1;
    if (us < static_cast<std::int64_t>(kFineBins)) {
      bin = static_cast<std::size_t>(us);
    } else if (us < 100'000) {
      bin = kFineBins + static_cast<std::size_t>((us - 1000) / 100);
    }
    ++bins_[bin];
  }

  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  [[nodiscard]] TimeNs max() const noexcept { return max_; }
  /// The upper edge of the bin holding the `fraction` quantile [ns] (never above max()).
  [[nodiscard]] TimeNs percentile(double fraction) const noexcept {
    if (count_ == 0) return 0;
    const double wanted = fraction * static_cast<double>(count_);
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < kBins; ++b) {
      seen += bins_[b];
      if (static_cast<double>(seen) < wanted) continue;
      TimeNs edge = max_;
      if (b < kFineBins) {
        edge = static_cast<TimeNs>(b + 1) * 1000;
      } else if (b + 1 < kBins) {
        edge = 1'000'000 + static_cast<TimeNs>(b - kFineBins + 1) * 100'000;
      }
      return edge < max_ ? edge : max_;
    }
    return max_;
  }

 private:
  std::array<std::uint32_t, kBins> bins_{};
  std::uint64_t count_{0};
  TimeNs max_{0};
};

/// One loop's figures (written by that loop only; read after it has stopped).
struct LoopStats {
  LatencyHistogram lateness;  ///< wake-up minus deadline [ns]
  LatencyHistogram compute;   ///< the cycle's work, wake-up to done [ns]
  std::uint64_t overruns{0};  ///< cycles whose work ended after the next deadline

  void cycle(TimeNs late, TimeNs work, TimeNs period) noexcept {
    lateness.record(late);
    compute.record(work);
    if (late + work > period) ++overruns;
  }
};

}  // namespace hil::runtime
