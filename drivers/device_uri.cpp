#include "drivers/device_uri.hpp"

#include <charconv>
#include <cmath>

namespace hil::drivers {

namespace {

bool isAlpha(char c) noexcept { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); }
bool isDigit(char c) noexcept { return c >= '0' && c <= '9'; }
bool isHex(char c) noexcept {
  return isDigit(c) || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F');
}
char lower(char c) noexcept {
  return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
}

DeviceUriParse fail(std::string why) {
  DeviceUriParse r;
  r.error = std::move(why);
  return r;
}

/// Length of the scheme at the start of `text` if "scheme://" follows, else 0.
std::size_t schemeLength(std::string_view text) noexcept {
  const std::size_t sep = text.find("://");
  if (sep == std::string_view::npos || sep == 0 || !isAlpha(text[0])) return 0;
  for (std::size_t i = 1; i < sep; ++i) {
    const char c = text[i];
    if (!isAlpha(c) && !isDigit(c) && c != '+' && c != '-' && c != '.') return 0;
  }
  return sep;
}

}  // namespace

const std::string* DeviceUri::find(std::string_view key) const noexcept {
  for (const auto& [k, v] : query) {
    if (k == key) return &v;
  }
  return nullptr;
}

std::string quotedPart(std::string_view text) { return "'" + std::string(text) + "'"; }

std::string uriScheme(std::string_view text) {
  const std::size_t n = schemeLength(text);
  std::string scheme(text.substr(0, n));
  for (char& c : scheme) c = lower(c);
  return scheme;
}

DeviceUriParse parseDeviceUri(std::string_view text) {
  const std::size_t scheme_len = schemeLength(text);
  if (scheme_len == 0) {
    return fail("scheme: expected scheme://..., got " + quotedPart(text));
  }
  DeviceUriParse result;
  DeviceUri& uri = result.uri;
  uri.scheme = uriScheme(text);
  std::string_view rest = text.substr(scheme_len + 3);

  // Query first: '?' ends the authority and the path.
  std::string_view query;
  bool has_query = false;
  if (const std::size_t q = rest.find('?'); q != std::string_view::npos) {
    query = rest.substr(q + 1);
    has_query = true;
    rest = rest.substr(0, q);
  }
  // Authority up to the first '/'; an IPv6 literal has no '/' in it.
  const std::size_t slash = rest.find('/');
  std::string_view authority = rest.substr(0, slash);
  std::string_view path = slash == std::string_view::npos ? std::string_view{} : rest.substr(slash);
  if (path == "/") path = {};

  std::string_view after_host;
  if (!authority.empty() && authority.front() == '[') {
    const std::size_t close = authority.find(']');
    if (close == std::string_view::npos) {
      return fail("host: unterminated IPv6 literal in " + quotedPart(authority));
    }
    const std::string_view literal = authority.substr(1, close - 1);
    if (literal.empty()) return fail("host: empty IPv6 literal");
    for (const char c : literal) {
      if (!isHex(c) && c != ':' && c != '.') {
        return fail("host: invalid character in IPv6 literal " + quotedPart(literal));
      }
    }
    uri.host = std::string(literal);
    uri.host_is_ipv6 = true;
    after_host = authority.substr(close + 1);
  } else {
    const std::size_t colon = authority.find(':');
    const std::string_view host = authority.substr(0, colon);
    for (const char c : host) {
      if (!isAlpha(c) && !isDigit(c) && c != '.' && c != '-' && c != '_') {
        return fail("host: invalid character in host " + quotedPart(host));
      }
    }
    if (host.size() > 253) return fail("host: longer than 253 characters");
    uri.host = std::string(host);
    after_host = colon == std::string_view::npos ? std::string_view{} : authority.substr(colon);
  }
  if (!after_host.empty()) {
    if (after_host.front() != ':') {
      return fail("host: unexpected " + quotedPart(after_host) + " after host");
    }
    const std::string_view port_text = after_host.substr(1);
    const auto port = parseUriUnsigned(port_text, 1, 65535);
    if (!port) return fail("port " + quotedPart(port_text) + " is not a number in 1..65535");
    uri.port = static_cast<std::uint16_t>(*port);
  }
  uri.path = std::string(path);

  if (has_query && query.empty()) return fail("query: empty query after '?'");
  while (has_query) {
    const std::size_t amp = query.find('&');
    const std::string_view item = query.substr(0, amp);
    if (amp == std::string_view::npos) {
      has_query = false;
    } else {
      query = query.substr(amp + 1);
      if (query.empty()) return fail("query: trailing '&'");
    }
    const std::size_t eq = item.find('=');
    if (item.empty() || eq == std::string_view::npos || eq == 0) {
      return fail("query item " + quotedPart(item) + " is not key=value");
    }
    const std::string_view key = item.substr(0, eq);
    if (uri.find(key) != nullptr) return fail("query: " + std::string(key) + " given twice");
    uri.query.emplace_back(std::string(key), std::string(item.substr(eq + 1)));
  }
  result.ok = true;
  return result;
}

std::string checkQueryKeys(const DeviceUri& uri, std::initializer_list<std::string_view> known) {
  for (const auto& [key, value] : uri.query) {
    bool found = false;
    for (const std::string_view k : known) found = found || k == key;
    if (found) continue;
    std::string list;
    for (const std::string_view k : known) list += (list.empty() ? "" : ", ") + std::string(k);
    return "unknown query key " + quotedPart(key) +
           (known.size() == 0 ? std::string(" (this device takes no query)")
                              : " (known: " + list + ")");
  }
  return {};
}

std::string checkHostName(const DeviceUri& uri) {
  if (uri.host.empty()) return "missing host";
  if (uri.host_is_ipv6) return {};
  for (const char c : uri.host) {
    if (c == '_') return "invalid character in host " + quotedPart(uri.host);
  }
  return {};
}

std::string checkNoPath(const DeviceUri& uri) {
  if (uri.path.empty()) return {};
  return "unexpected path " + quotedPart(uri.path);
}

std::optional<std::uint32_t> parseUriUnsigned(std::string_view text, std::uint32_t lo,
                                              std::uint32_t hi) noexcept {
  std::uint32_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || v < lo || v > hi) {
    return std::nullopt;
  }
  return v;
}

std::optional<double> parseUriNumber(std::string_view text) noexcept {
  double v = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v)) {
    return std::nullopt;
  }
  return v;
}

}  // namespace hil::drivers
