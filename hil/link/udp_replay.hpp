// Replay protection over packet numbers (udp_wire.hpp): a sliding window of the last 1024
// numbers below the highest one accepted, one bit each (a ring, as in RFC 6479), one window
// per direction and side.
//
//   newest  above everything accepted so far: the message to act on;
//   late    inside the window, not seen before: authentic but overtaken (the receiver keeps the
//           newest, as InProcessLink does; counted, not delivered);
//   replay  seen before, or so far below the newest that the window cannot tell (older than
//           1024 numbers): refused.
//
// Only authenticated datagrams may touch the window (the endpoint opens before it asks), or a
// forger could move it.
#pragma once

#include <array>
#include <cstdint>

namespace hil::link {

class ReplayWindow {
 public:
  static constexpr std::uint64_t kSize = 1024;  ///< [packet numbers]
  enum class Verdict : std::uint8_t { kNewest, kLate, kReplay };

  /// Classifies packet number `n` and records it as seen (nothing changes for a replay).
  Verdict accept(std::uint64_t n) noexcept {
    if (!any_ || n > top_) {
      // Slide: the numbers skipped between the old top and n have not been seen.
      const std::uint64_t skip = any_ ? n - top_ : kSize;
      if (skip >= kSize) {
        bits_.fill(0);
      } else {
        for (std::uint64_t k = top_ + 1; k < n; ++k) clear(k);
      }
      set(n);
      top_ = n;
      any_ = true;
      return Verdict::kNewest;
    }
    if (top_ - n >= kSize) return Verdict::kReplay;  // below the window
    if (test(n)) return Verdict::kReplay;
    set(n);
    return Verdict::kLate;
  }
  [[nodiscard]] bool empty() const noexcept { return !any_; }
  [[nodiscard]] std::uint64_t newest() const noexcept { return top_; }

 private:
  static constexpr std::uint64_t kWords = kSize / 64;
  void set(std::uint64_t n) noexcept { bits_[(n / 64) % kWords] |= 1ULL << (n % 64); }
  void clear(std::uint64_t n) noexcept { bits_[(n / 64) % kWords] &= ~(1ULL << (n % 64)); }
  [[nodiscard]] bool test(std::uint64_t n) const noexcept {
    return (bits_[(n / 64) % kWords] >> (n % 64)) & 1ULL;
  }

  std::array<std::uint64_t, kWords> bits_{};
  std::uint64_t top_{0};
  bool any_{false};
};

}  // namespace hil::link
