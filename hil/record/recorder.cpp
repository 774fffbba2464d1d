#include "hil/record/recorder.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <stdexcept>

#if __has_include("hil/version.hpp")
#include "hil/version.hpp"
#endif

namespace hil::record {

namespace {

constexpr std::size_t kMaxSignalSize = 4096;
// Longest text std::to_chars produces for a double in its shortest round-trip form
// ("-2.2250738585072014e-308" is 24 characters), plus the separating comma.
constexpr std::size_t kMaxNumberChars = 25;
constexpr std::string_view kPrefix = "{\"value\":";

bool validNameChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '/' || c == '.' || c == '-';
}

std::size_t bufferSizeFor(std::size_t size) {
  return kPrefix.size() + 2 + size * kMaxNumberChars + 2;
}

// Writes one sample's JSON into [out, end) and returns its end. The buffer is sized by
// bufferSizeFor, so std::to_chars cannot run out of room; the check stays as a guard.
char* formatInto(char* out, char* end, std::span<const double> values) noexcept {
  std::memcpy(out, kPrefix.data(), kPrefix.size());
  out += kPrefix.size();
  const bool vector = values.size() != 1;
  if (vector) *out++ = '[';
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) *out++ = ',';
    const double v = values[i];
    if (!std::isfinite(v)) {
      // JSON has no NaN or infinity; null reads as "no value" (a gap in a plot).
      std::memcpy(out, "null", 4);
      out += 4;
      continue;
    }
    const auto r = std::to_chars(out, end, v);
    if (r.ec != std::errc{}) return nullptr;
    out = r.ptr;
  }
  if (vector) *out++ = ']';
  *out++ = '}';
  return out;
}

}  // namespace

std::string recorderLibraryName() {
#ifdef HIL_VERSION_STRING
  return std::string("hil ") + HIL_VERSION_STRING;
#else
  // The generated version header is visible to the hil command only; the command passes the
  // full "hil <version>" in RecorderOptions::mcap.library.
  return "hil";
#endif
}

Recorder::Recorder(std::unique_ptr<McapWriter> writer) : writer_(std::move(writer)) {
  if (!writer_) throw std::invalid_argument("Recorder: null writer");
}

std::unique_ptr<Recorder> Recorder::toSink(std::unique_ptr<ByteSink> sink,
                                           RecorderOptions options) {
  if (options.mcap.library.empty()) options.mcap.library = recorderLibraryName();
  return std::make_unique<Recorder>(
      std::make_unique<McapWriter>(std::move(sink), std::move(options.mcap)));
}

std::unique_ptr<Recorder> Recorder::toFile(const std::string& path, RecorderOptions options) {
  return toSink(std::make_unique<FileSink>(path), std::move(options));
}

std::string Recorder::schemaFor(std::size_t size) {
  // "number" rather than ["number","null"] for the items: viewers derive their field types from
  // the schema and not every one accepts a type list. Non-finite values are written as null, as
  // the description says.
  constexpr std::string_view kNumber =
      R"j({"type":"number","description":"null where the sample was not finite (NaN, inf)"})j";
  std::string value;
  if (size == 1) {
    value = std::string(kNumber);
  } else {
    value = R"({"type":"array","items":)" + std::string(kNumber) +
            ",\"minItems\":" + std::to_string(size) + ",\"maxItems\":" + std::to_string(size) + "}";
  }
  return R"({"type":"object","title":")" + std::string(size == 1 ? "hil.Scalar" : "hil.Vector") +
         (size == 1 ? std::string() : std::to_string(size)) + R"(","properties":{"value":)" +
         value + R"(},"required":["value"]})";
}

SignalHandle Recorder::addSignal(std::string_view name, std::size_t size, std::string_view unit,
                                 std::string_view description) {
  const std::string quoted = "'" + std::string(name) + "'";
  if (name.empty()) throw std::invalid_argument("Recorder: empty signal name");
  if (!std::all_of(name.begin(), name.end(), validNameChar)) {
    throw std::invalid_argument("Recorder: signal name " + quoted +
                                " has a character outside [A-Za-z0-9_/.-]");
  }
  if (name.front() == '/' || name.back() == '/' || name.find("//") != std::string_view::npos) {
    throw std::invalid_argument("Recorder: signal name " + quoted +
                                " has an empty component (leading, trailing or double '/')");
  }
  if (size == 0 || size > kMaxSignalSize) {
    throw std::invalid_argument("Recorder: signal " + quoted + " has size " + std::to_string(size) +
                                "; expected 1.." + std::to_string(kMaxSignalSize));
  }
  if (schema_ids_.size() <= size) schema_ids_.resize(size + 1, 0);
  if (schema_ids_[size] == 0) {
    const std::string schema_name =
        size == 1 ? std::string("hil.Scalar") : "hil.Vector" + std::to_string(size);
    schema_ids_[size] = writer_->addSchema(schema_name, "jsonschema", schemaFor(size));
  }
  std::vector<std::pair<std::string, std::string>> metadata;
  if (!unit.empty()) metadata.emplace_back("unit", std::string(unit));
  if (!description.empty()) metadata.emplace_back("description", std::string(description));
  // addChannel rejects a topic added twice.
  const std::uint16_t id =
      writer_->addChannel(schema_ids_[size], "/" + std::string(name), "json", metadata);
  if (id != signals_.size() + 1) throw std::logic_error("Recorder: channel ids out of step");
  signals_.push_back({size});
  if (buffer_.size() < bufferSizeFor(size)) buffer_.resize(bufferSizeFor(size));
  return {id};
}

std::vector<SignalHandle> Recorder::addSignals(const std::vector<scenario::SignalInfo>& signals) {
  std::vector<SignalHandle> handles;
  handles.reserve(signals.size());
  for (const auto& s : signals) handles.push_back(addSignal(s.name, s.size, s.unit, s.description));
  return handles;
}

std::string Recorder::error() const {
  return reject_.empty() ? writer_->error() : std::string(reject_);
}

bool Recorder::record(SignalHandle signal, std::int64_t t_ns,
                      std::span<const double> values) noexcept {
  if (signal.channel == 0 || signal.channel > signals_.size()) {
    if (reject_.empty()) reject_ = "Recorder: unknown signal handle";
    return false;
  }
  const Signal& s = signals_[signal.channel - 1U];
  if (values.size() != s.size) {
    if (reject_.empty()) reject_ = "Recorder: sample of the wrong size";
    return false;
  }
  if (t_ns < 0) {
    if (reject_.empty()) reject_ = "Recorder: negative time";
    return false;
  }
  char* const begin = buffer_.data();
  char* const end = formatInto(begin, begin + buffer_.size(), values);
  if (end == nullptr) {
    if (reject_.empty()) reject_ = "Recorder: sample does not fit its buffer";
    return false;
  }
  const auto t = static_cast<std::uint64_t>(t_ns);
  return writer_->write(signal.channel, t, t,
                        std::string_view(begin, static_cast<std::size_t>(end - begin)));
}

std::string Recorder::formatSample(std::span<const double> values) {
  std::string out(bufferSizeFor(values.size()), '\0');
  char* end = formatInto(out.data(), out.data() + out.size(), values);
  if (end == nullptr) throw std::logic_error("Recorder::formatSample: buffer too small");
  out.resize(static_cast<std::size_t>(end - out.data()));
  return out;
}

}  // namespace hil::record
