#include "hil/link/udp_clock.hpp"

#include <limits>

namespace hil::link {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

bool ClockEstimator::add(TimeNs t1, TimeNs t2, TimeNs t3, TimeNs t4) noexcept {
  // Differences of one clock first: each is small even when the two clocks are far apart.
  const std::int64_t delta = (t4 - t1) - (t3 - t2);
  if (delta < 0) {
    ++refused_;
    return false;
  }
  const double theta = 0.5 * (static_cast<double>(t2 - t1) + static_cast<double>(t3 - t4));
  ring_[count_ % kWindow] = Sample{delta, theta};
  ++count_;
  return true;
}

const ClockEstimator::Sample* ClockEstimator::best() const noexcept {
  if (count_ == 0) return nullptr;
  const std::size_t n = count_ < kWindow ? static_cast<std::size_t>(count_) : kWindow;
  const Sample* b = &ring_[0];
  for (std::size_t i = 1; i < n; ++i) {
    if (ring_[i].delta_ns < b->delta_ns) b = &ring_[i];
  }
  return b;
}

double ClockEstimator::rtt() const noexcept {
  if (count_ == 0) return kNaN;
  return static_cast<double>(ring_[(count_ - 1) % kWindow].delta_ns) * 1e-9;
}

double ClockEstimator::minRtt() const noexcept {
  const Sample* b = best();
  return b ? static_cast<double>(b->delta_ns) * 1e-9 : kNaN;
}

double ClockEstimator::offset() const noexcept {
  const Sample* b = best();
  return b ? b->theta_ns * 1e-9 : kNaN;
}

double ClockEstimator::oneWayLatency(TimeNs sent, TimeNs received) const noexcept {
  const Sample* b = best();
  if (!b) return kNaN;
  return (static_cast<double>(received - sent) + b->theta_ns) * 1e-9;
}

}  // namespace hil::link
