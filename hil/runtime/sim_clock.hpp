// Lockstep scheduler on a simulated clock: loops of different rates (1 kHz arms and physics,
// 500 Hz F/T sensors, hand and glove rates) stepped in one deterministic order.
//
// Time is an integer count of nanoseconds, so a 1 kHz and a 500 Hz loop meet exactly every
// 2 ms and a run of any length has no rounding drift. At each instant the due loops run in
// ascending `order`, then in the order they were added; the same set of loops therefore always
// runs in the same sequence, which is what makes a run bit-for-bit repeatable.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "hil/runtime/loop.hpp"

namespace hil::runtime {

class SimClock {
 public:
  struct Entry {
    std::string name;
    Loop* loop;
    TimeNs period;    ///< [ns]
    TimeNs next_due;  ///< [ns]
    TimeNs last_run;  ///< [ns]; -1 before the first cycle
    int order;
    std::size_t added;
  };

  /// Not real-time. Adds a loop that first runs at `phase` and then every `period`.
  /// @throws std::invalid_argument for a non-positive period or a negative phase.
  void add(std::string name, Loop& loop, TimeNs period, int order = 0, TimeNs phase = 0);

  [[nodiscard]] TimeNs now() const noexcept { return now_; }
  /// Time of the next due cycle of any loop, or -1 with no loops.
  [[nodiscard]] TimeNs nextDue() const noexcept;

  /// Real-time. Advances to the next instant at which a loop is due and runs every loop due
  /// then. Returns that instant.
  TimeNs stepOnce() noexcept;
  /// Real-time. Runs every cycle due at or before `until`, then sets now() to `until`.
  void advanceTo(TimeNs until) noexcept;

  [[nodiscard]] const std::vector<Entry>& entries() const noexcept { return entries_; }

 private:
  std::vector<Entry> entries_;  // kept sorted by (order, added): the run order at one instant
  TimeNs now_{0};
};

}  // namespace hil::runtime
