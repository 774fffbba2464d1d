#include "drivers/rdt/rdt_protocol.hpp"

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

bool isDigit(char c) noexcept { return c >= '0' && c <= '9'; }
bool isAlpha(char c) noexcept { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); }
bool isHex(char c) noexcept {
  return isDigit(c) || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F');
}
char lower(char c) noexcept { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c + 32) : c; }

bool equalsIgnoreCase(std::string_view a, std::string_view b) noexcept {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (lower(a[i]) != lower(b[i])) return false;
  }
  return true;
}

// Whole-string unsigned integer, digits only (no sign, no spaces), within [lo, hi].
std::optional<std::uint32_t> parseUnsigned(std::string_view s, std::uint32_t lo,
                                           std::uint32_t hi) noexcept {
  if (s.empty() || s.size() > 10) return std::nullopt;
  for (char c : s) {
    if (!isDigit(c)) return std::nullopt;
  }
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc{} || end != s.data() + s.size() || v < lo || v > hi) return std::nullopt;
  return static_cast<std::uint32_t>(v);
}

// Whole-string positive finite decimal ("10000", "1e6", "2.5"), no sign.
std::optional<double> parsePositive(std::string_view s) noexcept {
  if (s.empty() || s.size() > 32 || !(isDigit(s[0]) || s[0] == '.')) return std::nullopt;
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc{} || end != s.data() + s.size() || !std::isfinite(v) || v <= 0.0) {
    return std::nullopt;
  }
  return v;
}

std::string quoted(std::string_view s) { return "'" + std::string(s) + "'"; }

UriParse fail(std::string why) {
  UriParse r;
  r.error = std::move(why);
  return r;
}

}  // namespace

UriParse parseUri(std::string_view uri) {
  UriParse result;
  Endpoint& ep = result.endpoint;

  const std::size_t sep = uri.find("://");
  if (sep == std::string_view::npos) {
    return fail("expected hexe://HOST[:PORT][?...] or netft://HOST[:PORT][?...]");
  }
  const std::string_view scheme = uri.substr(0, sep);
  if (equalsIgnoreCase(scheme, "hexe")) {
    ep.flavor = Flavor::kHexE;
    ep.scaling = kHexEScaling;
  } else if (equalsIgnoreCase(scheme, "netft")) {
    ep.flavor = Flavor::kNetFt;
    ep.scaling = kNetFtScaling;
  } else {
    return fail("unknown scheme " + quoted(scheme) + " (expected hexe or netft)");
  }

  std::string_view rest = uri.substr(sep + 3);
  std::string_view query;
  if (const std::size_t q = rest.find('?'); q != std::string_view::npos) {
    query = rest.substr(q + 1);
    if (query.empty()) return fail("empty query after '?'");
    rest = rest.substr(0, q);
  }
  if (!rest.empty() && rest.back() == '/') rest.remove_suffix(1);  // "hexe://host/" is fine
  if (rest.find('/') != std::string_view::npos) return fail("unexpected path in " + quoted(rest));

  // Host.
  std::string_view host;
  std::string_view after_host;
  if (!rest.empty() && rest.front() == '[') {
    const std::size_t close = rest.find(']');
    if (close == std::string_view::npos) {
      return fail("unterminated IPv6 literal in " + quoted(rest));
    }
    host = rest.substr(1, close - 1);
    if (host.empty()) return fail("empty IPv6 literal");
    for (char c : host) {
      if (!isHex(c) && c != ':' && c != '.') {
        return fail("invalid character in IPv6 literal " + quoted(host));
      }
    }
    after_host = rest.substr(close + 1);
  } else {
    const std::size_t colon = rest.find(':');
    host = rest.substr(0, colon);
    after_host = colon == std::string_view::npos ? std::string_view{} : rest.substr(colon);
    if (host.empty()) return fail("missing host");
    for (char c : host) {
      if (!isAlpha(c) && !isDigit(c) && c != '.' && c != '-') {
        return fail("invalid character in host " + quoted(host));
      }
    }
  }
  if (host.size() > 253) return fail("host name longer than 253 characters");
  ep.host = std::string(host);

  // Port.
  if (!after_host.empty()) {
    if (after_host.front() != ':') return fail("unexpected " + quoted(after_host) + " after host");
    const std::string_view port_text = after_host.substr(1);
    const auto port = parseUnsigned(port_text, 1, 65535);
    if (!port) return fail("port " + quoted(port_text) + " is not a number in 1..65535");
    ep.port = static_cast<std::uint16_t>(*port);
  }

  // Query.
  bool seen_rate = false, seen_filter = false, seen_cpf = false, seen_cpt = false,
       seen_timeout = false;
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view{} : query.substr(amp + 1);
    if (amp != std::string_view::npos && query.empty()) return fail("trailing '&' in query");
    const std::size_t eq = pair.find('=');
    if (pair.empty() || eq == std::string_view::npos || eq == 0) {
      return fail("query item " + quoted(pair) + " is not key=value");
    }
    const std::string_view key = pair.substr(0, eq);
    const std::string_view value = pair.substr(eq + 1);
    auto once = [&](bool& seen) {
      const bool first = !seen;
      seen = true;
      return first;
    };
    if (key == "rate") {
      if (!once(seen_rate)) return fail("rate given twice");
      const auto hz = parseUnsigned(value, 1, 1000);
      if (!hz || !ratePeriodMs(*hz)) {
        return fail("rate " + quoted(value) +
                    " is not a whole number of Hz that divides 1000 (the sensor takes its period "
                    "in whole ms)");
      }
      ep.rate_hz = *hz;
    } else if (key == "filter") {
      if (!once(seen_filter)) return fail("filter given twice");
      if (value == "none" || value == "0") {
        ep.filter = Filter::kNone;
      } else {
        const auto hz = parsePositive(value);
        const auto f = hz ? filterFromCutoff(*hz) : std::nullopt;
        if (!f) return fail("filter " + quoted(value) + " is not none, 500, 150, 50, 15, 5 or 1.5");
        ep.filter = *f;
      }
    } else if (key == "counts_per_force") {
      if (!once(seen_cpf)) return fail("counts_per_force given twice");
      const auto c = parsePositive(value);
      if (!c) return fail("counts_per_force " + quoted(value) + " is not a positive number");
      ep.scaling.counts_per_force = *c;
    } else if (key == "counts_per_torque") {
      if (!once(seen_cpt)) return fail("counts_per_torque given twice");
      const auto c = parsePositive(value);
      if (!c) return fail("counts_per_torque " + quoted(value) + " is not a positive number");
      ep.scaling.counts_per_torque = *c;
    } else if (key == "timeout_ms") {
      if (!once(seen_timeout)) return fail("timeout_ms given twice");
      const auto ms = parseUnsigned(value, 1, 60000);
      if (!ms) return fail("timeout_ms " + quoted(value) + " is not a number in 1..60000");
      ep.timeout_ms = *ms;
    } else {
      return fail("unknown query key " + quoted(key) +
                  " (known: rate, filter, counts_per_force, counts_per_torque, timeout_ms)");
    }
  }

  result.ok = true;
  return result;
}

}  // namespace hil::drivers::rdt
