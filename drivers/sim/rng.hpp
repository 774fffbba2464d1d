// Seeded random numbers that are bit-identical on every platform: std::mt19937_64's algorithm is
// fixed by the standard, but std::uniform_real_distribution and std::normal_distribution are
// not, so the conversions to doubles are written here. Every random draw of a run (sensor
// noise, link jitter and loss) comes from one of these, seeded from the scenario's seed.
//
// It lives in drivers/sim/ (header-only, no Bullet) because the simulated devices draw their
// noise from it and drivers/ may not include from hil/; hil/runtime/rng.hpp forwards to it as
// runtime::Rng, so the link and everything above keep their spelling.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

namespace hil::sim {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) noexcept : engine_(seed) {}

  /// A stream for one consumer, derived from a run seed and a stream id, so that adding a
  /// consumer does not shift every other consumer's draws.
  static Rng stream(std::uint64_t seed, std::uint64_t stream_id) noexcept {
    // splitmix64 of (seed, id): decorrelates neighbouring seeds and ids.
    std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream_id + 1);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return Rng(z ^ (z >> 31));
  }

  /// Uniform in [0, 1) with 53 random bits.
  double uniform() noexcept { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  /// Uniform in [a, b).
  double uniform(double a, double b) noexcept { return a + (b - a) * uniform(); }
  /// Standard normal by Box-Muller (both values used in turn).
  double normal() noexcept {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * std::numbers::pi * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * std::numbers::pi * u2);
  }
  double normal(double mean, double stddev) noexcept { return mean + stddev * normal(); }
  /// True with probability p.
  bool bernoulli(double p) noexcept { return uniform() < p; }

 private:
  std::mt19937_64 engine_;
  double spare_{0.0};
  bool has_spare_{false};
};

}  // namespace hil::sim
