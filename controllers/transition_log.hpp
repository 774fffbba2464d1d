// A fixed-size log of state-machine transitions, written on the loop and drained off it
// (the controllers' state machines are explicit and logged, without allocating or doing I/O).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "controllers/device_types.hpp"

namespace hil::controllers {

struct Transition {
  TimeNs time{0};
  std::uint8_t from{0};
  std::uint8_t to{0};
  const char* reason{""};  ///< static string
};

/// Ring buffer of the last kCapacity transitions; `total()` counts all ever written, so a reader
/// that fell behind knows how many it missed.
class TransitionLog {
 public:
  static constexpr std::size_t kCapacity = 64;

  void push(const Transition& t) noexcept {
    entries_[total_ % kCapacity] = t;
    ++total_;
  }
  [[nodiscard]] std::uint64_t total() const noexcept { return total_; }
  /// The i-th transition ever written, if still held (i >= total() - kCapacity).
  [[nodiscard]] const Transition* at(std::uint64_t i) const noexcept {
    if (i >= total_ || total_ - i > kCapacity) return nullptr;
    return &entries_[i % kCapacity];
  }

 private:
  std::array<Transition, kCapacity> entries_{};
  std::uint64_t total_{0};
};

}  // namespace hil::controllers
