// The recorder: every signal of a run (SCENARIOS.md "Signals") into one MCAP file that Foxglove
// and PlotJuggler open as it is.
//
// Layout chosen (see hil/record/README.md for the reasoning):
//   - one channel per signal, topic "/" + signal name, e.g. "/avatar/right/arm/q": the topic is
//     the name users already write in criteria and `hil signals` prints, each signal keeps its
//     own rate (1 kHz arm, 500 Hz F/T, 100 Hz hands), and a plot picks exactly one series;
//   - message encoding "json", one JSON object per sample: {"value":[v0,v1,...]} for a vector
//     signal, {"value":v} for a scalar one (size 1); a value that is not finite is written as
//     null (JSON has no NaN) and plots as a gap;
//   - schema encoding "jsonschema", one schema per shape ("hil.Scalar", "hil.Vector7", ...),
//     shared by all signals of that size; the unit and description are channel metadata;
//   - log_time = publish_time = simulated (or bench) time in ns; no wall-clock time anywhere,
//     so the same run gives the same bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hil/record/mcap_writer.hpp"
#include "hil/scenario/signals.hpp"

namespace hil::record {

struct RecorderOptions {
  McapWriterOptions mcap;  ///< library defaults to "hil <version>" when empty
};

/// Handle of one recorded signal.
struct SignalHandle {
  std::uint16_t channel{0};
};

class Recorder {
 public:
  /// Not real-time. Records into `writer` (takes ownership).
  /// @throws std::invalid_argument for a null writer.
  explicit Recorder(std::unique_ptr<McapWriter> writer);
  /// Not real-time. Creates the file `path`. @throws std::runtime_error naming the path.
  static std::unique_ptr<Recorder> toFile(const std::string& path, RecorderOptions options = {});
  /// Not real-time. Records into a sink (tests and benchmarks use a MemorySink).
  static std::unique_ptr<Recorder> toSink(std::unique_ptr<ByteSink> sink,
                                          RecorderOptions options = {});

  /// Not real-time. Adds a signal of `size` values per sample.
  /// @throws std::invalid_argument for an empty name, a name with characters outside
  ///         [A-Za-z0-9_/.-], a leading or trailing '/', a size of 0 or above 4096, or a name
  ///         added twice.
  SignalHandle addSignal(std::string_view name, std::size_t size, std::string_view unit = {},
                         std::string_view description = {});
  /// Not real-time. Adds every signal of a scenario (hil::scenario::listSignals).
  std::vector<SignalHandle> addSignals(const std::vector<scenario::SignalInfo>& signals);

  /// Real-time once warmed up (no allocation: the sample is formatted with std::to_chars into a
  /// buffer sized in addSignal). Records one sample at simulated time `t_ns`.
  /// Returns false, with error(), for an unknown handle, a wrong number of values, a negative
  /// time, or a writer failure; a bad sample is not written, the recording goes on.
  [[nodiscard]] bool record(SignalHandle signal, std::int64_t t_ns,
                            std::span<const double> values) noexcept;
  [[nodiscard]] bool record(SignalHandle signal, std::int64_t t_ns, double value) noexcept {
    return record(signal, t_ns, std::span<const double>(&value, 1));
  }

  /// Finishes the file (summary and footer). Idempotent. See McapWriter::close().
  [[nodiscard]] bool close() noexcept { return writer_->close(); }
  /// Stops writing: the file keeps what reached it (McapWriter::abandon()).
  void abandon() noexcept { writer_->abandon(); }

  /// The first error met (a rejected sample or a writer failure), empty when none.
  [[nodiscard]] std::string error() const;
  [[nodiscard]] const McapWriter& writer() const noexcept { return *writer_; }
  /// The file's writer, for what shares the file with the signals (attachments, the scene).
  [[nodiscard]] McapWriter& writer() noexcept { return *writer_; }

  /// The JSON text of one sample, as record() writes it (for tests and tools). Not real-time.
  [[nodiscard]] static std::string formatSample(std::span<const double> values);
  /// The JSON Schema document of a signal of `size` values.
  [[nodiscard]] static std::string schemaFor(std::size_t size);

 private:
  struct Signal {
    std::size_t size;
  };

  std::unique_ptr<McapWriter> writer_;
  std::vector<Signal> signals_;            // by channel id - 1
  std::vector<std::uint16_t> schema_ids_;  // by size; 0 = not added yet
  std::vector<char> buffer_;               // one formatted sample
  std::string_view reject_;  // first rejected sample (a literal: setting it cannot allocate)
};

/// "hil <version>", the Header's library field.
[[nodiscard]] std::string recorderLibraryName();

}  // namespace hil::record
