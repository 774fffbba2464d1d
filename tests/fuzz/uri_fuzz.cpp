// libFuzzer target over the device URIs the `hil` command line and scenario files take: the
// common grammar (parseDeviceUri, drivers/device_uri.hpp) and, through the device registry
// (hil/devices/registry.hpp), each scheme's own parser as `hil check`, `hil bench URI` and
// `hil emulate URI` reach it (DeviceEntry::validate). Build and run: tests/fuzz/README.md.
//
// Checks beyond "no crash, no out-of-bounds access, no UB" (ASan/UBSan report those):
//   - a rejected URI has a reason naming the part that is wrong (scheme, host, port, query);
//   - an accepted one has a lowercase scheme, a port in 1..65535 if any, a path that is empty or
//     starts with '/' (never a lone "/"), unique non-empty query keys; written back in the
//     grammar's form it parses to exactly the same fields;
//   - the registry finds the entry of the URI's scheme, whatever its case; an entry's check
//     (validate) never accepts what the common grammar rejects, rejects with a reason, and gives
//     the same verdict for the URI written back in the grammar's form;
//   - no check throws.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "drivers/device_uri.hpp"
#include "hil/devices/registry.hpp"
#include "tests/fuzz/fuzz_checks.hpp"

namespace drivers = hil::drivers;
namespace devices = hil::devices;
using hil::fuzz::check;

namespace {

bool startsWith(std::string_view s, std::string_view prefix) {
  return s.substr(0, prefix.size()) == prefix;
}

/// The URI in the grammar's form (device_uri.hpp).
std::string format(const drivers::DeviceUri& uri) {
  std::string s = uri.scheme + "://";
  s += uri.host_is_ipv6 ? "[" + uri.host + "]" : uri.host;
  if (uri.port) s += ":" + std::to_string(*uri.port);
  s += uri.path;
  for (std::size_t i = 0; i < uri.query.size(); ++i) {
    s += (i == 0 ? "?" : "&") + uri.query[i].first + "=" + uri.query[i].second;
  }
  return s;
}

bool same(const drivers::DeviceUri& a, const drivers::DeviceUri& b) {
  return a.scheme == b.scheme && a.host == b.host && a.host_is_ipv6 == b.host_is_ipv6 &&
         a.port == b.port && a.path == b.path && a.query == b.query;
}

void checkGrammar(const drivers::DeviceUriParse& p) {
  if (!p.ok) {
    check(startsWith(p.error, "scheme") || startsWith(p.error, "host") ||
          startsWith(p.error, "port") || startsWith(p.error, "query"));
    return;
  }
  check(p.error.empty());
  const drivers::DeviceUri& u = p.uri;
  check(!u.scheme.empty());
  for (const char c : u.scheme) check(!(c >= 'A' && c <= 'Z'));
  check(!u.port || *u.port >= 1);
  check(u.path.empty() || (u.path[0] == '/' && u.path != "/"));
  for (std::size_t i = 0; i < u.query.size(); ++i) {
    check(!u.query[i].first.empty());
    for (std::size_t j = 0; j < i; ++j) check(u.query[j].first != u.query[i].first);
  }
  const drivers::DeviceUriParse again = drivers::parseDeviceUri(format(u));
  check(again.ok && same(again.uri, u));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const drivers::DeviceUriParse parsed = drivers::parseDeviceUri(text);
    checkGrammar(parsed);

    const devices::DeviceEntry* entry = devices::findDeviceForUri(text);
    check(entry == devices::findDevice(drivers::uriScheme(text)));
    if (entry == nullptr) return 0;
    check(parsed.ok || !drivers::uriScheme(text).empty());
    const std::string why = entry->validate(text);
    if (why.empty()) check(parsed.ok);
    if (parsed.ok) {
      const std::string written = format(parsed.uri);
      check(devices::findDeviceForUri(written) == entry);
      check(entry->validate(written).empty() == why.empty());
    }
  } catch (...) {
    std::abort();
  }
  return 0;
}
