// Filters against closed-form responses.
#include "controllers/filters.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace hil::controllers {
namespace {

TEST(Filters, LowpassGainIsLibfrankasFormula) {
  // Ts = 1 ms, fc = 100 Hz: 0.001 / (0.001 + 1 / (2 pi 100)) = 0.385869...
  EXPECT_NEAR(lowpassGain(0.001, 100.0), 0.001 / (0.001 + 1.0 / (200.0 * std::numbers::pi)), 1e-15);
  EXPECT_NEAR(lowpassGain(0.001, 100.0), 0.3858695, 1e-6);
  EXPECT_EQ(lowpassGain(0.001, 0.0), 1.0);  // disabled
  EXPECT_EQ(lowpassGain(0.001, std::nan("")), 1.0);
}

TEST(Filters, LowPassStepResponseIsGeometric) {
  // Discrete first-order: after k steps from 0 toward 1 (first sample initialises to 0),
  // y_k = 1 - (1 - a)^k.
  LowPass<1> f(0.002, 15.0);  // the F/T sensor's 15 Hz at 500 Hz
  const double a = f.gain();
  Eigen::Matrix<double, 1, 1> x;
  x << 0.0;
  f.update(x);
  x << 1.0;
  double y = 0.0;
  for (int k = 1; k <= 50; ++k) y = f.update(x)(0);
  EXPECT_NEAR(y, 1.0 - std::pow(1.0 - a, 50), 1e-12);
  // Time constant: the continuous 15 Hz filter reaches 1 - 1/e after 1/(2 pi 15) = 10.6 ms; the
  // discretised one within a sample of that.
  LowPass<1> g(0.002, 15.0);
  x << 0.0;
  g.update(x);
  x << 1.0;
  int k = 0;
  while (g.update(x)(0) < 1.0 - std::exp(-1.0)) ++k;
  EXPECT_NEAR((k + 1) * 0.002, 1.0 / (2 * std::numbers::pi * 15.0), 0.004);
}

TEST(Filters, DerivativeOfARampIsItsSlope) {
  DerivativeFilter<2> d(0.001, 50.0);
  Eigen::Vector2d x;
  for (int k = 0; k < 500; ++k) {
    x << 0.3 * k * 0.001, -2.0 * k * 0.001;  // slopes 0.3 and -2.0 per second
    d.update(x);
  }
  EXPECT_NEAR(d.value()(0), 0.3, 1e-9);
  EXPECT_NEAR(d.value()(1), -2.0, 1e-9);
}

TEST(Filters, DerivativeOfASineLagsAsAFirstOrderFilter) {
  // d/dt sin(w t) = w cos(w t); a first-order low-pass at fc scales the amplitude by
  // 1 / sqrt(1 + (f/fc)^2). f = 2 Hz, fc = 10 Hz: 0.9806.
  const double Ts = 0.001, f = 2.0, fc = 10.0, w = 2 * std::numbers::pi * f;
  DerivativeFilter<1> d(Ts, fc);
  Eigen::Matrix<double, 1, 1> x;
  double peak = 0.0;
  for (int k = 0; k < 5000; ++k) {
    x << std::sin(w * k * Ts);
    const double v = d.update(x)(0);
    if (k > 3000) peak = std::max(peak, v);
  }
  EXPECT_NEAR(peak / w, 1.0 / std::sqrt(1.0 + (f / fc) * (f / fc)), 0.01);
}

}  // namespace
}  // namespace hil::controllers
