// STAND-IN FOR LIBFRANKA, FOR TESTS ONLY. libfranka is not in Debian and cannot be installed on
// the machines this bench is developed and tested on, so the tests compile the FCI driver
// against this header set instead. It declares the subset of libfranka 0.9's API that
// drivers/fci uses, with libfranka's namespaces, names, signatures, field names and types
// (checked against include/franka/*.h of libfranka 0.9.x), and nothing else. It carries
// libfranka's C++ API, not FCI's wire format: behind it is a test double backed by the
// bench's simulated Panda (tests/support/franka_shim/franka_shim.cpp). It is on the include
// path of the tests that use it only, never of the real build.
#pragma once

#include <chrono>
#include <cstdint>

namespace franka {

/// A time span in whole milliseconds (libfranka's franka::Duration).
class Duration {
 public:
  Duration() noexcept = default;
  explicit Duration(uint64_t milliseconds) noexcept : ms_(milliseconds) {}
  double toSec() const noexcept { return static_cast<double>(ms_) * 1e-3; }
  uint64_t toMSec() const noexcept { return ms_; }
  Duration operator-(const Duration& rhs) const noexcept { return Duration(ms_ - rhs.ms_); }
  Duration operator+(const Duration& rhs) const noexcept { return Duration(ms_ + rhs.ms_); }
  bool operator==(const Duration& rhs) const noexcept { return ms_ == rhs.ms_; }

 private:
  uint64_t ms_{0};
};

}  // namespace franka
