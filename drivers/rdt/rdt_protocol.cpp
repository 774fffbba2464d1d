#include "drivers/rdt/rdt_protocol.hpp"

#include "drivers/device_uri.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <system_error>
#include <utility>

namespace hil::drivers::rdt {

namespace {

// Byte order is spelled out byte by byte so the code is right on any host and never does an
// unaligned load.
void putU16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v >> 8);
  p[1] = static_cast<std::uint8_t>(v);
}
void putU32(std::uint8_t* p, std::uint32_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}
std::uint16_t getU16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}
std::uint32_t getU32(const std::uint8_t* p) noexcept {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

ParseResult checkSize(std::size_t got, std::size_t want) noexcept {
  if (got < want) return ParseResult::kTooShort;
  if (got > want) return ParseResult::kTooLong;
  return ParseResult::kOk;
}

struct FilterRow {
  Filter filter;
  double cutoff_hz;
};
constexpr FilterRow kFilters[] = {
    {Filter::k500Hz, 500.0}, {Filter::k150Hz, 150.0}, {Filter::k50Hz, 50.0},
    {Filter::k15Hz, 15.0},   {Filter::k5Hz, 5.0},     {Filter::k1_5Hz, 1.5},
};

}  // namespace

bool isKnownCommand(std::uint16_t raw) noexcept {
  switch (static_cast<Command>(raw)) {
    case Command::kStopStreaming:
    case Command::kStartRealtime:
    case Command::kStartBuffered:
    case Command::kStartMultiUnit:
    case Command::kResetThresholdLatch:
    case Command::kSetSoftwareBias:
    case Command::kSetFilter:
    case Command::kSetRate: return true;
  }
  return false;
}

std::string_view toString(Command command) noexcept {
  switch (command) {
    case Command::kStopStreaming: return "stop streaming";
    case Command::kStartRealtime: return "start realtime streaming";
    case Command::kStartBuffered: return "start buffered streaming";
    case Command::kStartMultiUnit: return "start multi-unit streaming";
    case Command::kResetThresholdLatch: return "reset threshold latch";
    case Command::kSetSoftwareBias: return "set software bias";
    case Command::kSetFilter: return "set filter";
    case Command::kSetRate: return "set rate";
  }
  return "unknown command";
}

std::string_view toString(ParseResult result) noexcept {
  switch (result) {
    case ParseResult::kOk: return "ok";
    case ParseResult::kTooShort: return "too short";
    case ParseResult::kTooLong: return "too long";
    case ParseResult::kBadHeader: return "bad header";
    case ParseResult::kUnknownCommand: return "unknown command";
  }
  return "?";
}

double cutoffHz(Filter filter) noexcept {
  for (const FilterRow& row : kFilters) {
    if (row.filter == filter) return row.cutoff_hz;
  }
  return 0.0;
}

std::optional<Filter> filterFromCutoff(double hz) noexcept {
  for (const FilterRow& row : kFilters) {
    if (row.cutoff_hz == hz) return row.filter;
  }
  return std::nullopt;
}

std::optional<std::uint32_t> ratePeriodMs(std::uint32_t rate_hz) noexcept {
  if (rate_hz == 0 || rate_hz > 1000 || 1000 % rate_hz != 0) return std::nullopt;
  return 1000 / rate_hz;
}

void encodeRequest(const Request& request, std::span<std::uint8_t, kRequestSize> out) noexcept {
  putU16(out.data(), request.header);
  putU16(out.data() + 2, static_cast<std::uint16_t>(request.command));
  putU32(out.data() + 4, request.data);
}

std::array<std::uint8_t, kRequestSize> encodeRequest(Command command, std::uint32_t data) noexcept {
  std::array<std::uint8_t, kRequestSize> bytes{};
  encodeRequest(Request{kHeader, command, data}, bytes);
  return bytes;
}

ParseResult parseRequest(std::span<const std::uint8_t> bytes, Request& out) noexcept {
  if (const ParseResult r = checkSize(bytes.size(), kRequestSize); r != ParseResult::kOk) return r;
  const std::uint16_t header = getU16(bytes.data());
  if (header != kHeader) return ParseResult::kBadHeader;
  const std::uint16_t command = getU16(bytes.data() + 2);
  out.header = header;
  out.command = static_cast<Command>(command);
  out.data = getU32(bytes.data() + 4);
  return isKnownCommand(command) ? ParseResult::kOk : ParseResult::kUnknownCommand;
}

void encodeRecord(const Record& record, std::span<std::uint8_t, kRecordSize> out) noexcept {
  putU32(out.data(), record.rdt_sequence);
  putU32(out.data() + 4, record.ft_sequence);
  putU32(out.data() + 8, record.status);
  for (std::size_t i = 0; i < 6; ++i) {
    putU32(out.data() + 12 + 4 * i, static_cast<std::uint32_t>(record.counts[i]));
  }
}

ParseResult parseRecord(std::span<const std::uint8_t> bytes, Record& out) noexcept {
  if (const ParseResult r = checkSize(bytes.size(), kRecordSize); r != ParseResult::kOk) return r;
  out.rdt_sequence = getU32(bytes.data());
  out.ft_sequence = getU32(bytes.data() + 4);
  out.status = getU32(bytes.data() + 8);
  for (std::size_t i = 0; i < 6; ++i) {
    // Two's complement reinterpretation, well defined since C++20.
    out.counts[i] = static_cast<std::int32_t>(getU32(bytes.data() + 12 + 4 * i));
  }
  return ParseResult::kOk;
}

std::array<double, 6> toWrench(const Record& record, const Scaling& scaling) noexcept {
  std::array<double, 6> S_F{};
  for (std::size_t i = 0; i < 6; ++i) {
    const double per_unit = i < 3 ? scaling.counts_per_force : scaling.counts_per_torque;
    S_F[i] = static_cast<double>(record.counts[i]) / per_unit;
  }
  return S_F;
}

std::array<std::int32_t, 6> toCounts(const std::array<double, 6>& S_F,
                                     const Scaling& scaling) noexcept {
  constexpr double kMin = std::numeric_limits<std::int32_t>::min();
  constexpr double kMax = std::numeric_limits<std::int32_t>::max();
  std::array<std::int32_t, 6> counts{};
  for (std::size_t i = 0; i < 6; ++i) {
    const double per_unit = i < 3 ? scaling.counts_per_force : scaling.counts_per_torque;
    const double c = std::round(S_F[i] * per_unit);
    if (std::isnan(c)) {
      counts[i] = 0;
    } else if (c <= kMin) {
      counts[i] = std::numeric_limits<std::int32_t>::min();
    } else if (c >= kMax) {
      counts[i] = std::numeric_limits<std::int32_t>::max();
    } else {
      counts[i] = static_cast<std::int32_t>(c);
    }
  }
  return counts;
}

// ---------------------------------------------------------------------------------------------
// URI

namespace {

// Positive finite decimal ("10000", "1e6", "2.5"), no sign.
std::optional<double> parsePositive(std::string_view s) noexcept {
  if (s.empty() || !((s[0] >= '0' && s[0] <= '9') || s[0] == '.')) return std::nullopt;
  const auto v = parseUriNumber(s);
  if (!v || *v <= 0.0) return std::nullopt;
  return v;
}

UriParse fail(std::string why) {
  UriParse r;
  r.error = std::move(why);
  return r;
}

}  // namespace

UriParse parseUri(std::string_view text) {
  UriParse result;
  Endpoint& ep = result.endpoint;
  const std::string scheme = uriScheme(text);
  if (scheme.empty()) return fail("expected hexe://HOST[:PORT][?...] or netft://HOST[:PORT][?...]");
  if (scheme == "hexe") {
    ep.flavor = Flavor::kHexE;
    ep.scaling = kHexEScaling;
  } else if (scheme == "netft") {
    ep.flavor = Flavor::kNetFt;
    ep.scaling = kNetFtScaling;
  } else {
    return fail("unknown scheme " + quotedPart(text.substr(0, text.find("://"))) +
                " (expected hexe or netft)");
  }
  const DeviceUriParse parsed = parseDeviceUri(text);
  if (!parsed.ok) return fail(parsed.error);
  const DeviceUri& uri = parsed.uri;
  for (const std::string& why : {checkHostName(uri), checkNoPath(uri),
                                 checkQueryKeys(uri, {"rate", "filter", "counts_per_force",
                                                      "counts_per_torque", "timeout_ms"})}) {
    if (!why.empty()) return fail(why);
  }
  ep.host = uri.host;
  if (uri.port) ep.port = *uri.port;

  if (const std::string* v = uri.find("rate")) {
    const auto hz = parseUriUnsigned(*v, 1, 1000);
    if (!hz || !ratePeriodMs(*hz)) {
      return fail("rate " + quotedPart(*v) +
                  " is not a whole number of Hz that divides 1000 (the sensor takes its period "
                  "in whole ms)");
    }
    ep.rate_hz = *hz;
  }
  if (const std::string* v = uri.find("filter")) {
    if (*v == "none" || *v == "0") {
      ep.filter = Filter::kNone;
    } else {
      const auto hz = parsePositive(*v);
      const auto f = hz ? filterFromCutoff(*hz) : std::nullopt;
      if (!f) return fail("filter " + quotedPart(*v) + " is not none, 500, 150, 50, 15, 5 or 1.5");
      ep.filter = *f;
    }
  }
  if (const std::string* v = uri.find("counts_per_force")) {
    const auto c = parsePositive(*v);
    if (!c) return fail("counts_per_force " + quotedPart(*v) + " is not a positive number");
    ep.scaling.counts_per_force = *c;
  }
  if (const std::string* v = uri.find("counts_per_torque")) {
    const auto c = parsePositive(*v);
    if (!c) return fail("counts_per_torque " + quotedPart(*v) + " is not a positive number");
    ep.scaling.counts_per_torque = *c;
  }
  if (const std::string* v = uri.find("timeout_ms")) {
    const auto ms = parseUriUnsigned(*v, 1, 60000);
    if (!ms) return fail("timeout_ms " + quotedPart(*v) + " is not a number in 1..60000");
    ep.timeout_ms = *ms;
  }
  result.ok = true;
  return result;
}

}  // namespace hil::drivers::rdt
