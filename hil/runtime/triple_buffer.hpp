// TripleBuffer: one writer thread hands its newest value to one reader thread without a lock,
// without allocation and without either side ever waiting for the other.
//
// Three slots: the writer owns one (it fills it), the reader owns one (it reads it), and the
// third sits in the middle. publish() swaps the writer's slot with the middle one and marks it
// fresh; fetch() swaps the middle one with the reader's when it is fresh. Each swap is one
// atomic exchange (acq_rel), so what the writer wrote before publishing is visible to the reader
// after fetching. A value the reader did not fetch before the next publish is overwritten:
// the reader always sees the newest, never a torn mix of two, and may skip some. That is what
// the loops want between each other (the newest state, the newest command), and what a
// sampled copy of the signal bus wants (skip rather than stall).
//
// T is copied only where a caller copies it; slots are constructed from a prototype, so a T
// with vectors (a signal frame) is sized once and then reused in place (copy-assigning a
// vector of equal size does not allocate).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace hil::runtime {

template <typename T>
class TripleBuffer {
 public:
  explicit TripleBuffer(const T& prototype = T{}) : slots_{prototype, prototype, prototype} {}
  TripleBuffer(const TripleBuffer&) = delete;
  TripleBuffer& operator=(const TripleBuffer&) = delete;

  // ---- writer thread ------------------------------------------------------------------------
  /// The slot to fill (the writer's own until publish()). Real-time.
  [[nodiscard]] T& back() noexcept { return slots_[write_]; }
  /// Hands back() to the reader; the writer gets another slot, which holds an older value
  /// (copy what must carry over, or write every field). Real-time.
  void publish() noexcept {
    write_ =
        middle_.exchange(static_cast<std::uint8_t>(write_ | kFresh), std::memory_order_acq_rel) &
        kIndex;
    ++published_;
  }
  /// back() = value; publish(). Real-time if T's assignment is.
  void write(const T& value) noexcept {
    back() = value;
    publish();
  }
  [[nodiscard]] std::uint64_t published() const noexcept { return published_; }

  // ---- reader thread ------------------------------------------------------------------------
  /// Takes the newest published value if there is one not yet fetched; true then. Real-time.
  bool fetch() noexcept {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    read_ = middle_.exchange(read_, std::memory_order_acq_rel) & kIndex;
    return true;
  }
  /// The reader's slot: the value of the last successful fetch() (the prototype before one).
  [[nodiscard]] const T& front() const noexcept { return slots_[read_]; }

 private:
  static constexpr std::uint8_t kIndex = 0x3;
  static constexpr std::uint8_t kFresh = 0x4;

  std::array<T, 3> slots_;
  alignas(64) std::atomic<std::uint8_t> middle_{1};
  alignas(64) std::uint8_t write_{0};  // writer's
  std::uint64_t published_{0};         // writer's
  alignas(64) std::uint8_t read_{2};   // reader's
};

}  // namespace hil::runtime
