#include "hil/report/series.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace hil::report {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

SeriesStore::SeriesStore(double interval_s, std::size_t max_points)
    : interval_(interval_s), max_points_(max_points) {
  if (!(interval_s > 0.0) || max_points < 2) {
    throw std::invalid_argument("SeriesStore: interval must be > 0 and max_points >= 2");
  }
}

std::size_t SeriesStore::addColumn(std::string label, Reduce reduce) {
  if (open_ || !times_.empty()) throw std::logic_error("SeriesStore: columns after samples");
  labels_.push_back(std::move(label));
  reduce_.push_back(reduce);
  data_.emplace_back();
  data_.back().reserve(max_points_);
  bucket_.push_back(kNaN);
  return labels_.size() - 1;
}

double SeriesStore::reduce(Reduce how, double kept, double sample) noexcept {
  if (std::isnan(sample)) return kept;
  if (std::isnan(kept)) return sample;
  if (how == Reduce::kLast) return sample;
  return std::abs(sample) > std::abs(kept) ? sample : kept;
}

void SeriesStore::add(double t, std::span<const double> values) {
  if (values.size() != labels_.size()) throw std::invalid_argument("SeriesStore: column count");
  if (open_ && t >= bucket_end_) commit();
  if (!open_) {
    open_ = true;
    // Buckets are aligned to multiples of the interval, so merging pairs keeps alignment.
    bucket_end_ = (std::floor(t / interval_) + 1.0) * interval_;
    for (double& v : bucket_) v = kNaN;
  }
  for (std::size_t c = 0; c < values.size(); ++c)
    bucket_[c] = reduce(reduce_[c], bucket_[c], values[c]);
  bucket_t_ = t;
}

void SeriesStore::flush() {
  if (open_) commit();
}

void SeriesStore::commit() {
  open_ = false;
  if (times_.size() == max_points_) halve();
  times_.push_back(bucket_t_);
  for (std::size_t c = 0; c < data_.size(); ++c) data_[c].push_back(bucket_[c]);
}

void SeriesStore::halve() {
  // Pairs (0,1), (2,3), ...: the later time, the reduction of the two values. An odd last point
  // stays as it is.
  const std::size_t n = times_.size();
  std::size_t out = 0;
  for (std::size_t i = 0; i < n; i += 2, ++out) {
    const bool pair = i + 1 < n;
    times_[out] = pair ? times_[i + 1] : times_[i];
    for (std::size_t c = 0; c < data_.size(); ++c) {
      std::vector<double>& d = data_[c];
      d[out] = pair ? reduce(reduce_[c], d[i], d[i + 1]) : d[i];
    }
  }
  times_.resize(out);
  for (auto& d : data_) d.resize(out);
  interval_ *= 2.0;
}

}  // namespace hil::report
