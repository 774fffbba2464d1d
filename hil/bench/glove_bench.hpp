// The glove bench routine (`hil bench senseglove://right|left`), written once against
// drivers::Glove so the very routine the command runs over the SenseGlove driver is tested over
// the same driver compiled against the SGCore stand-in (tests/senseglove_bench_test.cpp).
//
// The glove is configured (SGCore finds it through SenseCom) and activated, and its first sample
// awaited (1 s at most); the wearer is asked to open and close the hand during the stream. For `duration_s` of wall time it reads every
// 1 ms (absolute deadlines) and keeps, for the samples the driver delivered (a new
// GloveState::time):
//   - samples, their rate [Hz] and inter-arrival mean, jitter (standard deviation) and max [ms]:
//     the driver's worker polling SGCore (every 2 ms by default);
//   - updates: samples whose angles differ from the previous one, and their rate [Hz], which is
//     the glove's own data rate when the hand moves or its sensors are noisy (SGCore repeats
//     its newest sample between two of the glove's);
//   - per finger (thumb .. pinky), the smallest and largest of each of its four angles
//     (abduction, flex1, flex2, flex3 [rad], drivers/glove.hpp's layout): the range of motion
//     the wearer showed;
//   - reads that were not Ok (a disconnect during the run).
// Brakes only on request (`brakes`): afterwards each finger's brake in turn is engaged for
// `brake_hold_s` and released; reported per finger: the time until the driver reports it
// engaged and released [ms], and how far the finger's flex1 still closed while it was engaged
// [rad] (the wearer closes the hand meanwhile; a brake that works keeps that near 0).
// Vibration is not part of drivers::Glove (brakes only), so the bench never buzzes.
//
// Output: the line-oriented "key value..." format of the other routines, ending with
// `result ok` or `result FAIL`. Returns 0 ok, 1 a check failed (no sample within 1 s, fewer
// than 2 samples, non-Ok reads, a brake not acknowledged within 200 ms), 2 the glove cannot be
// configured.
#pragma once

#include <iosfwd>
#include <string>

#include "drivers/glove.hpp"

namespace hil::bench {

struct GloveBenchOptions {
  double duration_s{5.0};    ///< the stream [s of wall time]
  bool brakes{false};        ///< then each finger's brake in turn
  double brake_hold_s{0.5};  ///< how long each brake stays engaged [s]
  /// Written under the header lines, e.g. where the glove is ("SenseGlove DK1 over SGCore").
  std::string device_description;
};

int runGloveBench(drivers::Glove& glove, const std::string& uri, const GloveBenchOptions& options,
                  std::ostream& out, std::ostream& err);

}  // namespace hil::bench
