#include "hil/bench/glove_bench.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <exception>
#include <ostream>

#include "drivers/monotonic_clock.hpp"
#include "hil/bench/arm_bench_math.hpp"
#include "hil/util/text.hpp"

namespace hil::bench {

namespace {

using controllers::GloveCommand;
using controllers::GloveState;
using controllers::kFingers;
using controllers::kGloveJoints;
using controllers::kGloveJointsPerFinger;
using controllers::TimeNs;

constexpr std::array<const char*, kFingers> kFingerNames{"thumb", "index", "middle", "ring",
                                                         "pinky"};
constexpr std::array<const char*, kGloveJointsPerFinger> kJointNames{"abduction", "flex1", "flex2",
                                                                     "flex3"};
constexpr TimeNs kCycle = 1'000'000;       // [ns] the routine reads every 1 ms
constexpr TimeNs kBrakeAck = 200'000'000;  // [ns] a brake must be reported within this

using util::fixedNumber;

using Running = RunningStats;

/// Reads every 1 ms until `until` returns true or `timeout` passes; the last state in `s`.
/// Returns the wait [ns], or -1 on a timeout. Counts non-Ok reads in `not_ok`.
template <typename Until>
TimeNs waitFor(drivers::Glove& glove, GloveState& s, TimeNs timeout, std::uint64_t& not_ok,
               Until until) {
  const TimeNs t0 = drivers::monotonicNs();
  for (TimeNs t = t0; t - t0 <= timeout; t += kCycle) {
    drivers::sleepUntilNs(t);
    if (!glove.read(drivers::monotonicNs(), s).ok()) {
      ++not_ok;
      continue;
    }
    if (until(s)) return drivers::monotonicNs() - t0;
  }
  return -1;
}

}  // namespace

int runGloveBench(drivers::Glove& glove, const std::string& uri, const GloveBenchOptions& o,
                  std::ostream& out, std::ostream& err) {
  if (!(o.duration_s > 0.0) || o.duration_s > 3600.0) {
    err << "hil: bench: --duration must be in (0, 3600] s\n";
    return 2;
  }
  out << "bench " << uri << '\n';
  if (!o.device_description.empty()) out << "device " << o.device_description << '\n';
  try {
    glove.configure();
    glove.activate();
  } catch (const std::exception& e) {
    err << "hil: bench: " << uri << ": " << e.what() << '\n';
    return 2;
  }
  // The driver's first sample follows its worker's first poll: wait for it (a real glove
  // that sends nothing within a second is a failed check, not a slow start).
  GloveState s;
  std::uint64_t not_ok = 0;
  std::uint64_t before_first = 0;
  if (waitFor(glove, s, 1'000'000'000, before_first, [](const GloveState&) { return true; }) < 0) {
    out << "result FAIL\n";
    err << "hil: bench: " << uri << ": no sample within 1 s of activation\n";
    glove.deactivate();
    glove.shutdown();
    return 1;
  }
  out << "instructions open and close the hand, every finger through its whole range, during "
         "the "
      << fixedNumber(o.duration_s, 1) << " s stream\n";

  // ---- the stream ----
  std::array<double, kGloveJoints> lo{};
  std::array<double, kGloveJoints> hi{};
  std::array<double, kGloveJoints> previous{};
  Running interval_ms;
  std::uint64_t samples = 0;
  std::uint64_t updates = 0;
  TimeNs t_last_sample = 0;
  const TimeNs t0 = drivers::monotonicNs();
  const TimeNs t_end = t0 + static_cast<TimeNs>(o.duration_s * 1e9);
  for (TimeNs t = t0; t < t_end; t += kCycle) {
    drivers::sleepUntilNs(t);
    if (!glove.read(drivers::monotonicNs(), s).ok()) {
      ++not_ok;
      continue;
    }
    if (samples > 0 && s.time == t_last_sample) continue;  // the same sample again
    if (samples > 0) interval_ms.add(static_cast<double>(s.time - t_last_sample) * 1e-6);
    const bool changed = samples == 0 || s.angle != previous;
    for (std::size_t j = 0; j < kGloveJoints; ++j) {
      lo[j] = samples == 0 ? s.angle[j] : std::min(lo[j], s.angle[j]);
      hi[j] = samples == 0 ? s.angle[j] : std::max(hi[j], s.angle[j]);
    }
    updates += changed;
    previous = s.angle;
    t_last_sample = s.time;
    ++samples;
  }
  const double run_s = static_cast<double>(drivers::monotonicNs() - t0) * 1e-9;
  out << "duration_s " << fixedNumber(run_s, 3) << '\n';
  out << "samples " << samples << " (new samples from the driver; statistics below)\n";
  out << "rate_hz " << fixedNumber(static_cast<double>(samples) / run_s, 2) << '\n';
  out << "interval_ms mean " << fixedNumber(interval_ms.mean, 4) << " jitter "
      << fixedNumber(interval_ms.stddev(), 4) << " max " << fixedNumber(interval_ms.max, 4) << '\n';
  out << "updates " << updates << " rate_hz "
      << fixedNumber(static_cast<double>(updates) / run_s, 2)
      << " (samples whose angles changed)\n";
  for (std::size_t f = 0; f < kFingers; ++f) {
    out << "finger " << f << ' ' << kFingerNames[f];
    for (std::size_t j = 0; j < kGloveJointsPerFinger; ++j) {
      const std::size_t k = f * kGloveJointsPerFinger + j;
      out << ' ' << kJointNames[j] << "_rad " << fixedNumber(lo[k], 5) << ' '
          << fixedNumber(hi[k], 5);
    }
    out << '\n';
  }
  out << "not_ok_reads " << not_ok << '\n';

  // ---- brakes, on request ----
  bool brakes_ok = true;
  if (!o.brakes) {
    out << "brakes not commanded (read-only; --brakes engages each finger's brake in turn)\n";
  } else {
    GloveCommand cmd;
    for (std::size_t f = 0; f < kFingers; ++f) {
      cmd.brake = {};
      cmd.brake[f] = true;
      if (!glove.write(drivers::monotonicNs(), cmd).ok()) ++not_ok;
      const TimeNs engaged = waitFor(glove, s, kBrakeAck, not_ok,
                                     [f](const GloveState& g) { return g.brake_engaged[f]; });
      // Hold: how far flex1 still closes while the brake is engaged (from where it stood when
      // the driver reported it engaged).
      const std::size_t k = f * kGloveJointsPerFinger + 1;
      const double at_engage = s.angle[k];
      double gain = 0.0;
      const TimeNs hold = static_cast<TimeNs>(o.brake_hold_s * 1e9);
      (void)waitFor(glove, s, hold, not_ok, [&](const GloveState& g) {
        gain = std::max(gain, g.angle[k] - at_engage);
        return false;
      });
      cmd.brake[f] = false;
      if (!glove.write(drivers::monotonicNs(), cmd).ok()) ++not_ok;
      const TimeNs released = waitFor(glove, s, kBrakeAck, not_ok,
                                      [f](const GloveState& g) { return !g.brake_engaged[f]; });
      const bool ok = engaged >= 0 && released >= 0;
      brakes_ok = brakes_ok && ok;
      out << "brake " << f << ' ' << kFingerNames[f] << " engaged_ms "
          << (engaged >= 0 ? fixedNumber(static_cast<double>(engaged) * 1e-6, 1) : "none")
          << " flex1_gain_rad " << fixedNumber(gain, 5) << " released_ms "
          << (released >= 0 ? fixedNumber(static_cast<double>(released) * 1e-6, 1) : "none")
          << (ok ? "" : " NOT_ACKNOWLEDGED") << '\n';
    }
  }
  out << "vibration not commanded (drivers::Glove has brakes only)\n";
  glove.deactivate();
  glove.shutdown();
  const bool ok = samples >= 2 && not_ok == 0 && brakes_ok;
  out << "result " << (ok ? "ok" : "FAIL") << '\n';
  if (!ok) {
    err << "hil: bench: " << uri << ": "
        << (samples < 2  ? "no data"
            : !brakes_ok ? "a brake was not acknowledged within 200 ms"
                         : "non-Ok reads during the run")
        << '\n';
  }
  return ok ? 0 : 1;
}

}  // namespace hil::bench
