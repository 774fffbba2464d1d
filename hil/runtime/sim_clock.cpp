#include "hil/runtime/sim_clock.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <utility>

namespace hil::runtime {

void SimClock::add(std::string name, Loop& loop, TimeNs period, int order, TimeNs phase) {
  if (period <= 0) throw std::invalid_argument("loop '" + name + "': period must be positive");
  if (phase < 0) throw std::invalid_argument("loop '" + name + "': phase must not be negative");
  entries_.push_back(
      Entry{std::move(name), &loop, period, now_ + phase, -1, order, entries_.size()});
  std::stable_sort(entries_.begin(), entries_.end(), [](const Entry& a, const Entry& b) {
    return a.order != b.order ? a.order < b.order : a.added < b.added;
  });
}

TimeNs SimClock::nextDue() const noexcept {
  TimeNs due = std::numeric_limits<TimeNs>::max();
  for (const Entry& e : entries_) due = std::min(due, e.next_due);
  return entries_.empty() ? -1 : due;
}

TimeNs SimClock::stepOnce() noexcept {
  const TimeNs t = nextDue();
  if (t < 0) return now_;
  now_ = t;
  for (Entry& e : entries_) {
    if (e.next_due != t) continue;
    const TimeNs dt = e.last_run < 0 ? 0 : t - e.last_run;  // 0 on the first call, as FCI
    e.loop->step(t, dt);
    e.last_run = t;
    e.next_due = t + e.period;
  }
  return t;
}

void SimClock::advanceTo(TimeNs until) noexcept {
  while (!entries_.empty() && nextDue() <= until) stepOnce();
  now_ = std::max(now_, until);
}

}  // namespace hil::runtime
