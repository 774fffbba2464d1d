#include "drivers/fci/fci_uri.hpp"

#include <charconv>
#include <cmath>

namespace hil::drivers::fci {

namespace {

std::string quoted(std::string_view s) { return "'" + std::string(s) + "'"; }

FciUriParse fail(std::string why) {
  FciUriParse r;
  r.error = std::move(why);
  return r;
}

bool hostChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
         c == '-';
}

}  // namespace

FciUriParse parseFciUri(std::string_view uri) {
  constexpr std::string_view kScheme = "fci://";
  if (uri.substr(0, kScheme.size()) != kScheme) return fail("expected fci://HOST[?...]");
  std::string_view rest = uri.substr(kScheme.size());
  std::string_view query;
  if (const std::size_t q = rest.find('?'); q != std::string_view::npos) {
    query = rest.substr(q + 1);
    if (query.empty()) return fail("empty query after '?'");
    rest = rest.substr(0, q);
  }
  if (!rest.empty() && rest.back() == '/') rest.remove_suffix(1);
  if (rest.empty()) return fail("missing host (expected fci://HOST, e.g. fci://172.16.0.2)");
  if (rest.find(':') != std::string_view::npos) {
    return fail("a port in " + quoted(rest) +
                ": FCI uses fixed ports (TCP 1337 and its UDP stream), give only the host");
  }
  if (rest.find('/') != std::string_view::npos) return fail("unexpected path in " + quoted(rest));
  for (char c : rest) {
    if (!hostChar(c)) return fail("invalid character in host " + quoted(rest));
  }
  if (rest.size() > 253) return fail("host name longer than 253 characters");

  FciUriParse result;
  FciEndpoint& ep = result.endpoint;
  ep.host = std::string(rest);
  bool seen_realtime = false, seen_limit = false, seen_cutoff = false;
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view{} : query.substr(amp + 1);
    const std::size_t eq = pair.find('=');
    if (eq == std::string_view::npos || eq == 0) {
      return fail("expected key=value in the query, got " + quoted(pair));
    }
    const std::string_view key = pair.substr(0, eq);
    const std::string_view value = pair.substr(eq + 1);
    auto once = [&](bool& seen) {
      const bool again = seen;
      seen = true;
      return !again;
    };
    if (key == "realtime") {
      if (!once(seen_realtime)) return fail("realtime given twice");
      if (value == "enforce") {
        ep.realtime_enforce = true;
      } else if (value == "ignore") {
        ep.realtime_enforce = false;
      } else {
        return fail("realtime=" + std::string(value) + ": expected enforce or ignore");
      }
    } else if (key == "limit_rate") {
      if (!once(seen_limit)) return fail("limit_rate given twice");
      if (value == "on") {
        ep.limit_rate = true;
      } else if (value == "off") {
        ep.limit_rate = false;
      } else {
        return fail("limit_rate=" + std::string(value) + ": expected on or off");
      }
    } else if (key == "cutoff_hz") {
      if (!once(seen_cutoff)) return fail("cutoff_hz given twice");
      double hz = 0.0;
      const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), hz);
      // libfranka's lowpassFilter accepts (0, 1000]; below 10 Hz a torque command lags by more
      // than 16 ms, which no controller of this bench is designed for.
      if (ec != std::errc() || end != value.data() + value.size() || !std::isfinite(hz) ||
          hz < 10.0 || hz > kCutoffOffHz) {
        return fail("cutoff_hz=" + std::string(value) + ": expected a number in 10..1000");
      }
      ep.cutoff_hz = hz;
    } else {
      return fail("unknown key " + quoted(key) + " (expected realtime, limit_rate, cutoff_hz)");
    }
  }
  result.ok = true;
  return result;
}

}  // namespace hil::drivers::fci
