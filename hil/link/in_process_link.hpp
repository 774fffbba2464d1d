// The in-process transport between the stations: one direction of one side's link, with the
// latency, jitter, loss, reordering and outages a scenario scripts, every draw from the run's
// seed.
//
// A message sent at t arrives at t + max(0, latency + jitter * N(0, 1)) (jitter is a standard
// deviation, as scenarios/README.md says), unless it is lost (probability `loss`) or sent during
// an outage. With probability `reorder` a message is held back and released just behind the
// next message sent (whatever becomes of that one). Messages are delivered in order of arrival
// time, so a jitter comparable to the send period reorders them too; the receiver keeps the
// newest by sequence number and drops (and counts) any that arrive after a newer one, which is
// what a controller that acts on the latest command wants.
//
// Real-time: send() and receive() are noexcept and allocation-free (a fixed-capacity heap).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "controllers/device_types.hpp"
#include "hil/runtime/rng.hpp"

namespace hil::link {

using controllers::TimeNs;

struct LinkParams {
  double latency{0.0};  ///< [s] one way
  double jitter{0.0};   ///< [s] standard deviation of the delay around the latency
  double loss{0.0};     ///< probability that a message is lost, in [0, 1]
  double reorder{0.0};  ///< probability that a message is held back behind the next one
};

struct LinkCounters {
  std::uint64_t sent{0};
  std::uint64_t lost{0};        ///< by the loss probability
  std::uint64_t blocked{0};     ///< sent during an outage
  std::uint64_t overflowed{0};  ///< the in-flight queue was full (a configuration error)
  std::uint64_t delivered{0};
  std::uint64_t stale{0};  ///< arrived after a newer message: dropped
  std::uint64_t held{0};   ///< held back by the reorder probability
};

template <typename Message, std::size_t Capacity = 2048>
class InProcessLink {
 public:
  InProcessLink(LinkParams params, runtime::Rng rng) noexcept : params_(params), rng_(rng) {}

  void setParams(const LinkParams& params) noexcept { params_ = params; }
  [[nodiscard]] const LinkParams& params() const noexcept { return params_; }
  /// Messages sent in [from, until) are dropped.
  void setOutage(TimeNs from, TimeNs until) noexcept {
    outage_from_ = from;
    outage_until_ = until;
  }

  /// Real-time. `message.seq` and `message.sent` are the caller's; `now` is the sending time.
  void send(TimeNs now, const Message& message) noexcept {
    ++counters_.sent;
    // Draw every number for every message so a change of loss, reordering or outage does not
    // shift the jitter of later messages: runs stay comparable across scenario variants.
    const double u_loss = rng_.uniform();
    const double u_reorder = rng_.uniform();
    const double n_jitter = rng_.normal();
    const double delay_s = std::max(0.0, params_.latency + params_.jitter * n_jitter);
    const TimeNs arrival = now + static_cast<TimeNs>(delay_s * 1e9 + 0.5);
    if (held_) {
      // Released just behind this message's arrival (or its own, if that is later).
      held_entry_.arrival = std::max(held_entry_.arrival, arrival) + 1;
      held_ = false;
      enqueue(held_entry_);
    }
    if (now >= outage_from_ && now < outage_until_) {
      ++counters_.blocked;
      return;
    }
    if (u_loss < params_.loss) {
      ++counters_.lost;
      return;
    }
    if (u_reorder < params_.reorder) {
      ++counters_.held;
      held_ = true;
      held_entry_ = Entry{arrival, order_++, message};
      return;
    }
    enqueue(Entry{arrival, order_++, message});
  }
  /// Real-time. Delivers everything that has arrived by `now`; returns the newest message (by
  /// sequence number) of those, if it is newer than any delivered before.
  std::optional<Message> receive(TimeNs now) noexcept {
    std::optional<Message> newest;
    while (size_ > 0 && heap_[0].arrival <= now) {
      const Entry e = pop();
      if (has_delivered_ && static_cast<std::int32_t>(e.message.seq - last_seq_) <= 0) {
        ++counters_.stale;  // an older message overtaken by a newer one
        continue;
      }
      has_delivered_ = true;
      last_seq_ = e.message.seq;
      ++counters_.delivered;
      newest = e.message;
    }
    return newest;
  }

  [[nodiscard]] const LinkCounters& counters() const noexcept { return counters_; }
  /// Messages sent but not yet delivered (or dropped as stale), including a held one.
  [[nodiscard]] std::size_t inFlight() const noexcept { return size_ + (held_ ? 1U : 0U); }

 private:
  struct Entry {
    TimeNs arrival;
    std::uint64_t order;  // tie-break: same arrival time keeps sending order
    Message message;
  };
  static bool before(const Entry& a, const Entry& b) noexcept {
    return a.arrival != b.arrival ? a.arrival < b.arrival : a.order < b.order;
  }
  void enqueue(const Entry& e) noexcept {
    if (size_ == Capacity) {
      ++counters_.overflowed;
      return;
    }
    push(e);
  }
  void push(const Entry& e) noexcept {
    std::size_t i = size_++;
    heap_[i] = e;
    while (i > 0) {
      const std::size_t parent = (i - 1) / 2;
      if (!before(heap_[i], heap_[parent])) break;
      std::swap(heap_[i], heap_[parent]);
      i = parent;
    }
  }
  Entry pop() noexcept {
    const Entry top = heap_[0];
    heap_[0] = heap_[--size_];
    std::size_t i = 0;
    for (;;) {
      const std::size_t l = 2 * i + 1, r = l + 1;
      std::size_t m = i;
      if (l < size_ && before(heap_[l], heap_[m])) m = l;
      if (r < size_ && before(heap_[r], heap_[m])) m = r;
      if (m == i) break;
      std::swap(heap_[i], heap_[m]);
      i = m;
    }
    return top;
  }

  LinkParams params_;
  runtime::Rng rng_;
  std::array<Entry, Capacity> heap_{};
  std::size_t size_{0};
  std::uint64_t order_{0};
  TimeNs outage_from_{0};
  TimeNs outage_until_{0};
  bool held_{false};
  Entry held_entry_{};
  bool has_delivered_{false};
  std::uint32_t last_seq_{0};
  LinkCounters counters_;
};

}  // namespace hil::link
