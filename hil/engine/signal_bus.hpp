// The current value of every signal of a run, in one flat array: the stations write their
// quantities into it each cycle, and the recorder (at each signal's rate), the condition
// triggers and the criteria read from it by handle. Names and sizes come from the one signal
// table (hil/scenario/signals.hpp), so what a scenario names is what exists here.
//
// Real-time: everything except add() is noexcept and allocation-free.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hil/scenario/scenario.hpp"
#include "hil/scenario/signals.hpp"

namespace hil::engine {

struct SignalId {
  int index{-1};
  [[nodiscard]] bool valid() const noexcept { return index >= 0; }
};

class SignalBus {
 public:
  /// Not real-time. Values start as NaN ("not produced yet").
  SignalId add(const scenario::SignalInfo& info) {
    entries_.push_back({info, values_.size()});
    values_.resize(values_.size() + info.size, std::numeric_limits<double>::quiet_NaN());
    return SignalId{static_cast<int>(entries_.size()) - 1};
  }

  /// Not real-time. The signal named so, or an invalid id.
  [[nodiscard]] SignalId find(std::string_view name) const {
    for (std::size_t i = 0; i < entries_.size(); ++i) {
      if (entries_[i].info.name == name) return SignalId{static_cast<int>(i)};
    }
    return {};
  }

  [[nodiscard]] std::size_t size() const noexcept { return entries_.size(); }
  [[nodiscard]] const scenario::SignalInfo& info(SignalId id) const noexcept {
    return entries_[static_cast<std::size_t>(id.index)].info;
  }

  [[nodiscard]] std::span<double> values(SignalId id) noexcept {
    const Entry& e = entries_[static_cast<std::size_t>(id.index)];
    return {values_.data() + e.offset, e.info.size};
  }
  [[nodiscard]] std::span<const double> values(SignalId id) const noexcept {
    const Entry& e = entries_[static_cast<std::size_t>(id.index)];
    return {values_.data() + e.offset, e.info.size};
  }

  /// Every value of every signal, in handle order (a frame of the bus). Real-time.
  [[nodiscard]] std::span<const double> raw() const noexcept { return values_; }
  /// Sets every value from a frame of a bus with the same signals. Real-time.
  void assignRaw(std::span<const double> values) noexcept {
    std::copy_n(values.begin(), std::min(values.size(), values_.size()), values_.begin());
  }

  /// Copies min(n, size) values; ignores an invalid id (a signal this run does not have).
  template <typename Range>
  void set(SignalId id, const Range& v) noexcept {
    if (!id.valid()) return;
    std::span<double> dst = values(id);
    std::size_t i = 0;
    for (const auto x : v) {
      if (i == dst.size()) break;
      dst[i++] = static_cast<double>(x);
    }
  }
  void set(SignalId id, double x) noexcept {
    if (id.valid()) values(id)[0] = x;
  }

  /// One scalar of a signal: an element, or the norm / max / min over its elements. NaN if the
  /// signal has not been produced (or the index is out of range).
  [[nodiscard]] double component(SignalId id,
                                 const scenario::SignalCondition::Component& c) const noexcept {
    using Kind = scenario::SignalCondition::Component::Kind;
    const std::span<const double> v = values(id);
    switch (c.kind) {
      case Kind::kIndex:
        return c.index < v.size() ? v[c.index] : std::numeric_limits<double>::quiet_NaN();
      case Kind::kNorm: {
        double s = 0.0;
        for (double x : v) s += x * x;
        return std::sqrt(s);
      }
      case Kind::kMax: {
        double m = -std::numeric_limits<double>::infinity();
        for (double x : v) m = std::isnan(x) ? x : std::max(m, x);
        return m;
      }
      case Kind::kMin: {
        double m = std::numeric_limits<double>::infinity();
        for (double x : v) m = std::isnan(x) ? x : std::min(m, x);
        return m;
      }
    }
    return std::numeric_limits<double>::quiet_NaN();
  }

 private:
  struct Entry {
    scenario::SignalInfo info;
    std::size_t offset;
  };
  std::vector<Entry> entries_;
  std::vector<double> values_;
};

}  // namespace hil::engine
