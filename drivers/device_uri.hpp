// The one grammar of every device URI the bench takes (scenario files, `hil bench`, the
// calibration command), shared by all drivers so that each of them only states its own rules:
//
//   scheme://[host][:port][/path][?key=value[&key=value...]]
//
//   scheme  a letter, then letters, digits, '+', '-', '.' (RFC 3986); compared lowercased,
//           so HEXE:// is hexe://
//   host    a name (letters, digits, '.', '-', '_'), or an IPv6 literal in brackets
//           ("[::1]", kept without them); may be empty (svh:///dev/ttyUSB0)
//   port    1..65535
//   path    from the first '/' after the authority up to '?'; a lone trailing '/' is no path
//           ("hexe://host/" is "hexe://host")
//   query   key=value items joined by '&', each key at most once, kept in order
//
// Every rejection names the part that is wrong (scheme, host, port, path, query) and quotes
// it. Drivers then check their own rules (which parts they allow, which keys, which values)
// with the helpers below, whose messages have the same shape.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace hil::drivers {

struct DeviceUri {
  std::string scheme;                                      ///< lowercased, without "://"
  std::string host;                                        ///< "" when the authority is empty
  bool host_is_ipv6{false};                                ///< written as [literal]
  std::optional<std::uint16_t> port;                       ///< only when written
  std::string path;                                        ///< "" or starting with '/'
  std::vector<std::pair<std::string, std::string>> query;  ///< in the order written

  /// The value of `key`, or nullptr when the query does not have it.
  [[nodiscard]] const std::string* find(std::string_view key) const noexcept;
};

struct DeviceUriParse {
  bool ok{false};
  std::string error;  ///< why parsing failed, naming the part (empty when ok)
  DeviceUri uri;
};

/// Parses the common grammar. Never throws except std::bad_alloc.
[[nodiscard]] DeviceUriParse parseDeviceUri(std::string_view text);

/// The scheme of `text` (lowercased) if it has the form scheme://..., else "".
[[nodiscard]] std::string uriScheme(std::string_view text);

// --- rule helpers: each returns "" when the rule holds, else the reason ----------------------

/// Query keys outside `known`: "unknown query key 'speed' (known: rate, filter)".
[[nodiscard]] std::string checkQueryKeys(const DeviceUri& uri,
                                         std::initializer_list<std::string_view> known);
/// A host that must be a DNS name or an IPv4 address (no '_'), non-empty.
[[nodiscard]] std::string checkHostName(const DeviceUri& uri);
/// No path: "unexpected path '/b'".
[[nodiscard]] std::string checkNoPath(const DeviceUri& uri);

/// `text` as a whole decimal number in [lo, hi], or nullopt.
[[nodiscard]] std::optional<std::uint32_t> parseUriUnsigned(std::string_view text, std::uint32_t lo,
                                                            std::uint32_t hi) noexcept;
/// `text` as a finite number (from_chars' general format), or nullopt.
[[nodiscard]] std::optional<double> parseUriNumber(std::string_view text) noexcept;

/// "'text'": how every URI message quotes a part.
[[nodiscard]] std::string quotedPart(std::string_view text);

}  // namespace hil::drivers
