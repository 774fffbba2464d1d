// What a scenario run produces: one verdict per criterion (expected vs actual, and when it was
// decided) plus figures of the run itself. The JUnit and JSON writers, the summary table and the
// HTML report all read these; nothing in them refers back to the engine.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace hil::engine {

/// A named number with its unit, e.g. {"max_error", 0.0123, "m"}.
struct Figure {
  std::string name;
  double value{0.0};
  std::string unit;
};

struct CriterionResult {
  std::string id;           ///< the criterion's id (given, or `<type>-<n>`)
  std::string type;         ///< `tracking`, `reflex`, ...
  std::string description;  ///< from the scenario file, may be empty
  bool passed{false};
  /// Listed in the scenario's `expect: fail` (a negative control): the scenario passes only if
  /// this criterion fails. `passed` stays the criterion's own verdict.
  bool expect_fail{false};
  std::string expected;  ///< human-readable with units, e.g. "error <= 0.020 m"
  std::string actual;    ///< e.g. "0.034 m"
  /// [s] the moment that decided the verdict: the first violation, or the event it waited for.
  std::optional<double> t;
  std::vector<Figure> figures;  ///< machine-readable values behind expected/actual
  int line{0};                  ///< where the criterion is in the scenario file
  int column{0};

  /// "expected <expected>, actual <actual>[, at t = <t> s]": the JUnit failure message.
  [[nodiscard]] std::string message() const;
};

struct ScenarioResult {
  std::string name;  ///< `scenario:`; the JUnit test suite's name
  std::string file;  ///< as given on the command line
  std::uint64_t seed{0};
  /// The run reached its scheduled end. False when it broke off (an exception, a device that
  /// could not be opened, SIGINT); `error` says why. Criteria are then reported as evaluated so
  /// far, and the JUnit `completed` case fails.
  bool completed{false};
  /// The scenario has `expect: {fail: [...]}`: a negative control (see passed()).
  bool negative_control{false};
  std::string error;
  double duration_s{0.0};   ///< [s] scheduled
  double simulated_s{0.0};  ///< [s] reached
  double wall_s{0.0};       ///< [s] wall-clock time of the run
  std::vector<CriterionResult> criteria;
  std::vector<Figure> figures;  ///< e.g. real-time factor, pacing jitter, link counters
  std::string recording;        ///< MCAP file written, if any
  /// The recording failed (a write error: a full disk): it stopped there, the run went on and
  /// its criteria were judged; the scenario fails with this message (JUnit case `recording`).
  std::string recording_error;

  /// The scenario's verdict: it completed and every criterion's verdict is the expected one
  /// (a pass, or for a negative control's listed criteria a failure).
  [[nodiscard]] bool passed() const noexcept {
    if (!completed || !recording_error.empty()) return false;
    for (const auto& c : criteria) {
      if (c.passed == c.expect_fail) return false;
    }
    return true;
  }
  /// What the negative control's expectation found, e.g. "expected to fail: a, b; failed: a;
  /// passed unexpectedly: b". Empty when every verdict is the expected one.
  [[nodiscard]] std::string expectationMismatch() const;
};

}  // namespace hil::engine
