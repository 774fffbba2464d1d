// Small filters used by the controllers. Pure functions plus tiny fixed-size state holders;
// real-time (noexcept, no allocation).
#pragma once

#include <cmath>
#include <numbers>

#include <Eigen/Core>

namespace hil::controllers {

/// Gain of a first-order low-pass discretised as libfranka's lowpassFilter():
/// a = Ts / (Ts + 1 / (2 pi fc)). Ts [s], fc [Hz]. fc <= 0 or non-finite gives 1 (no filter).
[[nodiscard]] inline double lowpassGain(double Ts, double fc) noexcept {
  if (!(fc > 0.0) || !std::isfinite(fc) || !(Ts > 0.0)) return 1.0;
  return Ts / (Ts + 1.0 / (2.0 * std::numbers::pi * fc));
}

/// One step of the first-order low-pass: y = y_last + a (x - y_last).
template <typename T>
[[nodiscard]] inline T lowpass(const T& x, const T& y_last, double a) noexcept {
  return y_last + a * (x - y_last);
}

/// First-order low-pass on a fixed-size vector (or a scalar via Eigen::Matrix<double,1,1>).
/// The first sample initialises the output, so there is no start-up transient from zero.
template <int N>
class LowPass {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;
  LowPass() noexcept { y_.setZero(); }
  /// @param Ts sample time [s]; @param fc cut-off frequency [Hz]
  LowPass(double Ts, double fc) noexcept : a_(lowpassGain(Ts, fc)) { y_.setZero(); }

  const Vector& update(const Vector& x) noexcept {
    y_ = initialised_ ? lowpass(x, y_, a_) : x;
    initialised_ = true;
    return y_;
  }
  void reset() noexcept { initialised_ = false; }
  void reset(const Vector& y) noexcept {
    y_ = y;
    initialised_ = true;
  }
  [[nodiscard]] const Vector& value() const noexcept { return y_; }
  [[nodiscard]] double gain() const noexcept { return a_; }

 private:
  double a_{1.0};
  Vector y_;
  bool initialised_{false};
};

/// Low-pass filtered backward difference: dx ~ LP((x_k - x_{k-1}) / Ts). The predictive avatar
/// model estimates joint velocities this way (paper, "a low-pass filtered version of the joint
/// position first derivative"). Output is zero until two samples have been seen.
template <int N>
class DerivativeFilter {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;
  DerivativeFilter() noexcept {
    x_last_.setZero();
    dx_.setZero();
  }
  /// @param Ts sample time [s]; @param fc cut-off of the low-pass on the difference [Hz]
  DerivativeFilter(double Ts, double fc) noexcept : Ts_(Ts), a_(lowpassGain(Ts, fc)) {
    x_last_.setZero();
    dx_.setZero();
  }

  const Vector& update(const Vector& x) noexcept {
    if (samples_ > 0) {
      const Vector raw = (x - x_last_) / Ts_;
      dx_ = samples_ == 1 ? raw : lowpass(raw, dx_, a_);
    }
    x_last_ = x;
    if (samples_ < 2) ++samples_;
    return dx_;
  }
  void reset() noexcept {
    samples_ = 0;
    dx_.setZero();
  }
  [[nodiscard]] const Vector& value() const noexcept { return dx_; }

 private:
  double Ts_{1e-3};
  double a_{1.0};
  Vector x_last_;
  Vector dx_;
  int samples_{0};
};

}  // namespace hil::controllers
