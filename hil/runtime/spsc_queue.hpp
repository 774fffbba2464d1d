// SpscQueue: a bounded first-in first-out queue from one producer thread to one consumer thread,
// lock-free and allocation-free after construction. Where a TripleBuffer would drop values
// that matter one by one (events to fire, messages on a link, recorder frames), this keeps
// them in order; when it is full, push() refuses and the producer counts the loss: a loop never
// waits for a slow consumer.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>

namespace hil::runtime {

template <typename T, std::size_t Capacity>
class SpscQueue {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0,
                "Capacity must be a power of two");

 public:
  SpscQueue() = default;
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  /// Producer. False (and nothing queued) when full. Real-time if T's assignment is.
  bool push(const T& value) noexcept {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - head_cache_ >= Capacity) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail - head_cache_ >= Capacity) return false;
    }
    slots_[tail & (Capacity - 1)] = value;
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// Consumer. The oldest value, if any. Real-time.
  bool pop(T& out) noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_cache_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head == tail_cache_) return false;
    }
    out = slots_[head & (Capacity - 1)];
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  [[nodiscard]] static constexpr std::size_t capacity() noexcept { return Capacity; }

 private:
  std::array<T, Capacity> slots_{};
  alignas(64) std::atomic<std::uint64_t> head_{0};  // consumer writes
  alignas(64) std::uint64_t tail_cache_{0};         // consumer's copy of tail_
  alignas(64) std::atomic<std::uint64_t> tail_{0};  // producer writes
  alignas(64) std::uint64_t head_cache_{0};         // producer's copy of head_
};

}  // namespace hil::runtime
