// The `lead` criterion's alignment (fitLead) against signals built by hand with a known shift.
// Expected values are worked out on paper: a sine shifted by phi differs from itself by
// 2 sin(phi / 2) cos(.), whose RMS over whole periods is sqrt(2) |sin(phi / 2)|; a constant
// offset c on a sine shifted exactly leaves an RMS of exactly |c| (the sines' difference has
// mean 0 over whole periods).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "hil/engine/criteria.hpp"

namespace hil::engine {
namespace {

constexpr double kDt = 1e-3;  // [s] one cycle

/// f sampled at t = t0 + i dt, i = 0 .. n-1.
template <class F>
std::vector<double> sample(F f, double t0, std::size_t n) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = f(t0 + static_cast<double>(i) * kDt);
  return v;
}

/// A grasping-like reach: rest, a smooth (cosine) move of `amplitude` over [t_a, t_b], rest.
double reach(double t, double t_a, double t_b, double amplitude) {
  if (t <= t_a) return 0.0;
  if (t >= t_b) return amplitude;
  return 0.5 * amplitude * (1.0 - std::cos(std::numbers::pi * (t - t_a) / (t_b - t_a)));
}

TEST(LeadFit, SineThatRunsAheadBy137ms) {
  // s(t) = sin(2 pi t), the reference r(t) = s(t - 0.137): s leads by 137 ms. Window [1, 2) s
  // (one whole period of 1000 samples), search +-0.3 s (300 samples).
  const auto s_f = [](double t) { return std::sin(2.0 * std::numbers::pi * t); };
  const auto r_f = [&](double t) { return s_f(t - 0.137); };
  const std::size_t m = 300;
  const std::vector<double> s = sample(s_f, 1.0, 1000);
  const std::vector<double> r = sample(r_f, 1.0 - 0.3, 1000 + 2 * m);
  const LeadFit fit = fitLead(s, r, m);
  EXPECT_EQ(fit.shift, 137);
  EXPECT_LT(fit.rms, 1e-12);
  EXPECT_NEAR(fit.rms_at_zero, std::sqrt(2.0) * std::sin(std::numbers::pi * 0.137), 1e-9);
}

TEST(LeadFit, ASignalThatLagsHasANegativeLead) {
  // s(t) = r(t - 0.08): s lags the reference by 80 ms.
  const auto r_f = [](double t) { return reach(t, 1.2, 1.6, 0.5); };
  const auto s_f = [&](double t) { return r_f(t - 0.08); };
  const std::size_t m = 200;
  const LeadFit fit = fitLead(sample(s_f, 1.0, 1000), sample(r_f, 0.8, 1000 + 2 * m), m);
  EXPECT_EQ(fit.shift, -80);
  EXPECT_LT(fit.rms, 1e-12);
}

TEST(LeadFit, AConstantOffsetIsTheErrorLeftAtTheBestShift) {
  // s(t) = sin(2 pi (t + 0.2)) + 0.01: 200 ms ahead and 0.01 high. Over whole periods the
  // difference of two sines has mean 0, so rms(k)^2 = 2 sin^2(pi (0.2 - k dt)) + 0.01^2: least
  // at k = 200, where the RMS is the offset.
  const auto r_f = [](double t) { return std::sin(2.0 * std::numbers::pi * t); };
  const auto s_f = [&](double t) { return r_f(t + 0.2) + 0.01; };
  const std::size_t m = 400;
  const LeadFit fit = fitLead(sample(s_f, 1.0, 1000), sample(r_f, 0.6, 1000 + 2 * m), m);
  EXPECT_EQ(fit.shift, 200);
  EXPECT_NEAR(fit.rms, 0.01, 1e-9);
  const double unshifted = std::sqrt(2.0 * std::pow(std::sin(std::numbers::pi * 0.2), 2) + 1e-4);
  EXPECT_NEAR(fit.rms_at_zero, unshifted, 1e-9);
}

TEST(LeadFit, AnOffsetOnAReachPullsTheFitOnlySlightly) {
  // On a reach (not a sine) a constant offset is partly traded for shift: the fit moves off
  // 200 ms, but by less than the offset's own time on the ramp, 0.01 rad / (peak slope
  // 0.6 pi / (2 * 0.4) rad/s = 2.36 rad/s) = 4.2 ms, doubled for the bound: 9 ms.
  const auto r_f = [](double t) { return reach(t, 1.5, 1.9, 0.6); };
  const auto s_f = [&](double t) { return r_f(t + 0.2) + 0.01; };
  const std::size_t m = 400;
  const LeadFit fit = fitLead(sample(s_f, 1.0, 1500), sample(r_f, 0.6, 1500 + 2 * m), m);
  EXPECT_GE(fit.shift, 200);  // a later reference cancels part of a positive offset
  EXPECT_LE(fit.shift, 209);
  EXPECT_LE(fit.rms, 0.01);  // no worse than the exact shift
  EXPECT_GT(fit.rms_at_zero, 0.1);
}

TEST(LeadFit, FlatSignalsHaveNoLead) {
  // Nothing moves: every shift fits equally well, and the one nearest 0 is reported.
  const std::vector<double> s(500, 0.3), r(500 + 2 * 100, 0.3);
  const LeadFit fit = fitLead(s, r, 100);
  EXPECT_EQ(fit.shift, 0);
  EXPECT_EQ(fit.rms, 0.0);
}

TEST(LeadFit, ALeadBeyondTheSearchIsNotFound) {
  // s leads by 300 ms but only +-100 ms are tried: the best of those is the edge, 100 ms, and
  // its error is what is left of a 200 ms mismatch, not zero.
  const auto r_f = [](double t) { return reach(t, 1.3, 1.7, 0.5); };
  const auto s_f = [&](double t) { return r_f(t + 0.3); };
  const std::size_t m = 100;
  const LeadFit fit = fitLead(sample(s_f, 1.0, 1000), sample(r_f, 0.9, 1000 + 2 * m), m);
  EXPECT_EQ(fit.shift, 100);
  EXPECT_GT(fit.rms, 0.05);
}

}  // namespace
}  // namespace hil::engine
