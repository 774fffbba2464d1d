// Decimated time series with bounded memory, for the report's plots. Samples come at the loop's
// rate (1 kHz); they are reduced into buckets of `interval` seconds (50 Hz by default), one
// point per bucket, and when `max_points` points are stored, neighbouring pairs are merged and
// the interval doubles, so a run of any length keeps at most max_points x columns values.
//
// Reduction per column: kLast keeps the bucket's last sample (positions, modes: what the state
// was); kMaxAbs keeps the sample of largest magnitude, sign included (errors, forces, delays:
// a 2 ms spike must not vanish between two points). NaN samples (a signal not produced yet) are
// skipped; a bucket of NaN only stays NaN (a gap in the plot). A point is stamped with the time
// of the bucket's last sample.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace hil::report {

class SeriesStore {
 public:
  enum class Reduce { kLast, kMaxAbs };

  SeriesStore(double interval_s, std::size_t max_points);

  /// Adds a column (before the first add()). Returns its index.
  std::size_t addColumn(std::string label, Reduce reduce);
  [[nodiscard]] std::size_t columns() const noexcept { return labels_.size(); }
  [[nodiscard]] const std::string& label(std::size_t column) const { return labels_[column]; }

  /// One sample of every column at time t [s] (t non-decreasing). `values.size()` must be
  /// columns(). Does not allocate once the store has reached max_points (it merges instead).
  void add(double t, std::span<const double> values);
  /// Closes the open bucket, so its point is stored (call once at the end).
  void flush();

  [[nodiscard]] std::size_t size() const noexcept { return times_.size(); }
  [[nodiscard]] const std::vector<double>& times() const noexcept { return times_; }
  [[nodiscard]] const std::vector<double>& values(std::size_t column) const {
    return data_[column];
  }
  /// The current bucket length [s] (doubles at each merge).
  [[nodiscard]] double interval() const noexcept { return interval_; }

 private:
  void commit();
  void halve();
  static double reduce(Reduce how, double kept, double sample) noexcept;

  double interval_;
  std::size_t max_points_;
  std::vector<std::string> labels_;
  std::vector<Reduce> reduce_;
  std::vector<double> times_;
  std::vector<std::vector<double>> data_;
  // The open bucket.
  bool open_{false};
  double bucket_end_{0.0};
  double bucket_t_{0.0};
  std::vector<double> bucket_;
};

}  // namespace hil::report
